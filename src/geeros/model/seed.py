"""Our transcription of the seed's printed equations, the list of its defects, the comparison.

The seed, "Equations du robot Geeros", was written in a computer-algebra tool and converted
to text; its physics is right but its text is not. The transcription and the defects are
data, reviewable against the seed line by line (``seed_data/``, read with :mod:`tomllib`);
this module loads them into SymPy and compares them with the derivation:

* :func:`transcriptions` (``seed_data/transcriptions.toml``): for every equation where the
  seed is legible, our reading of what it prints, with the conversion's defects corrected
  (:attr:`SeedEquation.relations`); cut-off equations keep what is legible as coefficients
  (:attr:`SeedEquation.terms`).
* :func:`defects` (``seed_data/defects.toml``): every place where the seed's text is wrong,
  garbled, cut off or inconsistent, with the correction (the source of ``docs/errata.md``);
  where a defect reads as a formula, the equation as printed with that defect
  (:attr:`Defect.literal`).
* :func:`compare`: symbolic comparison of a transcription with :func:`~geeros.model.
  symbolic.derive`, after ``K_t = K_b = K`` and ``Q = 0`` (the seed's model).
* :data:`SEED_LINEAR`: the coefficients printed in eqs. (60)-(62).

Notation of the transcriptions (the names of :func:`seed_names`): the seed's
``\\frac{d}{dt} f(t)`` is ``D(f)``, its second derivative ``D(f, 2)``; functions of time are
written without ``(t)``; the seed's ``J_w`` (lower case) is our ``J_W`` where it means the
wheel inertia (eqs. 53-54) and our ``f_w`` where it means the wheel friction (eqs. 38, 44,
46, see :func:`defects`); its ``\\Psi``, ``\\Theta`` are our ``psi``, ``theta``. The
expressions are parsed by :func:`parse`, which accepts only those names, numbers and
arithmetic (nothing else is evaluated).

This module imports SymPy and is never imported by ``import geeros``.
"""

from __future__ import annotations

import io
import os
import re
import tokenize
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, get_args

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.parsing.sympy_parser import auto_number, parse_expr

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.model import symbolic as s

Kind = Literal["garbled", "wrong symbol", "cut off", "sign", "missing", "inconsistent",
               "linearisation"]  # fmt: skip
KINDS: tuple[Kind, ...] = ("garbled", "wrong symbol", "cut off", "sign", "missing",
                           "inconsistent", "linearisation")  # fmt: skip
Legibility = Literal["legible", "partial", "cut off", "missing"]

Relation = tuple[sp.Expr, sp.Expr]

#: The data files: our transcription (eqs. 1-62) and the defects of the seed's text.
DATA_DIR = Path(__file__).with_name("seed_data")
TRANSCRIPTIONS_PATH = DATA_DIR / "transcriptions.toml"
DEFECTS_PATH = DATA_DIR / "defects.toml"


