"""Rendering of the derivation (plain text, LaTeX, Markdown) and the errata generator.

Each :class:`~geeros.model.symbolic.Equation` prints with its number in three formats:

* ``"text"``: one line per relation, time derivatives written with primes
  (``theta_m'`` is d theta_m/dt, ``theta_m''`` its second derivative), ``(t)`` omitted;
* ``"latex"``: an ``equation`` environment with ``\\tag{N}``, dots for time derivatives;
* ``"markdown"``: a bold number and title, then the formula in ``$$ ... $$``.

:func:`errata_markdown` writes ``docs/errata.md`` from :mod:`geeros.model.seed` (our
transcription of the seed and its defects) and the derivation: each defect with the
seed's text, the correction and the equation as derived, the check that our reading of the
seed equals the derivation, and for eqs. (60)-(62) the terms in theta they drop.
Regenerate it with ``python -m geeros.model.printing`` or
``geeros model errata --write docs/errata.md``; ``tests/test_symbolic.py`` fails when the
committed file is stale.

This module imports SymPy and is never imported by ``import geeros``.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.printing.latex import LatexPrinter
from sympy.printing.str import StrPrinter

from geeros.errors import GeerosInputError
from geeros.fileio import write_text_atomic
from geeros.i18n import _t
from geeros.model import seed as sd
from geeros.model import symbolic as s

Format = Literal["text", "latex", "markdown"]
FORMATS: tuple[Format, ...] = ("text", "latex", "markdown")

#: Where the errata lives in the repository.
ERRATA_PATH = Path(__file__).resolve().parents[3] / "docs" / "errata.md"

#: Significant digits of printed floats: the seed prints 10.
DIGITS = 10


def _is_time_function(expr: Any) -> bool:
    return isinstance(expr, AppliedUndef) and expr.args == (s.t,)


class _TextPrinter(StrPrinter):
    """SymPy's str printer with ``f(t)`` as ``f`` and d^k f/dt^k as ``f`` with k primes."""

    def _print_Function(self, expr: Any) -> str:
        if _is_time_function(expr):
            return str(expr.func)
        return str(super()._print_Function(expr))

    def _print_Derivative(self, expr: Any) -> str:
        fn = expr.expr
        if _is_time_function(fn) and all(v == s.t for v, _ in expr.variable_count):
            order = sum(int(k) for _, k in expr.variable_count)
            return str(fn.func) + "'" * order
        return str(super()._print_Derivative(expr))


class _LatexPrinter(LatexPrinter):
    """SymPy's LaTeX printer with ``f(t)`` as ``f`` and time derivatives as dots."""

    def _print_Function(self, expr: Any, exp: Any = None) -> str:
        if _is_time_function(expr):
            base = self._print(sp.Symbol(str(expr.func)))
            return f"{base}^{{{exp}}}" if exp is not None else base
        return str(super()._print_Function(expr, exp))

    def _print_Derivative(self, expr: Any) -> str:
        fn = expr.expr
        if _is_time_function(fn) and all(v == s.t for v, _ in expr.variable_count):
            order = sum(int(k) for _, k in expr.variable_count)
            base = self._print(sp.Symbol(str(fn.func)))
            if order <= 2:
                accent = r"\dot" if order == 1 else r"\ddot"
                # Accent the letter, not its subscript: \dot{\theta}_{m}.
                head, sep, tail = base.partition("_")
                return f"{accent}{{{head}}}{sep}{tail}"
            return rf"\frac{{d^{{{order}}} {base}}}{{dt^{{{order}}}}}"
        return str(super()._print_Derivative(expr))


def _round_floats(expr: sp.Expr) -> sp.Expr:
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: sp.Float(f, DIGITS) for f in floats}) if floats else expr


def render_expr(expr: sp.Expr, fmt: Format = "text") -> str:
    """One expression as plain text or LaTeX (Markdown uses LaTeX)."""
    expr = _round_floats(sp.sympify(expr))
    if fmt == "text":
        return str(_TextPrinter().doprint(expr))
    return str(_LatexPrinter().doprint(expr))


def _relations(eq: s.Equation, seed_notation: bool) -> list[tuple[sp.Expr, sp.Expr]]:
    if not seed_notation:
        return list(eq.relations)
    return [(sd.to_seed(lhs), sd.to_seed(rhs)) for lhs, rhs in eq.relations]


