"""``geeros linearize``: the linear model about the upright equilibrium, or the seed's.

* ``geeros linearize [--preset P] [--set NAME=VALUE ...]`` prints the Jacobian ``A``, ``B``
  (labelled states and inputs), the eigenvalues, the controllability and observability
  ranks and the transfer functions ``V_x -> theta``, ``V_x -> v_m``, ``V_psi -> xi``
  (:func:`geeros.linear.linearize`);
* ``--seed-style`` prints the seed's eqs. (60)-(62) instead: ``theta = 0`` substituted in
  the explicit ODE, which drops the gravity terms (:func:`geeros.linear.seed_linearization`);
* ``--format json`` prints ``{"states", "inputs", "A", "B", "eigenvalues", "params"}``
  with ``eigenvalues`` as ``[[re, im], ...]``.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

import numpy as np

from geeros.cli.common import add_equations_option, add_param_options, params_from_args
from geeros.cli.model_cmd import FORMATS_DATA, add_command, write_output
from geeros.fileio import json_text
from geeros.i18n import _t
from geeros.params import PRESETS, ParameterSet

if TYPE_CHECKING:  # python-control and SciPy load in the handler
    from geeros.linear import Linearization, SeedLinearization

#: The transfer functions the command prints: (input, output).
TRANSFER_FUNCTIONS = (("V_x", "theta"), ("V_x", "v_m"), ("V_psi", "xi"))


def _eigs_sorted(A: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(A)
    return ev[np.lexsort((ev.imag, -ev.real))]


def _clean(values: np.ndarray, scale: float) -> np.ndarray:
    """Round-off (below 1e-12 of ``scale``) printed as exact zeros."""
    out = np.array(values, dtype=complex)
    out.real[np.abs(out.real) < 1e-12 * scale] = 0.0
    out.imag[np.abs(out.imag) < 1e-12 * scale] = 0.0
    return out


def as_json(A: np.ndarray, B: np.ndarray, states: tuple[str, ...], inputs: tuple[str, ...],
            params: ParameterSet) -> dict[str, Any]:  # fmt: skip
    """The JSON document of ``geeros linearize --format json``."""
    ev = _clean(_eigs_sorted(A), max(1.0, float(np.max(np.abs(A)))))
    return {
        "states": list(states),
        "inputs": list(inputs),
        "A": (np.asarray(A, float) + 0.0).tolist(),  # + 0.0: no negative zeros
        "B": (np.asarray(B, float) + 0.0).tolist(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in ev],
        "params": {"name": params.name, **params.to_dict()},
    }


def _matrix(M: np.ndarray, rows: tuple[str, ...], cols: tuple[str, ...]) -> list[str]:
    width = max(12, *(len(c) + 2 for c in cols))
    head = " " * 12 + "".join(f"{c:>{width}}" for c in cols)
    lines = [head]
    for name, row in zip(rows, M, strict=True):
        cells = "".join(f"{(0.0 if v == 0 else v):>{width}.6g}" for v in row)
        lines.append(f"{'d' + name + '/dt':>12}{cells}")
    return lines


def _eig_text(ev: np.ndarray) -> str:
    parts = []
    for z in ev:
        re = f"{z.real:+.6g}" if z.real != 0 else "0"
        parts.append(re if z.imag == 0 else f"{re} {z.imag:+.6g}j")
    return ", ".join(parts)


def _poly(coeffs: np.ndarray) -> str:
    """A polynomial in s, coefficients from the highest power, round-off dropped."""
    c = np.asarray(coeffs, float)
    c = np.where(np.abs(c) < 1e-10 * np.max(np.abs(c)), 0.0, c)
    deg = len(c) - 1
    terms = []
    for k, v in enumerate(c):
        if v == 0:
            continue
        power = deg - k
        mono = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        coef = f"{abs(v):.6g}"
        body = coef if not mono else (mono if coef == "1" else f"{coef} {mono}")
        terms.append(("- " if v < 0 else "+ ") + body)
    text = " ".join(terms) if terms else "0"
    return text[2:] if text.startswith("+ ") else "-" + text[2:] if text.startswith("- ") else text


def _tf_lines(lin: Linearization) -> list[str]:
    import control as ct

    lines = []
    for inp, out in TRANSFER_FUNCTIONS:
        tf = lin.transfer_function(inp, out)
        num, den = np.ravel(tf.num[0][0]), np.ravel(tf.den[0][0])
        scale = max(1.0, float(np.max(np.abs(lin.A))))
        poles = _clean(np.sort_complex(ct.poles(tf)), scale)
        zeros = _clean(np.sort_complex(ct.zeros(tf)), scale)
        lines.append(f"  {inp} -> {out}:  ({_poly(num)}) / ({_poly(den)})")
        zeros_text = _eig_text(zeros) if len(zeros) else "-"
        lines.append(f"      {_t('poles')}: {_eig_text(poles)};  "
                     f"{_t('zeros')}: {zeros_text}")  # fmt: skip
    return lines


def full_text(lin: Linearization) -> str:
    """Text output of ``geeros linearize``."""
    from geeros.linear import MEASURED

    n = len(lin.states)
    lines = [
        _t(
            "Jacobian linearisation about the upright equilibrium (variant {variant!r}, "
            "{equations} equations, parameters {name!r}): dx/dt = A x + B u",
            variant=lin.variant,
            equations=lin.equations,
            name=lin.params.name
        ),
        "",
        "A =",
        *_matrix(lin.A, lin.states, lin.states),
        "",
        "B =",
        *_matrix(lin.B, lin.states, lin.inputs),
        "",
        _t("eigenvalues (rad/s): ") + _eig_text(
            _clean(lin.eigenvalues, max(1.0, float(np.max(np.abs(lin.A)))))),
        _t(
            "controllability rank (inputs V_RD, V_RG): {lin} of {n}",
            lin=lin.controllability_rank(),
            n=n
        ),
        _t(
            "observability rank (measured {MEASURED}): {lin} of {n}",
            MEASURED=', '.join(MEASURED),
            lin=lin.observability_rank(),
            n=n
        ),
        "",
        _t("transfer functions (V_x = (V_RD + V_RG)/2, V_psi = (V_RD - V_RG)/2, eqs. 41-42):"),
        *_tf_lines(lin),
    ]  # fmt: skip
    return "\n".join(lines)


def seed_text(sl: SeedLinearization, printed: dict[str, dict[str, float]] | None) -> str:
    """Text output of ``geeros linearize --seed-style``, laid out as the seed prints it."""
    lines = [
        _t(
            "Seed-style model, eqs. (60)-(62): theta = 0 substituted (parameters {name!r})",
            name=sl.params.name
        ),
        "",
    ]  # fmt: skip
    rows = []
    for number, (eq, row) in zip((60, 61, 62), sl.coefficients().items(), strict=True):
        terms = []
        for name, value in row.items():
            sign = "-" if value < 0 else "+"
            terms.append(f"{sign} {abs(value):.10g} {name}")
        rhs = " ".join(terms)
        rhs = rhs[2:] if rhs.startswith("+ ") else "-" + rhs[2:]
        rows.append((f"  d/dt {eq[1:-3]:<6} = {rhs}", number))
    width = max(len(text) for text, _ in rows) + 4
    lines += [f"{text:<{width}}({number})" for text, number in rows]
    if printed is not None:
        lines += ["", _t("The seed prints (its rounding, about 6e-5 relative):")]  # fmt: skip
        for number, (eq, row) in zip((60, 61, 62), printed.items(), strict=True):
            ours = sl.coefficients()[eq]
            cells = ", ".join(f"{nm} {v:.10g} ({(v - ours[nm]) / abs(ours[nm]):+.1e})"
                              for nm, v in row.items())  # fmt: skip
            lines.append(f"  ({number}) {cells}")
    lines += ["", _t(
        "Warning: theta = 0 is not a linearisation; it drops the gravity terms and the unstable "
        "eigenvalue. Run without --seed-style for the Jacobian."
    )]  # fmt: skip
    return "\n".join(lines)


def _is_document(params: ParameterSet) -> bool:
    from geeros.params import preset

    return params.to_dict() == preset("document").to_dict() and "document" in PRESETS


def cmd_linearize(args: argparse.Namespace) -> int:
    """Print the linear model."""
    from geeros.linear import linearize, seed_linearization

    params = params_from_args(args)
    if args.seed_style:
        sl = seed_linearization(params)
        if args.format == "json":
            write_output(json_text(as_json(sl.A, sl.B, sl.states, sl.inputs, params)))
            return 0
        printed = None
        if _is_document(params):
            from geeros.model.seed import SEED_LINEAR  # SymPy: only for this comparison

            printed = SEED_LINEAR
        write_output(seed_text(sl, printed))
        return 0
    lin = linearize(params, variant=args.variant, equations=args.equations)
    if args.format == "json":
        write_output(json_text(as_json(lin.A, lin.B, lin.states, lin.inputs, params)))
        return 0
    write_output(full_text(lin))
    return 0


def register(subparsers: Any) -> None:
    """Add ``geeros linearize``."""
    p = add_command(
        subparsers,
        "linearize",
        help=_t("linear model about the upright equilibrium (or the seed's eqs. 60-62)"),
        description=_t(
            "Linearise the model about the upright equilibrium at rest: A, B with labelled "
            "states and inputs, eigenvalues, controllability and observability ranks, and the "
            "transfer functions V_x -> theta, V_x -> v_m, V_psi -> xi. With --seed-style, the "
            "seed's eqs. (60)-(62) (theta = 0 substituted) instead."
        ),
    )  # fmt: skip
    add_param_options(p)
    p.add_argument("--seed-style", action="store_true",
                   help=_t(
                       "the seed's eqs. (60)-(62): theta = 0 substituted, no gravity terms"
                   ))  # fmt: skip
    p.add_argument("--variant", choices=("rigid", "inductance"), default="rigid",
                   help=_t(
                       "model variant (default: %(default)s, inductance neglected)"
                   ))  # fmt: skip
    add_equations_option(p)
    p.add_argument("--format", choices=FORMATS_DATA, default="text",
                   help=_t("output format (default: %(default)s)"))  # fmt: skip
    p.set_defaults(func=cmd_linearize)