@dataclass(frozen=True)
class SeedEquation:
    """Our transcription of one numbered equation of the seed.

    Attributes
    ----------
    number : int
        Equation number (the project's reference; see :func:`defects` for the ones the
        seed does not print).
    legibility : {"legible", "partial", "cut off", "missing"}
        ``"partial"``: part of the printed text is garbled or cut off and was completed
        (the note says from where); ``"cut off"``: only :attr:`terms` are legible;
        ``"missing"``: nothing is printed.
    relations : tuple of (lhs, rhs)
        Our reading, defects corrected, in the seed's symbols (single ``K``, no ``Q``).
    terms : tuple of (factor, coefficient)
        For cut-off equations: legible coefficients of ``factor`` in relation 0's
        left-hand side (for ``expr = 0`` equations) or right-hand side.
    note : str
        Where completed parts come from.
    """

    number: int
    legibility: Legibility
    relations: tuple[Relation, ...] = ()
    terms: tuple[Relation, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class Defect:
    """One defect of the seed's text.

    Attributes
    ----------
    numbers : tuple of int
        The equations concerned (empty for the variable list and the prose).
    kind : str
        One of :data:`KINDS`.
    location : str
        Where, in words (``"eq. 38"``, ``"variable list"``).
    printed : str
        What the seed prints, verbatim (its LaTeX, abridged with ``\\ldots``; ``$$ $$``
        marks its line breaks), or a note in parentheses when there is nothing to quote.
    correction : str
        The correction, in Markdown (formulas in ``$$ $$``); the errata adds the equations
        of :attr:`shown` as derived.
    explanation : str
        Why it is wrong and how the correction was checked.
    show : tuple of int, optional
        Equations to render from the derivation, if not :attr:`numbers`.
    literal : tuple of (lhs, rhs), optional
        Where the defect reads as a formula: equation ``numbers[0]`` as printed with this
        defect only (our reading otherwise), so that the comparison isolates it.
    """

    numbers: tuple[int, ...]
    kind: Kind
    location: str
    printed: str
    correction: str
    explanation: str
    show: tuple[int, ...] | None = None
    literal: tuple[Relation, ...] | None = field(default=None, compare=False, repr=False)

    @property
    def shown(self) -> tuple[int, ...]:
        """Equations the errata renders from the derivation (default: :attr:`numbers`)."""
        return self.numbers if self.show is None else self.show


# --- Comparison with the derivation -------------------------------------------------------


def seed_substitution() -> dict[sp.Symbol, sp.Expr]:
    """Our model -> the seed's: ``K_t = K_b = K`` and no external forces ``Q``."""
    return {**s.seed_symbols(), s.Q_theta_m: 0, s.Q_theta: 0, s.Q_psi: 0}


def to_seed(expr: sp.Expr) -> sp.Expr:
    """An expression of the derivation in the seed's symbols (see :func:`seed_substitution`)."""
    return sp.sympify(expr).subs(seed_substitution())


def _reduce_trig(poly: sp.Expr) -> sp.Expr:
    """Reduce a polynomial in sin(u), cos(u) modulo sin(u)^2 + cos(u)^2 = 1, expanded."""
    if any(f.args[0].is_Mul for f in poly.atoms(sp.sin, sp.cos)):
        poly = sp.expand_trig(poly)  # multiple angles, e.g. sin(2 theta), from sp.solve
    poly = sp.expand(poly)
    sines = set(poly.atoms(sp.sin))
    for sn in sines:
        cs = sp.cos(sn.args[0])
        poly = poly.replace(
            lambda e, sn=sn: e.is_Pow and e.base == sn and e.exp.is_Integer and e.exp >= 2,
            lambda e, sn=sn, cs=cs: sn ** (e.exp % 2) * (1 - cs**2) ** (e.exp // 2),
        )
        poly = sp.expand(poly)
    return poly


def residual(derived: sp.Expr, transcribed: sp.Expr) -> sp.Expr:
    """``derived - transcribed`` simplified; zero exactly when the two are equal.

    ``derived`` is taken to the seed's symbols first (:func:`to_seed`). The difference is
    brought to one fraction, its numerator expanded and reduced with
    ``sin^2 + cos^2 = 1``: exact for the rational-trigonometric expressions of the
    derivation, and fast enough for eqs. (53)-(54). A nonzero result is returned
    simplified, so that it can be printed in the errata.

    Examples
    --------
    >>> from geeros.model.symbolic import R, theta_m, D
    >>> residual(R * D(theta_m), D(theta_m) * R)
    0
    >>> residual(sp.sin(theta_m) ** 2, 1 - sp.cos(theta_m) ** 2)
    0
    """
    diff = sp.expand(to_seed(derived) - sp.sympify(transcribed))
    if diff == 0:
        return sp.Integer(0)
    num, den = sp.fraction(sp.together(diff))
    if _reduce_trig(num) == 0:
        return sp.Integer(0)
    return sp.factor(sp.together(_reduce_trig(num) / den))


@dataclass(frozen=True)
class Comparison:
    """Result of :func:`compare` for one equation: one residual per checked item."""

    number: int
    residuals: tuple[sp.Expr, ...]
    checked: tuple[str, ...]

    @property
    def matches(self) -> bool:
        """Whether every checked item equals the derivation (residual zero)."""
        return bool(self.residuals) and all(r == 0 for r in self.residuals)


def compare_relations(derived: tuple[Relation, ...], transcribed: tuple[Relation, ...],
                      number: int = 0) -> Comparison:  # fmt: skip
    """Compare two lists of ``(lhs, rhs)`` relations item by item.

    The left-hand sides must be the same object (a symbol, a function or a derivative);
    the right-hand sides are compared with :func:`residual`. For ``(expr, 0)`` relations
    (eqs. 38-46) the expressions themselves are compared: the seed's normalisation of
    those equations is the derivation's (Lagrange's side minus the forces).
    """
    if len(derived) != len(transcribed):
        return Comparison(number, (sp.Symbol("count_differs"),), ("number of relations",))
    res: list[sp.Expr] = []
    what: list[str] = []
    for k, ((dl, dr), (tl, tr_)) in enumerate(zip(derived, transcribed, strict=True)):
        if dr == 0 and tr_ == 0:
            res.append(residual(dl, tl))
            what.append(f"relation {k + 1} (= 0)")
            continue
        res.append(sp.Integer(0) if to_seed(dl) == tl else to_seed(dl) - tl)
        what.append(f"relation {k + 1} left side")
        res.append(residual(dr, tr_))
        what.append(f"relation {k + 1} right side")
    return Comparison(number, tuple(res), tuple(what))


def compare_terms(derived: tuple[Relation, ...], terms: tuple[Relation, ...],
                  number: int = 0) -> Comparison:  # fmt: skip
    """Compare the legible coefficients of a cut-off equation with the derivation."""
    lhs, rhs = derived[0]
    expr = sp.expand(to_seed(lhs if rhs == 0 else rhs))
    res = tuple(residual(expr.coeff(factor), coeff) for factor, coeff in terms)
    return Comparison(number, res, tuple(f"coefficient of {factor}" for factor, _ in terms))


def compare(number: int, derivation: s.Derivation | None = None) -> Comparison:
    """Compare our transcription of equation ``number`` with the derivation.

    Parameters
    ----------
    number : int
        Equation number; must have something legible (see :func:`transcriptions`).
    derivation : Derivation, optional
        The result of :func:`~geeros.model.symbolic.derive` (derived if omitted).

    Raises
    ------
    NotComparableError
        If the seed prints nothing comparable for ``number``.
    """
    dv = derivation if derivation is not None else s.derive()
    seq = transcriptions()[number]
    derived = dv.equations[number].relations
    if seq.relations:
        return compare_relations(derived, seq.relations, number)
    if seq.terms:
        return compare_terms(derived, seq.terms, number)
    raise NotComparableError(_t("eq. {number} has nothing legible to compare", number=number))


def compare_literal(defect: Defect, derivation: s.Derivation | None = None) -> Comparison:
    """Compare a defect's literal printed form with the derivation (it must differ)."""
    if defect.literal is None:
        raise NotComparableError(
            _t("the defect at {location} has no literal printed form", location=defect.location)
        )
    dv = derivation if derivation is not None else s.derive()
    number = defect.numbers[0]
    return compare_relations(dv.equations[number].relations, defect.literal, number)


def linear_differences(derivation: s.Derivation | None = None
                       ) -> list[tuple[int, str, float, float, float]]:  # fmt: skip
    """Printed vs exact coefficients of eqs. (60)-(62).

    Returns
    -------
    list of (number, term, printed, exact, relative difference)
        ``exact`` is the derivation's value with the parameters of eq. (56); the relative
        difference is ``(printed - exact) / |exact|``.
    """
    dv = derivation if derivation is not None else s.derive()
    names = seed_names()
    out = []
    for k, row in zip((60, 61, 62), SEED_LINEAR.values(), strict=True):
        rhs = sp.expand(to_seed(dv.rhs(k)))
        for name, printed in row.items():
            exact = float(rhs.coeff(names[name]))
            out.append((k, name, printed, exact, (printed - exact) / abs(exact)))
    return out


# --- The names the data files use ----------------------------------------------------------

#: The seed's name F_{theta n} in eq. (36), a misprint of F_{theta m}.
F_theta_n = sp.Symbol("F_theta_n", real=True)
#: The seed's V_w(t) in eq. (55), a misprint of V_psi(t).
V_w = sp.Function("V_w", real=True)(s.t)
#: Positions of the body's centre of gravity and of the wheels (eqs. 7-15), as the
#: derivation names them.
_POSITIONS = ("x", "y", "z", "x_RD", "y_RD", "z_RD", "x_RG", "y_RG", "z_RG")


def _name(obj: sp.Expr) -> str:
    """The data files' name of a symbol or function of time (``theta_m``, not ``theta_m(t)``)."""
    return obj.name if isinstance(obj, sp.Symbol) else type(obj).__name__


@cache
def seed_names() -> Mapping[str, Any]:
    """Every name an expression of the data files may use, and what it stands for.

    The seed's parameters (eq. 56: one motor constant ``K``, no ``K_t``, ``K_b``), its
    functions of time (``theta_m`` stands for ``theta_m(t)``), the named results of eqs.
    (16)-(37) (``T1``, ``T2``, ``U``, ``L`` the Lagrangian, ``F_theta_m`` ...), the positions
    of eqs. (7)-(15), the seed's misprints ``F_theta_n`` and ``V_w``, and the functions
    ``cos``, ``sin`` and ``D`` (time derivative, ``D(f, k)`` of order ``k``).
    """
    params = [p for p in s.SEED_PARAM_SYMBOLS if p not in (s.K_t, s.K_b, s.L_ind)] + [s.K]
    functions = [s.theta_m, s.theta, s.psi, s.theta_RD, s.theta_RG, s.x_m, s.y_m, s.z_m,
                 s.V_RD, s.V_RG, s.V_x, s.V_psi, s.i_RD, s.i_RG, s.v_m, s.omega, s.xi, V_w,
                 *(sp.Function(nm)(s.t) for nm in _POSITIONS)]  # fmt: skip
    named = [s.T1_s, s.T2_s, s.U_s, s.L_s, s.F_theta_m_s, s.F_theta_s, s.F_psi_s, s.F_RD_s,
             s.F_RG_s, F_theta_n]  # fmt: skip
    names: dict[str, Any] = {_name(x): x for x in (*params, *functions, *named)}
    return MappingProxyType({**names, "cos": sp.cos, "sin": sp.sin, "D": s.D})  # read-only


# --- Parsing --------------------------------------------------------------------------------


class NotComparableError(GeerosInputError):
    """An equation or a defect that the seed prints nothing comparable for."""


class SeedDataError(GeerosInputError):
    """A data file of the seed's transcription or defects is malformed."""


_OPERATORS = frozenset({"+", "-", "*", "/", "**", "(", ")", ","})
_NUMBER = re.compile(r"(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?")
_LAYOUT = frozenset({tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER})
# What SymPy's auto_number transformation writes; nothing else, not even builtins.
_GLOBALS = {"Integer": sp.Integer, "Float": sp.Float, "Rational": sp.Rational}


def parse(text: str, names: Mapping[str, Any], where: str = "expression") -> sp.Expr:
    """Parse one expression of the data files into SymPy.

    Only the ``names`` (see :func:`seed_names`), numbers, ``+ - * / **``, brackets and
    commas are accepted: the text is checked token by token before SymPy evaluates it, with
    no builtins. Line breaks and runs of spaces are one space. ``1/2`` is the exact
    rational.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"R*D(theta_m)*cos(psi)"``.
    names : mapping
        What each name stands for.
    where : str
        Where the text comes from, for the error message (file and record).

    Raises
    ------
    SeedDataError
        Unknown names (all of them named), other tokens, or text SymPy cannot evaluate to
        an expression.

    Examples
    --------
    >>> parse("(1/2)*m*g*D(theta_m, 2)", seed_names())
    g*m*Derivative(theta_m(t), (t, 2))/2
    """
    flat = " ".join(text.split())
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(flat).readline))
    except (tokenize.TokenError, SyntaxError) as exc:
        raise SeedDataError(
            _t("{where}: cannot read {flat!r}: {exc}", where=where, flat=flat, exc=exc)
        ) from None
    unknown = sorted({t.string for t in tokens if t.type == tokenize.NAME} - names.keys())
    if unknown:
        raise SeedDataError(_t(
            "{where}: unknown symbol{value} {unknown} in {flat!r}",
            where=where,
            value='s' if len(unknown) > 1 else '',
            unknown=', '.join(unknown),
            flat=flat
        ))  # fmt: skip
    for tok in tokens:
        if not (tok.type in _LAYOUT or tok.type == tokenize.NAME
                or (tok.type == tokenize.OP and tok.string in _OPERATORS)
                or (tok.type == tokenize.NUMBER and _NUMBER.fullmatch(tok.string))):  # fmt: skip
            raise SeedDataError(
                _t(
                    "{where}: {string!r} is not allowed in {flat!r}",
                    where=where,
                    string=tok.string,
                    flat=flat,
                )
            )
    try:
        expr = parse_expr(flat, local_dict=dict(names), transformations=(auto_number,),
                          global_dict={"__builtins__": {}, **_GLOBALS})  # fmt: skip
    except Exception as exc:  # SymPy raises many kinds of errors on ill-formed input
        raise SeedDataError(
            _t("{where}: cannot evaluate {flat!r}: {exc}", where=where, flat=flat, exc=exc)
        ) from None
    if not isinstance(expr, sp.Expr):
        raise SeedDataError(_t("{where}: {flat!r} is not an expression", where=where, flat=flat))
    return expr