def render_equation(eq: s.Equation, fmt: Format = "text", seed_notation: bool = False) -> str:
    """One numbered equation in ``fmt``.

    Parameters
    ----------
    eq : Equation
        An equation of :func:`~geeros.model.symbolic.derive`.
    fmt : {"text", "latex", "markdown"}
        Output format.
    seed_notation : bool
        Print in the seed's symbols: one motor constant ``K = K_t = K_b``, no external
        forces ``Q`` (how the errata shows the derivation next to the seed).

    Examples
    --------
    >>> from geeros.model.symbolic import Equation, R, theta_m, D, v_m
    >>> eq = Equation(47, "Mean wheel angle rate", "", ((D(theta_m), v_m / R),))
    >>> print(render_equation(eq))
    (47) Mean wheel angle rate
         theta_m' = v_m/R
    >>> print(render_equation(eq, "markdown"))
    **(47)** Mean wheel angle rate
    <BLANKLINE>
    $$\\dot{\\theta}_{m} = \\frac{v_{m}}{R} \\tag{47}$$
    """
    if fmt not in FORMATS:
        raise GeerosInputError(
            _t("unknown format {fmt!r}; use one of {FORMATS}", fmt=fmt, FORMATS=", ".join(FORMATS))
        )
    rels = _relations(eq, seed_notation)
    note = f" [{eq.note}]" if eq.note else ""
    if fmt == "text":
        lines = [f"({eq.number}) {eq.title}{note}"]
        lines += [f"     {render_expr(lhs)} = {render_expr(rhs)}" for lhs, rhs in rels]
        return "\n".join(lines)
    body = [f"{render_expr(lhs, 'latex')} = {render_expr(rhs, 'latex')}" for lhs, rhs in rels]
    if len(body) == 1:
        math = body[0]
    else:
        math = r"\begin{gathered}" + r" \\ ".join(body) + r"\end{gathered}"
    if fmt == "latex":
        return (f"% ({eq.number}) {eq.title}{note}\n\\begin{{equation}}\n{math} "
                f"\\tag{{{eq.number}}}\n\\end{{equation}}")  # fmt: skip
    return f"**({eq.number})** {eq.title}{note}\n\n$${math} \\tag{{{eq.number}}}$$"


def render_derivation(derivation: s.Derivation | None = None, fmt: Format = "text",
                      numbers: Iterable[int] | None = None) -> str:  # fmt: skip
    """Every equation of the derivation (or those in ``numbers``), in order, in ``fmt``."""
    dv = derivation if derivation is not None else s.derive()
    keys = sorted(dv.equations) if numbers is None else list(numbers)
    return "\n\n".join(render_equation(dv.equations[k], fmt) for k in keys) + "\n"


# --- The errata ----------------------------------------------------------------------------


def _display_form(eq: s.Equation) -> s.Equation:
    """An explicit ODE (eqs. 50-59) as one fraction, numerator collected by state and input.

    Only the layout changes (the seed's own layout for these equations); used by the errata.
    """
    rels = []
    for lhs, rhs in eq.relations:
        rhs = sd.to_seed(rhs)
        num, den = sp.fraction(sp.together(rhs))
        keys = [s.V_x, s.V_psi, s.v_m, s.omega, s.xi, sp.sin(s.theta)]
        rels.append(
            (lhs, sp.collect(sp.expand(num), keys) / sp.collect(sp.expand(den), [sp.cos(s.theta)]))
        )
    return s.Equation(eq.number, eq.title, eq.title_fr, tuple(rels), eq.note)


def _md_escape(text: str) -> str:
    return text.replace("_", r"\_").replace("*", r"\*")


def _quote(printed: str) -> str:
    """The seed's text verbatim (a code block), or a note in italics."""
    if printed.startswith("(") and printed.endswith(")"):
        return f"*{printed[1:-1]}*"
    return f"```latex\n{printed}\n```"


def _check_line(number: int, dv: s.Derivation) -> str:
    """What the comparison of our transcription of ``number`` with the derivation gives."""
    seq = sd.transcriptions()[number]
    if not (seq.relations or seq.terms):
        return f"The seed prints nothing of ({number}) to compare."
    cmp = sd.compare(number, dv)
    what = "legible coefficients" if not seq.relations else "reading"
    verb = ("equal" if what.endswith("s") else "equals") if cmp.matches else "DIFFER(S) FROM"
    return (f"Check: our corrected {what} of the seed's ({number}) {verb} the derivation"
            f" (symbolic difference {'0' if cmp.matches else 'nonzero'}).")  # fmt: skip


