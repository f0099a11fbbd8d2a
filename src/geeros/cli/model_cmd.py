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
from geeros.i18n import tr
from geeros.params import ParameterSet

FORMATS_EQ = ("text", "latex", "markdown")
FORMATS_DATA = ("text", "json")


# --- Shared helpers (also used by linearize_cmd) --------------------------------------------


def add_command(subparsers: Any, name: str, help: str, description: str) -> argparse.ArgumentParser:
    """A subcommand parser whose ``-h/--help`` line is in the user's language."""
    parser: argparse.ArgumentParser = subparsers.add_parser(
        name, help=help, description=description, add_help=False
    )
    text = tr("show this help and exit", "afficher cette aide et quitter")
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
    en, fr = noun
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise GeerosInputError(tr(f"{option} expects NAME=VALUE, got {item!r}",
                                      f"{option} attend NOM=VALEUR, reçu {item!r}"))  # fmt: skip
        if name not in allowed:
            raise GeerosInputError(tr(
                f"unknown {en} {name!r}; known: {', '.join(allowed)}",
                f"nom d'{fr} inconnu {name!r} ; noms possibles : {', '.join(allowed)}",
            ))  # fmt: skip
        if name in out:
            raise GeerosInputError(tr(f"{en} {name} is given twice",
                                      f"{option} : {name} apparaît deux fois"))  # fmt: skip
        try:
            value = float(text)
        except ValueError:
            value = math.nan
            ok = False
        else:
            ok = math.isfinite(value)
        if not ok:
            raise GeerosInputError(tr(
                f"{en} {name}: {text!r} is not a finite number",
                f"{option} {name} : {text!r} n'est pas un nombre fini"))  # fmt: skip
        out[name] = value
    return out


def write_output(text: str) -> None:
    """Print ``text`` to standard output, ending with one newline."""
    sys.stdout.write(text if text.endswith("\n") else text + "\n")


