"""One validation layer: checks of user values that name the key path, the value and the range.

Every check returns the value in its canonical type or raises a
:class:`~geeros.errors.ValidationError` (a :class:`~geeros.errors.GeerosInputError`)
whose message, in English or French (:func:`geeros.i18n.tr`), names where the value was
given (``path``, e.g. ``"actuators.v_batt"``), the value and what is allowed. A caller
with its own error class (``ParameterError``, ``ScenarioError``...) passes it as
``error=``; it is raised with the same message.

Rules: a boolean is not a number (``True`` is refused where a number is expected); a
number must be finite unless ``finite=False``; an integer must be an ``int`` (or a float
with an integral value) of at most :data:`MAX_INTEGER` in magnitude, so a huge integer is
refused with a message instead of overflowing later in NumPy or C.

>>> number(0.5, "sensors.h_imu", low=0.0, high=2.0)
0.5
>>> try:
...     number(float("nan"), "actuators.v_batt", low=0.0, low_open=True, unit="V")
... except GeerosInputError as exc:
...     print(exc)
actuators.v_batt = nan must be a finite number > 0 V
>>> choice("rk4", "solver", ("rk4", "rk45"))
'rk4'
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, NoReturn

import numpy as np

from geeros.errors import GeerosInputError, ValidationError
from geeros.i18n import _t

__all__ = [
    "MAX_INTEGER",
    "GeerosInputError",
    "ValidationError",
    "array",
    "boolean",
    "choice",
    "fail",
    "integer",
    "number",
    "show",
    "string",
    "table",
]

#: Largest integer magnitude accepted (the compiled loop's ``int64_t``, with margin).
MAX_INTEGER = 2**53


def show(value: Any, limit: int = 80) -> str:
    """``repr(value)`` for a message, shortened: a huge integer by its digit count (its
    decimal form may not even be printable), anything else cut at ``limit`` characters."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        try:
            digits = len(str(abs(value)))
        except ValueError:  # over Python's 4300-digit conversion limit
            digits = math.floor(value.bit_length() * math.log10(2)) + 1
        return _t("<an integer of about {digits} digits>", digits=digits)
    try:
        text = repr(value)
    except ValueError:  # e.g. a NumPy object repr refusing
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fail(path: str, message: str, error: type[GeerosInputError] = ValidationError) -> NoReturn:
    """Raise ``error`` with ``message``, carrying ``path`` when it is a ValidationError."""
    if issubclass(error, ValidationError):
        raise error(message, path)
    raise error(message)


def _range_text(
    low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str
) -> str:
    u = f" {unit}" if unit else ""
    if low is not None and high is not None:
        left, right = ("(" if low_open else "["), (")" if high_open else "]")
        return _t(
            "in {left}{low:g}, {high:g}{right}{u}", left=left, low=low, high=high, right=right, u=u
        )
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}{u}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}{u}"
    return u.strip()


def number(
    value: Any,
    path: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    finite: bool = True,
    error: type[GeerosInputError] = ValidationError,
) -> float:
    """``value`` as a float, refused unless a real number (not a bool) within the range."""
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )
    if ok and isinstance(value, int | np.integer) and abs(int(value)) > MAX_INTEGER:
        ok = False  # before float(): a 400-digit integer would overflow
    v = float(value) if ok else math.nan
    bad = (
        not ok
        or (finite and not math.isfinite(v))
        or (low is not None and (v <= low if low_open else v < low))
        or (high is not None and (v >= high if high_open else v > high))
    )
    if bad:
        rng = _range_text(low, high, low_open, high_open, unit)
        what = _t("a finite number") if finite else _t("a number")
        fail(
            path,
            _t(
                "{path} = {value} must be {what}{value2}",
                path=path,
                value=show(value),
                what=what,
                value2=" " + rng if rng else "",
            ),
            error,
        )
    return v


