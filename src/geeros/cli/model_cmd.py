"""``geeros model``: the symbolic derivation, the seed's errata, and one evaluation of f.

Subcommands:

* ``geeros model equations [--eq N ...] [--format text|latex|markdown] [--seed-notation]``
  prints the derivation's equations with their numbers (needs SymPy);
* ``geeros model errata [--write PATH | --check PATH]`` prints or writes ``docs/errata.md``,
  generated from the derivation (needs SymPy);
* ``geeros model eval --state NAME=VALUE ... --input NAME=VALUE ... [--preset P]
  [--set NAME=VALUE ...] [--format text|json]`` evaluates the state derivative
  ``dx/dt = f(t, x, u, params)`` at one point with the generated kernels.

The parameter options (``--preset``, ``--params``, ``--set``) come from
:mod:`geeros.cli.common`, shared with ``geeros linearize`` and ``geeros design``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from geeros.cli.common import add_equations_option, add_param_options, params_from_args
from geeros.errors import GeerosInputError
from geeros.fileio import json_text, write_text_atomic
from geeros.i18n import _t, language
from geeros.params import ParameterSet

FORMATS_EQ = ("text", "latex", "markdown")
FORMATS_DATA = ("text", "json")


# --- Shared helpers (also used by linearize_cmd) --------------------------------------------


def add_command(subparsers: Any, name: str, help: str, description: str) -> argparse.ArgumentParser:
    """A subcommand parser whose ``-h/--help`` line is in the user's language."""
    parser: argparse.ArgumentParser = subparsers.add_parser(
        name, help=help, description=description, add_help=False
    )
    text = _t("show this help and exit")
    parser.add_argument("-h", "--help", action="help", help=text)
    return parser


def parse_assignments(items: Iterable[str], allowed: Sequence[str], option: str,
                      noun: tuple[str, str]) -> dict[str, float]:  # fmt: skip
    """Parse ``NAME=VALUE`` strings for names in ``allowed`` into finite floats.

    ``option`` is the command-line option (for messages), ``noun`` what a name is, in
    English and French (after "d'"), e.g. ``("state", "état")``.

    Raises
    ------
    GeerosInputError
        On a malformed item, an unknown or repeated name, or a value that is not a finite
        number; the message names the item and lists the allowed names.
    """
    noun_text = noun[1] if language() == "fr" else noun[0]
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise GeerosInputError(_t(
                "{option} expects NAME=VALUE, got {item!r}",
                option=option,
                item=item
            ))  # fmt: skip
        if name not in allowed:
            raise GeerosInputError(_t(
                "unknown {noun} {name!r}; known: {allowed}",
                noun=noun_text,
                name=name,
                allowed=', '.join(allowed),
            ))  # fmt: skip
        if name in out:
            raise GeerosInputError(_t("{noun} {name} is given twice", noun=noun_text,
                                      name=name))  # fmt: skip
        try:
            value = float(text)
        except ValueError:
            value = math.nan
            ok = False
        else:
            ok = math.isfinite(value)
        if not ok:
            raise GeerosInputError(_t("{noun} {name}: {text!r} is not a finite number",
                                      noun=noun_text, name=name, text=text))  # fmt: skip
        out[name] = value
    return out


def write_output(text: str) -> None:
    """Print ``text`` to standard output, ending with one newline."""
    sys.stdout.write(text if text.endswith("\n") else text + "\n")


def _needs_sympy() -> None:
    try:
        import sympy  # noqa: F401
    except ModuleNotFoundError:
        raise GeerosInputError(_t(
            "this command needs SymPy, which is not installed: pip install 'geeros[derive]'"
        )) from None  # fmt: skip


# --- equations -----------------------------------------------------------------------------


def cmd_equations(args: argparse.Namespace) -> int:
    """Print the derivation's equations (rendered once, then from the on-disk cache of
    :mod:`geeros.model.eqcache`)."""
    from geeros.model import eqcache

    def render(fmt: str, seed_notation: bool) -> dict[int, str]:
        _needs_sympy()
        return eqcache._render_all(fmt, seed_notation)

    eqs = eqcache.rendered_equations(args.format, args.seed_notation, render=render)
    numbers = args.eq or sorted(eqs)
    bad = [k for k in numbers if k not in eqs]
    if bad:
        lo, hi = min(eqs), max(eqs)
        raise GeerosInputError(_t(
            "no equation {bad}: the derivation numbers its equations {lo} to {hi}",
            bad=bad[0],
            lo=lo,
            hi=hi
        ))  # fmt: skip
    write_output("\n\n".join(eqs[k] for k in numbers))
    return 0