def _literal_line(defect: sd.Defect, dv: s.Derivation) -> str:
    """The derivation minus the seed's text read literally, with this defect only."""
    cmp = sd.compare_literal(defect, dv)
    nonzero = [r for r in cmp.residuals if r != 0]
    if not nonzero:
        return "Read literally, the printed form equals the derivation: the defect is cosmetic."
    res = r",\quad ".join(render_expr(r, "latex") for r in nonzero)
    return ("Read literally (this defect only), the printed form differs from the"
            f" derivation:\n\n$$\\text{{derived}} - \\text{{printed}} = {res}$$")  # fmt: skip


def _summary(defects: Sequence[sd.Defect]) -> list[str]:
    lines = ["| kind | count | where |", "| --- | --- | --- |"]
    for kind in sd.KINDS:
        items = [d for d in defects if d.kind == kind]
        if items:
            where = "; ".join(d.location for d in items)
            lines.append(f"| {kind} | {len(items)} | {where} |")
    return lines


def _status(dv: s.Derivation) -> list[str]:
    groups: dict[str, list[int]] = {}
    for k, seq in sd.transcriptions().items():
        groups.setdefault(seq.legibility, []).append(k)
    label = {"legible": "legible as printed", "partial": "legible once the defects below are"
             " corrected (brackets, symbols, completed parts)", "cut off": "cut off (only some"
             " coefficients legible)", "missing": "not printed"}  # fmt: skip
    lines = ["| seed's text | equations |", "| --- | --- |"]
    for key in ("legible", "partial", "cut off", "missing"):
        if key in groups:
            lines.append(f"| {label[key]} | {_ranges(groups[key])} |")
    return lines


def _ranges(numbers: Sequence[int]) -> str:
    out: list[str] = []
    start = prev = numbers[0]
    for k in [*numbers[1:], None]:
        if k is not None and k == prev + 1:
            prev = k
            continue
        out.append(f"{start}" if start == prev else f"{start}-{prev}")
        if k is not None:
            start = prev = k
    return ", ".join(out)


ThetaColumn = list[tuple[str, sp.Expr, float]]


def dropped_theta_terms(derivation: s.Derivation | None = None
                        ) -> tuple[ThetaColumn, dict[str, np.ndarray]]:  # fmt: skip
    """The theta column of the Jacobian that eqs. (60)-(62) drop, and the eigenvalues.

    Returns
    -------
    terms : list of (name, symbolic value, value for eq. 56)
        ``d(dv_m/dt)/dtheta``, ``d(domega/dt)/dtheta``, ``d(dxi/dt)/dtheta`` at the upright
        equilibrium (all states and inputs zero), in the seed's symbols (1/s^2 units:
        m/s^2 per rad and rad/s^2 per rad).
    eigenvalues : dict
        ``"seed"``: eigenvalues of the seed's model (60)-(62) in ``(v_m, omega, xi)``;
        ``"jacobian"``: of the Jacobian in ``(theta, v_m, omega, xi)`` (rad/s), both with
        the parameters of eq. (56), computed from the derivation.
    """
    dv = derivation if derivation is not None else s.derive()
    upright = {s.theta: 0, s.v_m: 0, s.omega: 0, s.xi: 0, s.V_x: 0, s.V_psi: 0}
    num = {sd.to_seed(lhs): rhs for lhs, rhs in dv.equations[56].relations}
    names = ("dv_m/dt", "domega/dt", "dxi/dt")
    terms: list[tuple[str, sp.Expr, float]] = []
    rows = [sd.to_seed(dv.rhs(k)) for k in (53, 54, 55)]

    def partial(rhs: sp.Expr, x: sp.Expr) -> sp.Expr:
        # d rhs/dx at the upright equilibrium; the other variables are set first (cheaper).
        others = {k: v for k, v in upright.items() if k != x}
        return sp.diff(rhs.subs(others), x).subs(x, 0)

    for name, rhs in zip(names, rows, strict=True):
        col = sp.factor(partial(rhs, s.theta))
        terms.append((f"d({name})/dtheta", col, float(col.subs(num))))
    states = (s.theta, s.v_m, s.omega, s.xi)
    A = np.zeros((4, 4))
    A[0, 2] = 1.0  # d theta/dt = omega (eq. 48)
    for i, rhs in enumerate(rows, start=1):
        rhs_num = rhs.subs(num)
        for j, x in enumerate(states):
            A[i, j] = float(partial(rhs_num, x))
    eig_full = np.linalg.eigvals(A)
    eig_seed = np.linalg.eigvals(A[1:, 1:])
    order = lambda ev: ev[np.lexsort((ev.imag, -ev.real))]  # noqa: E731
    return terms, {"seed": order(eig_seed), "jacobian": order(eig_full)}


