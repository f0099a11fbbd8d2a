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
from geeros.i18n import _t, language, set_language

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


# argparse's own words, in French (argparse looks them up through gettext at call time).
_ARGPARSE_FR = {
    "usage: ": "utilisation : ",
    "positional arguments": "arguments positionnels",
    "options": "options",
    "show this help message and exit": "afficher cette aide et quitter",
    "show program's version number and exit": "afficher la version et quitter",
    "invalid choice: %(value)r (choose from %(choices)s)":
        "choix invalide : %(value)r (valeurs possibles : %(choices)s)",
    "the following arguments are required: %s": "arguments obligatoires manquants : %s",
    "unrecognized arguments: %s": "arguments non reconnus : %s",
    "expected one argument": "une valeur attendue",
    "expected at least one argument": "au moins une valeur attendue",
    "argument %(argument_name)s: %(message)s": "argument %(argument_name)s : %(message)s",
    "invalid %(type)s value: %(value)r": "valeur %(type)s invalide : %(value)r",
    "ambiguous option: %(option)s could match %(matches)s":
        "option ambiguë : %(option)s peut désigner %(matches)s",
    "not allowed with argument %s": "incompatible avec l'argument %s",
}  # fmt: skip


def _argparse_gettext(text: str) -> str:
    return _ARGPARSE_FR.get(text, text) if language() == "fr" else text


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