# --- errata --------------------------------------------------------------------------------


def cmd_errata(args: argparse.Namespace) -> int:
    """Print, write or check the errata generated from the derivation."""
    _needs_sympy()
    from geeros.fileio import check_output_path, read_input_text
    from geeros.model import printing

    # The paths first: a bad one is refused before the derivation (tens of seconds).
    what = _t("errata file")
    current = read_input_text(args.check, what) if args.check is not None else None
    if args.write is not None:
        check_output_path(args.write, what)
    text = printing.errata_markdown()
    if current is not None:
        if current != text:
            sys.stderr.write(_t(
                "{check} is stale: regenerate it with geeros model errata --write {check}\n",
                check=args.check
            ))  # fmt: skip
            return 1
        write_output(_t("{check} is up to date", check=args.check))
        return 0
    if args.write is not None:
        try:
            write_text_atomic(args.write, text)
        except OSError as exc:
            raise GeerosInputError(_t(
                "cannot write {write}: {strerror}",
                write=args.write,
                strerror=exc.strerror
            )
                                   ) from None  # fmt: skip
        write_output(_t("wrote {write}", write=args.write))
        return 0
    write_output(text)
    return 0


# --- eval ----------------------------------------------------------------------------------


def evaluate(params: ParameterSet, states: dict[str, float], inputs: dict[str, float],
             variant: str = "rigid", equations: str = "exact") -> dict[str, Any]:  # fmt: skip
    """The state derivative at one point, as a JSON-ready mapping.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters.
    states : dict
        State values by name (SI units; see :data:`geeros.model.numeric.STATES`); the
        others are zero.
    inputs : dict
        ``V_RD``, ``V_RG`` or the seed's ``V_x``, ``V_psi`` (eq. 43), V; missing ones zero.
    variant : {"rigid", "inductance"}
        Model variant.
    equations : {"exact", "seed"}
        The exact model or the seed's equations (:mod:`geeros.model.numeric`).

    Returns
    -------
    dict
        ``{"states": {name: value}, "inputs": {"V_RD": .., "V_RG": ..},
        "derivative": {"d<name>/dt": value}}``.
    """
    from geeros.model.numeric import GeerosModel, V_from_Vx_Vpsi, states_of

    names = [s.name for s in states_of(variant)]  # type: ignore[arg-type]
    x = np.array([states.get(nm, 0.0) for nm in names])
    if set(inputs) & {"V_x", "V_psi"} and set(inputs) & {"V_RD", "V_RG"}:
        raise GeerosInputError(_t(
            "give the inputs as V_RD, V_RG or as V_x, V_psi, not both"
        ))  # fmt: skip
    if set(inputs) & {"V_x", "V_psi"}:
        u = V_from_Vx_Vpsi(inputs.get("V_x", 0.0), inputs.get("V_psi", 0.0))
    else:
        u = np.array([inputs.get("V_RD", 0.0), inputs.get("V_RG", 0.0)])
    model = GeerosModel(params, variant=variant, backend="numpy",  # type: ignore[arg-type]
                        equations=equations)  # type: ignore[arg-type]  # fmt: skip
    with np.errstate(all="ignore"):  # an overflow is reported as a non-finite value
        dx = model.f(0.0, x, u)
    return {
        "states": {nm: float(v) for nm, v in zip(names, x, strict=True)},
        "inputs": {"V_RD": float(u[0]), "V_RG": float(u[1])},
        "derivative": {f"d{nm}/dt": float(v) + 0.0 for nm, v in zip(names, dx, strict=True)},
    }