def _fmt_eig(ev: np.ndarray) -> str:
    parts = []
    for z in ev:
        # Round-off of an exact zero eigenvalue (the seed's model has one) prints as 0.
        re = f"{z.real:+.4f}" if abs(z.real) > 5e-12 else "0"
        parts.append(re if abs(z.imag) < 1e-12 else f"{re} {z.imag:+.4f}j")
    return ", ".join(parts)


def _linear_section(dv: s.Derivation) -> list[str]:
    terms, eig = dropped_theta_terms(dv)
    lines = [
        '## The seed\'s "linearisation" (60)-(62)',
        "",
        "The seed sets theta = 0 in (53)-(55). At theta = 0 every remaining term is linear in"
        " v_m, omega, xi, V_x, V_psi, so its coefficients are exact partial derivatives at"
        " the upright equilibrium; but every term in theta is deleted, and theta is not a"
        " state of (60)-(62). The Jacobian about the upright equilibrium (all states and"
        " inputs zero) has, in addition, this theta column (the gravity terms), derived"
        " from (53)-(55):",
        "",
    ]
    for name, expr, value in terms:
        approx = f" \\approx {value:.10g}" if expr != 0 else ""
        lines += [f"$${_md_name(name)} = {render_expr(expr, 'latex')}{approx}$$", ""]
    lines += [
        "with the values of (56) (m/s^2 per rad for v_m, 1/s^2 for omega), together with"
        " d(theta)/dt = omega (eq. 48). The model with theta restored, in (theta, v_m, omega,"
        " xi), is unstable; the seed's has no unstable eigenvalue:",
        "",
        "| model | eigenvalues (rad/s), parameters of (56) |",
        "| --- | --- |",
        f"| seed's (60)-(62), states (v_m, omega, xi) | {_fmt_eig(eig['seed'])} |",
        f"| Jacobian, states (theta, v_m, omega, xi) | {_fmt_eig(eig['jacobian'])} |",
        "",
        "`geeros linearize` prints the Jacobian for any parameter set;"
        " `geeros linearize --seed-style` prints (60)-(62).",
        "",
        "### Rounding of the printed coefficients",
        "",
        "The seed prints 10 digits, but its values differ from the exact values of the"
        " derivation (parameters of (56)) by up to about 6e-5 relative; the project"
        " reproduces them to 1e-4 relative (`tests/test_linear.py`).",
        "",
        "| eq. | term | seed prints | derivation | relative difference |",
        "| --- | --- | --- | --- | --- |",
    ]
    diffs = sd.linear_differences(dv)
    for k, name, printed, exact, rel in diffs:
        lines.append(f"| ({k}) | {_md_escape(name)} | {printed:.10g} | {exact:.10g} |"
                     f" {rel:+.2e} |")  # fmt: skip
    worst = max(abs(r) for *_, r in diffs)
    lines += ["", f"Largest relative difference: {worst:.2e}.", ""]
    return lines


#: States for the size table of the non-holonomic entry: (en, theta deg, v_m, omega, xi).
NONHOLONOMIC_CASES = (
    ("normal driving: 30 cm/s, 45 deg/s, 3 deg of tilt", 3.0, 0.3, 0.0, np.radians(45.0)),
    ("fast spin with tilt: 360 deg/s (the API's limit), 20 deg", 20.0, 0.3, 0.0,
     np.radians(360.0)),
    ("a fall while turning: 60 deg, 5 rad/s, 90 deg/s, 50 cm/s", 60.0, 0.5, 5.0,
     np.radians(90.0)),
)  # fmt: skip