# --- Reading the data files -----------------------------------------------------------------


def _text(value: str) -> str:
    """A text field: line breaks and runs of spaces are one space (as in Markdown)."""
    return " ".join(value.split())


class _Record:
    """One record of a data file, read field by field with errors naming the file and it.

    ``where`` names the record (``"file: equation record 47"``); ``key`` adds the field that
    identifies it for a reader (``"(eq. 47)"``, ``"(variable list)"``) when it has one.
    """

    def __init__(self, data: Any, where: str, fields: Mapping[str, type | tuple[type, ...]],
                 key: str | None = None, label: str = "{}"):  # fmt: skip
        if key is not None and isinstance(data, dict) and isinstance(data.get(key), str | int):
            where += f" ({label.format(_text(str(data[key])))})"
        self.where = where
        if not isinstance(data, dict):
            raise SeedDataError(
                _t("{where}: expected a table, got {data!r}", where=where, data=data)
            )
        unknown = sorted(data.keys() - fields.keys())
        if unknown:
            raise SeedDataError(_t(
                "{where}: unknown field{value} {unknown} (known: {fields})",
                where=where,
                value='s' if len(unknown) > 1 else '',
                unknown=', '.join(unknown),
                fields=', '.join(fields)
            ))  # fmt: skip
        for key, value in data.items():
            if not isinstance(value, fields[key]) or isinstance(value, bool):
                raise SeedDataError(
                    _t(
                        "{where}: field {key} = {value!r} has the wrong type",
                        where=where,
                        key=key,
                        value=value,
                    )
                )
        self.data = data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def require(self, key: str) -> Any:
        if key not in self.data:
            raise SeedDataError(_t("{where}: field {key} is missing", where=self.where, key=key))
        return self.data[key]

    def fail(self, message: str) -> SeedDataError:
        return SeedDataError(f"{self.where}: {message}")

    def number(self, value: Any) -> int:
        """An equation number, 1-62."""
        if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= 62:
            raise self.fail(f"{value!r} is not an equation number (1-62)")
        return value

    def pairs(self, key: str, names: Mapping[str, Any]) -> tuple[Relation, ...]:
        """A list of [left, right] expressions."""
        out = []
        for i, pair in enumerate(self.get(key, []), start=1):
            if not (isinstance(pair, list) and len(pair) == 2
                    and all(isinstance(x, str) for x in pair)):  # fmt: skip
                raise self.fail(f"{key} item {i} must be [left, right] expressions")
            where = f"{self.where}, {key} item {i}"
            out.append((parse(pair[0], names, where), parse(pair[1], names, where)))
        return tuple(out)