def _needs_sympy() -> None:
    try:
        import sympy  # noqa: F401
    except ModuleNotFoundError:
        raise GeerosInputError(tr(
            "this command needs SymPy, which is not installed: pip install 'geeros[derive]'",
            "cette commande nécessite SymPy, non installé : pip install 'geeros[derive]'",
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
        raise GeerosInputError(tr(
            f"no equation {bad[0]}: the derivation numbers its equations {lo} to {hi}",
            f"pas d'équation {bad[0]} : les équations sont numérotées de {lo} à {hi}"))  # fmt: skip
    write_output("\n\n".join(eqs[k] for k in numbers))
    return 0


# --- errata --------------------------------------------------------------------------------


def cmd_errata(args: argparse.Namespace) -> int:
    """Print, write or check the errata generated from the derivation."""
    _needs_sympy()
    from geeros.fileio import check_output_path, read_input_text
    from geeros.model import printing

    # The paths first: a bad one is refused before the derivation (tens of seconds).
    what = tr("errata file", "fichier d'errata")
    current = read_input_text(args.check, what) if args.check is not None else None
    if args.write is not None:
        check_output_path(args.write, what)
    text = printing.errata_markdown()
    if current is not None:
        if current != text:
            sys.stderr.write(tr(f"{args.check} is stale: regenerate it with"
                                f" geeros model errata --write {args.check}\n",
                                f"{args.check} n'est pas à jour : régénérez-le avec"
                                f" geeros model errata --write {args.check}\n"))  # fmt: skip
            return 1
        write_output(tr(f"{args.check} is up to date", f"{args.check} est à jour"))
        return 0
    if args.write is not None:
        try:
            write_text_atomic(args.write, text)
        except OSError as exc:
            raise GeerosInputError(tr(f"cannot write {args.write}: {exc.strerror}",
                                      f"écriture impossible de {args.write} : {exc.strerror}")
                                   ) from None  # fmt: skip
        write_output(tr(f"wrote {args.write}", f"{args.write} écrit"))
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
        raise GeerosInputError(tr("give the inputs as V_RD, V_RG or as V_x, V_psi, not both",
                                  "donnez les entrées en V_RD, V_RG ou en V_x, V_psi, pas les"
                                  " deux"))  # fmt: skip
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
    lines = [tr(f"Model {args.variant!r}, {args.equations} equations, parameters"
                f" {params.name!r}",
                f"Modèle {args.variant!r}, équations {args.equations}, paramètres"
                f" {params.name!r}"),
             tr("inputs:", "entrées :") + "  " + "  ".join(
                 f"{k} = {v:.6g} V" for k, v in result["inputs"].items()),
             f"{tr('state', 'état'):>10} {tr('value', 'valeur'):>14}   {'':>12} "
             f"{tr('derivative', 'dérivée'):>16}"]  # fmt: skip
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
        help=tr("the model: equations, errata of the seed, one evaluation of f",
                "le modèle : équations, errata du document, une évaluation de f"),
        description=tr("The Geeros model derived with the Lagrange formalism (eqs. 1-62).",
                       "Le modèle du Geeros établi par le formalisme de Lagrange (éq. 1-62)."),
    )  # fmt: skip
    model.set_defaults(func=lambda _args: _usage(model))
    sub = model.add_subparsers(dest="model_command", metavar="SUBCOMMAND")

    eqs = add_command(
        sub,
        "equations",
        help=tr("print the derivation's equations", "afficher les équations de la dérivation"),
        description=tr("Print the equations of the derivation with their numbers (the seed's"
                       " numbering). Derivatives are written with primes in text.",
                       "Affiche les équations de la dérivation avec leur numéro (celui du"
                       " document). En texte, les dérivées sont notées avec des primes."),
    )  # fmt: skip
    eqs.add_argument("--eq", type=int, action="append", metavar="N",
                     help=tr("equation number (repeatable; default: all)",
                             "numéro d'équation (répétable ; défaut : toutes)"))  # fmt: skip
    eqs.add_argument("--format", choices=FORMATS_EQ, default="text",
                     help=tr("output format (default: %(default)s)",
                             "format de sortie (défaut : %(default)s)"))  # fmt: skip
    eqs.add_argument("--seed-notation", action="store_true",
                     help=tr("print with the seed's single motor constant K = K_t = K_b and"
                             " without the external forces Q",
                             "afficher avec la constante unique K = K_t = K_b du document et"
                             " sans les forces extérieures Q"))  # fmt: skip
    eqs.set_defaults(func=cmd_equations)

    err = add_command(
        sub,
        "errata",
        help=tr("the seed's defects, generated from the derivation",
                "les défauts du document, générés depuis la dérivation"),
        description=tr("Print (Markdown) the list of the seed's defects with the corrected"
                       " equations, generated from the derivation (docs/errata.md).",
                       "Affiche (Markdown) la liste des défauts du document avec les"
                       " équations corrigées, générée depuis la dérivation"
                       " (docs/errata.md)."),
    )  # fmt: skip
    group = err.add_mutually_exclusive_group()
    group.add_argument("--write", metavar="PATH",
                       help=tr("write the errata to PATH (atomically) instead of printing it",
                               "écrire l'errata dans PATH (atomiquement) au lieu de"
                               " l'afficher"))  # fmt: skip
    group.add_argument("--check", metavar="PATH",
                       help=tr("exit 1 if PATH differs from the generated errata",
                               "code de sortie 1 si PATH diffère de l'errata généré"))  # fmt: skip
    err.set_defaults(func=cmd_errata)

    ev = add_command(
        sub,
        "eval",
        help=tr("evaluate dx/dt at one state and input", "évaluer dx/dt en un état et une entrée"),
        description=tr("Evaluate the state derivative dx/dt = f(t, x, u, params) at one point"
                       " (generated kernels). Unspecified states and inputs are zero.",
                       "Évalue la dérivée d'état dx/dt = f(t, x, u, params) en un point"
                       " (noyaux générés). Les états et entrées non donnés valent zéro."),
    )  # fmt: skip
    ev.add_argument("--state", metavar="NAME=VALUE", nargs="+", action="extend", default=[],
                    help=tr("state values: x_m y_m psi theta_m theta v_m omega xi (and i_RD"
                            " i_RG for --variant inductance), SI units",
                            "valeurs d'état : x_m y_m psi theta_m theta v_m omega xi (et i_RD"
                            " i_RG avec --variant inductance), unités SI"))  # fmt: skip
    ev.add_argument("--input", metavar="NAME=VALUE", nargs="+", action="extend", default=[],
                    help=tr("input voltages V_RD, V_RG, or the seed's V_x, V_psi (V)",
                            "tensions d'entrée V_RD, V_RG, ou V_x, V_psi du document"
                            " (V)"))  # fmt: skip
    ev.add_argument("--variant", choices=("rigid", "inductance"), default="rigid",
                    help=tr("model variant (default: %(default)s, inductance neglected)",
                            "variante du modèle (défaut : %(default)s, inductance"
                            " négligée)"))  # fmt: skip
    add_equations_option(ev)
    add_param_options(ev)
    ev.add_argument("--format", choices=FORMATS_DATA, default="text",
                    help=tr("output format (default: %(default)s)",
                            "format de sortie (défaut : %(default)s)"))  # fmt: skip
    ev.set_defaults(func=cmd_eval)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2