def nonholonomic_sizes() -> list[tuple[str, float, float, float, float]]:
    """Size of the terms the seed drops at :data:`NONHOLONOMIC_CASES` (eq. 56, V = 0).

    Returns rows ``(case, force at the axle N, yaw torque N m, error in dv_m/dt m/s^2,
    error in dxi/dt rad/s^2)``: the dropped generalised forces (the theta_m equation's
    divided by R) and the seed's acceleration minus the exact model's.
    """
    from geeros.model.numeric import GeerosModel
    from geeros.params import preset

    p = preset("document")
    seed = GeerosModel(p, backend="numpy", equations="seed")
    exact_m = GeerosModel(p, backend="numpy")
    rows = []
    for name, th_deg, v, om, xi in NONHOLONOMIC_CASES:
        th = np.radians(th_deg)
        x = np.array([0, 0, 0, 0, th, v, om, xi], float)
        force = p.M * p.a / 2 * np.sin(th) * xi**2  # (theta_m row) / R
        torque = -p.M * p.a / 2 * np.sin(th) * v * xi
        d = seed.f(0, x, np.zeros(2)) - exact_m.f(0, x, np.zeros(2))
        rows.append((name, float(force), float(torque), float(d[5]), float(d[7])))
    return rows


def _nonholonomic_section() -> list[str]:
    from geeros.model import exact

    dropped = exact.dropped_terms()
    names = (r"\Delta F_{\theta_m}", r"\Delta F_{\theta}", r"\Delta F_{\psi}")
    lines = [
        "## The rolling constraint is non-holonomic: terms that do no work are dropped",
        "",
        "What the seed does: it substitutes the rolling constraints (4)-(5),"
        " x' = R theta_m' cos(psi) and y' = R theta_m' sin(psi), into the kinetic energy"
        " (16) -> (17) and applies Lagrange's equations (23)-(25) to the reduced Lagrangian"
        " (22) in (theta_m, theta, psi).",
        "",
        "Why it is wrong: the substitution is valid for a holonomic constraint, one that"
        " can be integrated into a relation between coordinates. These cannot: x and y"
        " depend on the path, not on theta_m and psi alone (drive forward, turn, drive"
        " back, turn back: theta_m and psi return, x and y do not). For such a constraint"
        " the equations of the reduced Lagrangian miss the terms that the constraint"
        " forces (the ground's lateral and longitudinal grip on the wheels) bring into the"
        " (theta_m, theta, psi) equations. Those terms do no work, so the seed's"
        " equations conserve energy, are mirror-symmetric and have the right"
        " linearisation about the upright equilibrium: none of these checks can see"
        " them.",
        "",
        "Correction: the equations derived with a method valid for non-holonomic systems"
        " (`geeros.model.exact`): Kane's method with the axle centre's velocity as"
        " dependent speeds, and, independently, Lagrange's equations in the"
        " unconstrained coordinates (x_m, y_m, psi, theta_m, theta) with multipliers for"
        " (4)-(5), eliminated by projection on the admissible velocities. Both give the"
        " same mass matrix as the seed (the reduced kinetic energy is right) and this"
        " difference in the generalised forces (exact minus the seed's, in the rows of"
        " (23)-(25)), the whole difference:",
        "",
    ]
    for name, expr in zip(names, dropped, strict=True):
        lines += [f"$${name} = {render_expr(expr, 'latex')}$$", ""]
    lines += [
        "that is +M (a/2) R sin(theta) xi^2 in the wheel equation (the centrifugal force"
        " of the tilted body's centre of gravity, M (a/2) sin(theta) xi^2, taken by the"
        " ground at the wheels) and -M (a/2) R sin(theta) theta_m' xi in the yaw equation"
        " (the lateral grip that makes the centre of gravity turn with the robot). They"
        " vanish without yaw (xi = 0) or without tilt (theta = 0), where the seed is"
        " right. Their size, with the parameters of (56) and V = 0:",
        "",
        "| case | force at the axle (N) | yaw torque (N m) | error in dv_m/dt (m/s^2)"
        " | error in dxi/dt (rad/s^2) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, force, torque, dv, dxi in nonholonomic_sizes():
        lines.append(f"| {name} | {force:.3g} | {torque:.3g} | {dv:.3g} | {dxi:.3g} |")
    lines += [
        "",
        "The seed's body is also not a rigid body: its rotational energy (18) has"
        " J_psi psi'^2 / 2 whatever the tilt, which takes the body's inertia about its"
        " forward axis (J_roll) equal to J_psi; with J_theta = 5 J_psi no rigid body has"
        " these inertias (J_roll + J_psi >= J_theta). The exact model has the full body"
        " (J_theta, J_psi, J_roll, each central) and each wheel's inertia J_Wd about a"
        " diameter; the defaults J_roll = J_psi, J_Wd = 0 keep the seed's system, and the"
        " preset `rigid` is a consistent body.",
        "",
        "The exact model is the default everywhere; the seed's equations stay available"
        " as printed: `--equations seed` on `geeros model eval`, `geeros linearize`,"
        ' `geeros simulate` and `geeros serve`, `[model] equations = "seed"` in a'
        " scenario. The numbered equations (1)-(62) are the seed's derivation.",
        "",
    ]
    return lines


def _md_name(name: str) -> str:
    """``d(dv_m/dt)/dtheta`` as LaTeX."""
    inner = name[2:].split(")/d")[0]  # dv_m/dt
    sym = inner[1:].split("/")[0]
    head, sep, tail = sp.latex(sp.Symbol(sym)).partition("_")
    return rf"\frac{{\partial \dot{{{head}}}{sep}{tail}}}{{\partial \theta}}"


#: Generated errata by derivation (the derivation is immutable in practice; the entry
#: keeps it alive so that its id is not reused).
_ERRATA: dict[int, tuple[s.Derivation, str]] = {}


def errata_markdown(derivation: s.Derivation | None = None) -> str:
    """The text of ``docs/errata.md``, generated from :mod:`~geeros.model.seed` and the
    derivation (computed once per derivation: a few seconds)."""
    dv = derivation if derivation is not None else s.derive()
    if id(dv) not in _ERRATA:
        _ERRATA[id(dv)] = (dv, _errata_markdown(dv))
    return _ERRATA[id(dv)][1]


def _errata_markdown(dv: s.Derivation) -> str:
    defects = sd.defects()
    out = [
        '# Errata of "Equations du robot Geeros"',
        "",
        "<!-- Generated from geeros.model.seed and geeros.model.symbolic by"
        " `python -m geeros.model.printing` (or `geeros model errata --write"
        " docs/errata.md`): do not edit. tests/test_symbolic.py fails when it is stale. -->",
        "",
        "Every place where the seed's text is wrong, garbled, cut off or inconsistent, with"
        " the correction. How it was found: every equation the seed prints legibly is"
        " transcribed in SymPy (`geeros.model.seed`) and compared symbolically with the"
        " project's derivation (`geeros.model.symbolic`), with the seed's single motor"
        " constant K = K_t = K_b and no external forces (Q = 0); the corrected reading of"
        " every legible equation equals the derivation, and where a defect is a wrong"
        " symbol or sign the literal printed form is shown to differ from it. The"
        " equations below are rendered from the derivation, in the seed's symbols; quotes"
        " of the seed are verbatim, abridged with \\ldots, with `$$ $$` where the seed"
        " breaks a formula across lines."
        " Equation numbers are the project's references (see the entry on missing"
        " numbers).",
        "",
        "## Summary",
        "",
        *_summary(defects),
        "",
        "## Transcription",
        "",
        *_status(dv),
        "",
        "## Defects",
        "",
    ]
    rendered: dict[int, int] = {}  # equation -> the defect under which it is rendered
    for i, dft in enumerate(defects, start=1):
        out += [f"### {i}. {dft.location[0].upper()}{dft.location[1:]}: {dft.kind}", ""]
        out += ["The seed prints:", "", _quote(dft.printed), ""]
        out += ["Correction:", "", dft.correction, ""]
        out += [_md_escape(dft.explanation), ""]
        if dft.literal is not None:
            out += [_literal_line(dft, dv), ""]
        for k in dft.shown:
            if k in rendered:
                out += [f"({k}) as derived: see defect {rendered[k]}.", ""]
                continue
            rendered[k] = i
            shown = dv.equations[k] if k < 50 else _display_form(dv.equations[k])
            out += ["As derived:", "", render_equation(shown, "markdown", seed_notation=True), "",
                    _check_line(k, dv), ""]  # fmt: skip
    out += _nonholonomic_section()
    out += _linear_section(dv)
    return "\n".join(out).rstrip("\n") + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m geeros.model.printing [--check] [PATH]``: regenerate or check the errata.

    Writes ``docs/errata.md`` (or ``PATH``); with ``--check``, writes nothing and returns 1
    when the file differs from what the derivation gives.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    check = "--check" in args
    paths = [a for a in args if a != "--check"]
    path = Path(paths[0]) if paths else ERRATA_PATH
    text = errata_markdown()
    if check:
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            print(f"stale errata: {path} (regenerate with python -m geeros.model.printing)")
            return 1
        return 0
    write_text_atomic(path, text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