def cmd_eval(args: argparse.Namespace) -> int:
    """Evaluate the state derivative at one point."""
    from geeros.model.numeric import states_of

    params = params_from_args(args)
    names = [s.name for s in states_of(args.variant)]
    states = parse_assignments(args.state, names, "--state", ("state", "état"))
    inputs = parse_assignments(args.input, ("V_RD", "V_RG", "V_x", "V_psi"), "--input",
                               ("input", "entrée"))  # fmt: skip
    result = evaluate(params, states, inputs, args.variant, args.equations)
    if args.format == "json":
        write_output(json_text(result))
        return 0
    lines = [_t(
        "Model {variant!r}, {equations} equations, parameters {name!r}",
        variant=args.variant,
        equations=args.equations,
        name=params.name
    ),
             _t("inputs:") + "  " + "  ".join(
                 f"{k} = {v:.6g} V" for k, v in result["inputs"].items()),
             f"{_t('state'):>10} {_t('value'):>14}   {'':>12} "
             f"{_t('derivative'):>16}"]  # fmt: skip
    for nm in names:
        lines.append(f"{nm:>10} {result['states'][nm]:>14.8g}   {'d' + nm + '/dt':>12}"
                     f" {result['derivative']['d' + nm + '/dt']:>16.10g}")  # fmt: skip
    write_output("\n".join(lines))
    return 0


# --- Registration --------------------------------------------------------------------------


def register(subparsers: Any) -> None:
    """Add ``geeros model`` and its subcommands."""
    model = add_command(
        subparsers,
        "model",
        help=_t("the model: equations, errata of the seed, one evaluation of f"),
        description=_t("The Geeros model derived with the Lagrange formalism (eqs. 1-62)."),
    )  # fmt: skip
    model.set_defaults(func=lambda _args: _usage(model))
    sub = model.add_subparsers(dest="model_command", metavar="SUBCOMMAND")

    eqs = add_command(
        sub,
        "equations",
        help=_t("print the derivation's equations"),
        description=_t(
            "Print the equations of the derivation with their numbers (the seed's numbering). "
            "Derivatives are written with primes in text."
        ),
    )  # fmt: skip
    eqs.add_argument("--eq", type=int, action="append", metavar="N",
                     help=_t("equation number (repeatable; default: all)"))  # fmt: skip
    eqs.add_argument("--format", choices=FORMATS_EQ, default="text",
                     help=_t("output format (default: %(default)s)"))  # fmt: skip
    eqs.add_argument("--seed-notation", action="store_true",
                     help=_t(
                         "print with the seed's single motor constant K = K_t = K_b and without "
                         "the external forces Q"
                     ))  # fmt: skip
    eqs.set_defaults(func=cmd_equations)

    err = add_command(
        sub,
        "errata",
        help=_t("the seed's defects, generated from the derivation"),
        description=_t(
            "Print (Markdown) the list of the seed's defects with the corrected equations, "
            "generated from the derivation (docs/errata.md)."
        ),
    )  # fmt: skip
    group = err.add_mutually_exclusive_group()
    group.add_argument("--write", metavar="PATH",
                       help=_t(
                           "write the errata to PATH (atomically) instead of printing it"
                       ))  # fmt: skip
    group.add_argument("--check", metavar="PATH",
                       help=_t("exit 1 if PATH differs from the generated errata"))  # fmt: skip
    err.set_defaults(func=cmd_errata)

    ev = add_command(
        sub,
        "eval",
        help=_t("evaluate dx/dt at one state and input"),
        description=_t(
            "Evaluate the state derivative dx/dt = f(t, x, u, params) at one point (generated "
            "kernels). Unspecified states and inputs are zero."
        ),
    )  # fmt: skip
    ev.add_argument("--state", metavar="NAME=VALUE", nargs="+", action="extend", default=[],
                    help=_t(
                        "state values: x_m y_m psi theta_m theta v_m omega xi (and i_RD i_RG for "
                        "--variant inductance), SI units"
                    ))  # fmt: skip
    ev.add_argument("--input", metavar="NAME=VALUE", nargs="+", action="extend", default=[],
                    help=_t("input voltages V_RD, V_RG, or the seed's V_x, V_psi (V)"))  # fmt: skip
    ev.add_argument("--variant", choices=("rigid", "inductance"), default="rigid",
                    help=_t(
                        "model variant (default: %(default)s, inductance neglected)"
                    ))  # fmt: skip
    add_equations_option(ev)
    add_param_options(ev)
    ev.add_argument("--format", choices=FORMATS_DATA, default="text",
                    help=_t("output format (default: %(default)s)"))  # fmt: skip
    ev.set_defaults(func=cmd_eval)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2