def integer(
    value: Any,
    path: str,
    *,
    low: int | None = None,
    high: int | None = None,
    error: type[GeerosInputError] = ValidationError,
) -> int:
    """``value`` as an int (an integral float is accepted), within ``[low, high]``."""
    ok = isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        ok = True
    v = int(value) if ok else 0
    hi = MAX_INTEGER if high is None else min(high, MAX_INTEGER)
    lo = -MAX_INTEGER if low is None else max(low, -MAX_INTEGER)
    if not ok or not lo <= v <= hi:
        rng = _range_text(low, high, False, False, "") or _t(
            "of magnitude <= {MAX_INTEGER:g}", MAX_INTEGER=MAX_INTEGER
        )
        fail(
            path,
            _t("{path} = {value} must be an integer {rng}", path=path, value=show(value), rng=rng),
            error,
        )
    return v


def boolean(value: Any, path: str, error: type[GeerosInputError] = ValidationError) -> bool:
    """``value``, refused unless ``True`` or ``False``."""
    if not isinstance(value, bool | np.bool_):
        fail(
            path,
            _t("{path} = {value} must be true or false", path=path, value=show(value)),
            error,
        )
    return bool(value)


def string(value: Any, path: str, error: type[GeerosInputError] = ValidationError) -> str:
    """``value``, refused unless a string."""
    if not isinstance(value, str):
        fail(
            path,
            _t("{path} = {value} must be a string", path=path, value=show(value)),
            error,
        )
    return str(value)


def choice(
    value: Any, path: str, choices: Iterable[str], error: type[GeerosInputError] = ValidationError
) -> str:
    """``value``, refused unless one of ``choices``."""
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        known = ", ".join(repr(c) for c in options)
        fail(
            path,
            _t("{path} = {value} is not one of {known}", path=path, value=show(value), known=known),
            error,
        )
    return str(value)


def table(
    value: Any,
    path: str,
    allowed: Iterable[str] | None = None,
    required: Iterable[str] = (),
    error: type[GeerosInputError] = ValidationError,
) -> Mapping[str, Any]:
    """``value``, refused unless a mapping with only ``allowed`` keys and every ``required``."""
    if not isinstance(value, Mapping):
        fail(
            path,
            _t(
                "{path} must be a table, got {value_type}",
                path=path,
                value_type=type(value).__name__,
            ),
            error,
        )
    if allowed is not None:
        known = tuple(allowed)
        unknown = sorted(str(k) for k in value if k not in known)
        if unknown:
            fail(
                path,
                _t(
                    "{path}: unknown key(s) {unknown}; known: {known}",
                    path=path,
                    unknown=", ".join(unknown),
                    known=", ".join(known),
                ),
                error,
            )
    missing = [k for k in required if k not in value]
    if missing:
        fail(
            path,
            _t("{path}: missing key(s) {missing}", path=path, missing=", ".join(missing)),
            error,
        )
    return value


def array(
    value: Any,
    path: str,
    shape: tuple[int, ...] | None = None,
    finite: bool = True,
    low: float | None = None,
    low_open: bool = False,
    unit: str = "",
    error: type[GeerosInputError] = ValidationError,
) -> np.ndarray:
    """``value`` as a float array of ``shape`` (if given), finite, every element >= ``low``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        fail(
            path,
            _t("{path} must be an array of numbers", path=path),
            error,
        )
    if shape is not None and arr.shape != shape:
        fail(
            path,
            _t(
                "{path} must have shape {shape}, got {shape2}",
                path=path,
                shape=shape,
                shape2=arr.shape,
            ),
            error,
        )
    bad = ~np.isfinite(arr) if finite else np.zeros(arr.shape, bool)
    if low is not None:
        bad |= (arr <= low) if low_open else (arr < low)
    if np.any(bad):
        rng = _range_text(low, None, low_open, False, unit)
        fail(
            path,
            _t(
                "{path} = {value} must be finite{value2}",
                path=path,
                value=show(value),
                value2=_t(" and {rng}", rng=rng) if rng else "",
            ),
            error,
        )  # fmt: skip
    return arr