def _read(path: Path, array: str, extra: tuple[str, ...] = ()) -> dict[str, list[Any]]:
    """The arrays of tables of a data file (``[[array]]`` and ``extra``), nothing else."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SeedDataError(
            _t("{path}: cannot read: {strerror}", path=path, strerror=exc.strerror)
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise SeedDataError(_t("{path}: {exc}", path=path, exc=exc)) from None
    unknown = sorted(data.keys() - {array, *extra})
    if unknown or not isinstance(data.get(array), list):
        raise SeedDataError(_t(
            "{path}: expected [[{array}]] records only, found {value}",
            path=path,
            array=array,
            value=', '.join(unknown) or 'no ' + array
        ))  # fmt: skip
    return {key: data.get(key, []) for key in (array, *extra)}


_DEFINITION = {"name": str, "args": list, "expr": str}
_EQUATION = {"number": int, "legibility": str, "note": str, "relations": list, "terms": list,
             "substitute": list, "values": dict, "rate": str, "digits": int,
             "coefficients": dict}  # fmt: skip
_LEGIBILITIES: tuple[str, ...] = get_args(Legibility)


def _definitions(path: Path, records: list[Any]) -> dict[str, Any]:
    """The seed's names plus the file's shared sub-expressions (``[[definition]]``).

    A definition with ``args`` is a function of them (a :class:`sympy.Lambda`), so one
    printed form serves several equations (eqs. 38 and 44 differ in the voltage term).
    """
    names = dict(seed_names())
    for i, data in enumerate(records, start=1):
        rec = _Record(data, f"{path}: definition record {i}", _DEFINITION, "name")
        name = rec.require("name")
        args = rec.get("args", [])
        if not name.isidentifier() or name in names:
            raise rec.fail(f"name {name!r} is not a new identifier")
        if not all(isinstance(a, str) and a.isidentifier() and a not in names for a in args):
            raise rec.fail(f"args {args!r} must be new identifiers")
        symbols = [sp.Symbol(a) for a in args]
        body = parse(rec.require("expr"), {**names, **dict(zip(args, symbols, strict=True))},
                     rec.where)  # fmt: skip
        names[name] = sp.Lambda(tuple(symbols), body) if args else body
    return names


def _equation_records(path: Path) -> tuple[dict[str, list[Any]], list[_Record]]:
    """The raw records of the transcription file, checked field by field (no SymPy yet)."""
    raw = _read(path, "equation", ("definition",))
    records: list[_Record] = []
    seen: set[int] = set()
    for i, data in enumerate(raw["equation"], start=1):
        rec = _Record(data, f"{path}: equation record {i}", _EQUATION, "number", "eq. {}")
        number = rec.number(rec.require("number"))
        if number in seen:
            raise rec.fail(f"eq. {number} is transcribed twice")
        seen.add(number)
        legibility = rec.require("legibility")
        if legibility not in _LEGIBILITIES:
            raise rec.fail(f"legibility {legibility!r} is not one of {', '.join(_LEGIBILITIES)}")
        # Missing: nothing; cut off: legible terms; otherwise one kind of content.
        content = [k for k in ("relations", "terms", "values", "coefficients") if k in data]
        fits = {"missing": [], "cut off": ["terms"]}.get(legibility)
        if content != fits and (fits is not None or len(content) != 1 or content == ["terms"]):
            raise rec.fail(f"a {legibility!r} equation cannot hold {content or 'nothing'}")
        if ("rate" in data or "digits" in data) != ("coefficients" in data):
            raise rec.fail("coefficients go with rate and digits")
        if "substitute" in data and "relations" not in data:
            raise rec.fail("substitute goes with relations")
        records.append(rec)
    missing = sorted(set(range(1, 63)) - seen)
    if missing:
        raise SeedDataError(
            _t("{path}: no record for eq. {str}", path=path, str=", ".join(map(str, missing)))
        )
    return raw, sorted(records, key=lambda r: r.data["number"])


def _values(rec: _Record) -> tuple[Relation, ...]:
    """Eq. (56)'s parameter values, in the derivation's order; ``K`` stands for ``K_t``, ``K_b``."""
    values = rec.data["values"]
    order = ["K" if p in (s.K_t, s.K_b) else p.name for p in s.SEED_PARAM_SYMBOLS]
    if set(values) != set(order) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in values.values()
    ):
        raise rec.fail(f"values must give a number for each of {', '.join(dict.fromkeys(order))}")
    return tuple((to_seed(p), sp.Float(values[k])) for p, k in zip(s.SEED_PARAM_SYMBOLS, order,
                                                                    strict=True))  # fmt: skip


def _coefficients(rec: _Record) -> dict[str, float]:
    """The printed coefficients of a linear equation (eqs. 60-62), by variable, checked."""
    names = seed_names()
    coeffs, rate = rec.data["coefficients"], rec.data["rate"]
    if not coeffs or not all(isinstance(names.get(k), AppliedUndef) and isinstance(v, int | float)
                             and not isinstance(v, bool) for k, v in coeffs.items()):  # fmt: skip
        raise rec.fail(f"coefficients must map the seed's variables to numbers: {coeffs!r}")
    if not isinstance(names.get(rate), AppliedUndef):
        raise rec.fail(f"rate {rate!r} is not one of the seed's variables")
    return {k: float(v) for k, v in coeffs.items()}


def _linear(rec: _Record) -> tuple[Relation, ...]:
    """``D(rate) = sum of coefficient * variable``, the coefficients at the printed digits."""
    names, digits = seed_names(), rec.data["digits"]
    rhs = sum((sp.Float(c, digits) * names[k] for k, c in _coefficients(rec).items()),
              sp.Integer(0))  # fmt: skip
    return ((s.D(names[rec.data["rate"]]), rhs),)


def _equation(rec: _Record, names: Mapping[str, Any], done: Mapping[int, SeedEquation]
              ) -> SeedEquation:  # fmt: skip
    """One equation record in SymPy; ``done`` holds the equations it may substitute."""
    relations = rec.pairs("relations", names)
    if "substitute" in rec.data:
        subs = {}
        for k in rec.data["substitute"]:
            if rec.number(k) not in done:
                raise rec.fail(f"substitute: eq. {k} must come before eq. {rec.data['number']}")
            subs.update(dict(done[k].relations))
        relations = tuple((lhs, rhs.subs(subs).doit()) for lhs, rhs in relations)
    if "values" in rec.data:
        relations = _values(rec)
    if "coefficients" in rec.data:
        relations = _linear(rec)
    return SeedEquation(rec.data["number"], rec.data["legibility"], relations,
                        rec.pairs("terms", names), _text(rec.get("note", "")))  # fmt: skip


@dataclass(frozen=True)
class _Transcription:
    names: dict[str, Any]  # seed_names() and the file's definitions
    equations: dict[int, SeedEquation]


def _load(path: Path) -> _Transcription:
    raw, records = _equation_records(path)
    names = _definitions(path, raw["definition"])
    equations: dict[int, SeedEquation] = {}
    for rec in records:
        equations[rec.data["number"]] = _equation(rec, names, equations)
    return _Transcription(names, equations)


def load_transcriptions(path: str | os.PathLike[str] = TRANSCRIPTIONS_PATH
                        ) -> dict[int, SeedEquation]:  # fmt: skip
    """Read a transcription file (the format of ``seed_data/transcriptions.toml``).

    Raises
    ------
    SeedDataError
        Naming the file and the record: a missing, unknown or mistyped field, an
        equation number outside 1-62, given twice or not at all, a legibility that does not
        fit the content, an expression with an unknown name (see :func:`parse`).
    """
    return _load(Path(path)).equations


_DEFECT = {"numbers": list, "kind": str, "location": str, "printed": str,
           "correction": str, "explanation": str, "show": list, "literal": dict}  # fmt: skip
_LITERAL = {"term": str, "symbol": str, "printed": str, "relations": list}


def _literal(rec: _Record, tr: _Transcription, number: int) -> tuple[Relation, ...]:
    """The printed form of equation ``number`` with this defect only.

    ``term`` / ``printed``: our reading with that term printed otherwise; ``symbol`` /
    ``printed``: with that symbol printed otherwise; ``relations``: the whole equation.
    """
    lit = _Record(rec.data["literal"], f"{rec.where}, literal", _LITERAL)
    if sorted(lit.data) not in (["printed", "term"], ["printed", "symbol"], ["relations"]):
        raise lit.fail("give term and printed, symbol and printed, or relations")
    if "relations" in lit.data:
        return lit.pairs("relations", tr.names)
    ours = tr.equations[number].relations
    new = parse(lit.data["printed"], tr.names, lit.where)
    if "symbol" in lit.data:
        old = parse(lit.data["symbol"], tr.names, lit.where)
        if not isinstance(old, sp.Symbol | AppliedUndef):
            raise lit.fail(f"symbol {lit.data['symbol']!r} is not a symbol")
        return tuple((lhs.subs(old, new), rhs.subs(old, new)) for lhs, rhs in ours)
    old = parse(lit.data["term"], tr.names, lit.where)
    lhs, rhs = ours[0]
    return ((lhs - old + new, sp.Integer(0)),) if rhs == 0 else ((lhs, rhs - old + new),)


def _defect(rec: _Record, tr: _Transcription) -> Defect:
    numbers = tuple(rec.number(k) for k in rec.require("numbers"))
    kind = rec.require("kind")
    if kind not in KINDS:
        raise rec.fail(f"kind {kind!r} is not one of {', '.join(KINDS)}")
    texts = {k: _text(rec.require(k)) for k in ("printed", "correction", "explanation")}
    if not all(texts.values()):
        raise rec.fail("printed, correction and explanation must not be empty")
    show = tuple(rec.number(k) for k in rec.data["show"]) if "show" in rec.data else None
    literal = None
    if "literal" in rec.data:
        if not numbers or tr.equations[numbers[0]].relations == ():
            raise rec.fail("a literal form needs an equation with relations")
        literal = _literal(rec, tr, numbers[0])
    return Defect(numbers, kind, _text(rec.data["location"]), show=show, literal=literal,
                  **texts)  # fmt: skip


def load_defects(path: str | os.PathLike[str] = DEFECTS_PATH,
                 transcriptions_path: str | os.PathLike[str] = TRANSCRIPTIONS_PATH
                 ) -> tuple[Defect, ...]:  # fmt: skip
    """Read a defect file (the format of ``seed_data/defects.toml``).

    The literal forms are built on the transcription of ``transcriptions_path`` (our
    reading, and the shared sub-expressions its ``[[definition]]`` records name).

    Raises
    ------
    SeedDataError
        Naming the file and the record, as :func:`load_transcriptions`; also a kind not in
        :data:`KINDS` or an empty text.
    """
    p = Path(path)
    tp = Path(transcriptions_path)
    tr = _package() if tp == TRANSCRIPTIONS_PATH else _load(tp)
    out = []
    for i, data in enumerate(_read(p, "defect")["defect"], start=1):
        out.append(_defect(_Record(data, f"{p}: defect record {i}", _DEFECT, "location"), tr))
    return tuple(out)


@cache
def _package() -> _Transcription:
    """The package's transcription, read once per process."""
    return _load(TRANSCRIPTIONS_PATH)


