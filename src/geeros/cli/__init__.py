"""The ``geeros`` command line: a thin layer, each command calls one library function.

Commands live in sibling modules (``model_cmd``, ``simulate_cmd``, ...), each with a
``register(subparsers)`` that adds its parser and sets ``func`` to a handler taking the
parsed arguments and returning an exit code. Exit codes: 0 success, 1 a failed run,
2 bad usage or input (:class:`geeros.errors.GeerosInputError`), never a traceback for
user mistakes.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

from geeros import __version__
from geeros.errors import GeerosInputError, RigidBodyWarning
from geeros.i18n import _lt, _t, set_language

#: Command modules, in the order their commands appear in ``--help``.
COMMAND_MODULES = (
    "model_cmd",
    "linearize_cmd",
    "design_cmd",
    "simulate_cmd",
    "study_cmd",
    "serve_cmd",
    "identify_cmd",
    "export_cmd",
)


# argparse's own words, catalogue messages (argparse looks them up through gettext at call time).
_ARGPARSE = {
    text.msgid: text
    for text in (
        _lt("usage: "),
        _lt("positional arguments"),
        _lt("options"),
        _lt("show this help message and exit"),
        _lt("show program's version number and exit"),
        _lt("invalid choice: %(value)r (choose from %(choices)s)"),
        _lt("the following arguments are required: %s"),
        _lt("unrecognized arguments: %s"),
        _lt("expected one argument"),
        _lt("expected at least one argument"),
        _lt("argument %(argument_name)s: %(message)s"),
        _lt("invalid %(type)s value: %(value)r"),
        _lt("ambiguous option: %(option)s could match %(matches)s"),
        _lt("not allowed with argument %s"),
    )
}


def _argparse_gettext(text: str) -> str:
    known = _ARGPARSE.get(text)
    return text if known is None else str(known)


argparse._ = _argparse_gettext  # type: ignore[attr-defined]


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors reported in the user's language, exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: {_t('error')}: {message}\n")
        raise SystemExit(2)


def _pre_scan_language(argv: Sequence[str]) -> None:
    for k, arg in enumerate(argv):
        if arg == "--lang" and k + 1 < len(argv):
            set_language(argv[k + 1] if argv[k + 1] in ("en", "fr") else None)
        elif arg.startswith("--lang="):
            value = arg.split("=", 1)[1]
            set_language(value if value in ("en", "fr") else None)


def build_parser() -> argparse.ArgumentParser:
    """The full parser (help text in the current language)."""
    parser = _Parser(
        prog="geeros",
        description=_t(
            "Digital twin and control-design toolkit of the Geeros self-balancing robot."
        ),
    )
    parser.add_argument("--version", action="version", version=f"geeros {__version__}")
    parser.add_argument(
        "--lang",
        choices=("en", "fr"),
        help=_t("language of messages and reports"),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"geeros.cli.{name}").register(sub)
    _add_lang_everywhere(parser)
    return parser


def _add_lang_everywhere(parser: argparse.ArgumentParser) -> None:
    """Accept ``--lang`` after any (sub)command too, e.g. ``geeros model errata --lang fr``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                if "--lang" not in child._option_string_actions:
                    child.add_argument(
                        "--lang",
                        choices=("en", "fr"),
                        default=argparse.SUPPRESS,
                        help=_t("language of messages"),
                    )
                _add_lang_everywhere(child)


_default_showwarning = warnings.showwarning


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """geeros' warnings for the user (e.g. inconsistent inertias) as one plain line."""
    if issubclass(category, RigidBodyWarning):
        sys.stderr.write(f"geeros: {_t('warning')}: {message}\n")
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    warnings.showwarning = _show_warning
    args_list = list(sys.argv[1:] if argv is None else argv)
    _pre_scan_language(args_list)
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
        if getattr(args, "lang", None):
            set_language(args.lang)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return int(args.func(args))
    except GeerosInputError as exc:
        sys.stderr.write(f"geeros: {_t('error')}: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(_t("interrupted\n"))
        return 130