def transcriptions() -> dict[int, SeedEquation]:
    """Our transcription of the seed's equations, by number.

    Every number from 1 to 62 is present; ``legibility`` says how much of it the seed
    prints. Read once per process (cheap: no simplification).
    """
    return _package().equations


@cache
def defects() -> tuple[Defect, ...]:
    """Every defect of the seed's text found by comparing it with the derivation.

    Each entry names the equations, the kind (:data:`KINDS`), what the seed prints and the
    correction. Defects that read as formulas (wrong symbols, signs, some misplaced
    brackets) carry the equation as printed with that defect alone (:attr:`Defect.literal`),
    so the tests and the errata show that the printed form differs from the derivation and
    our corrected reading (:func:`transcriptions`) equals it.
    """
    return load_defects()


def _den53() -> sp.Expr:
    """The denominator of eq. (53) as printed (without its factor R_m)."""
    den: sp.Expr = _package().names["den53"]
    return den


def _seed_linear() -> dict[str, dict[str, float]]:
    """The printed coefficients of eqs. (60)-(62), by left side (``"dv_m/dt"``)."""
    _, records = _equation_records(TRANSCRIPTIONS_PATH)
    return {f"d{r.data['rate']}/dt": _coefficients(r)
            for r in records if "coefficients" in r.data}  # fmt: skip


#: The coefficients printed in eqs. (60)-(62), exactly as the seed prints them.
SEED_LINEAR: dict[str, dict[str, float]] = _seed_linear()
