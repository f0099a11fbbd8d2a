"""Arguments of the design functions, checked: methods, periods, poles, weights.

Every check raises a :class:`~geeros.errors.GeerosInputError` naming the argument, its
value and what is allowed (numbers through :mod:`geeros.validation`). The design functions
(:mod:`geeros.control.design`) and the loop analysis (:mod:`geeros.control.blocks`) call
these before computing anything.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal

import control as ct
import numpy as np

from geeros import validation as check
from geeros.errors import GeerosInputError
from geeros.i18n import _t

if TYPE_CHECKING:
    from geeros.control.blocks import AugmentedModels

Method = Literal["discrete", "continuous"]

#: Augmented states of each block, in the order of ``K_b`` and ``K_y``.
BALANCE_STATES = ("theta", "v_m", "omega", "eta_v")
YAW_STATES = ("xi", "eta_xi")
DESIGN_STATES = BALANCE_STATES + YAW_STATES
DESIGN_INPUTS = ("V_x", "V_psi")

#: Default LQR weights by Bryson's rule, ``Q_ii = 1 / z_i,max^2``, ``R_jj = 1 / u_j,max^2``,
#: from the largest excursion we accept in normal balancing. Why these values: 20 deg of
#: tilt, 0.3 m/s of speed error and 180 deg/s of tilt rate are a firm push the robot should
#: ride out; 0.3 m of integrated speed error is the position drift after it; 180 deg/s and
#: 30 deg for the yaw rate and its integral (heading error); 6 V (the motors' rating, and
#: below the battery's +-7.4 V, Geeros.py's only limit) for ``V_x``, half of it for
#: ``V_psi`` so that turning leaves room for balancing.
#: Tighter tilt weights give faster poles (about -40 rad/s for 10 deg) that the IMU's
#: 5 Hz low-pass filter cannot follow.
BRYSON_MAX: dict[str, float] = {
    "theta": math.radians(20.0),  # rad
    "v_m": 0.3,  # m/s
    "omega": math.radians(180.0),  # rad/s
    "eta_v": 0.3,  # m
    "xi": math.radians(180.0),  # rad/s
    "eta_xi": math.radians(30.0),  # rad
    "V_x": 6.0,  # V
    "V_psi": 3.0,  # V
}


def check_method(value: str, what: str) -> Method:
    """``value`` if ``"discrete"`` or ``"continuous"``.

    Parameters
    ----------
    value : str
        The method or domain given.
    what : str
        The argument's name, for the error message.

    Returns
    -------
    Method

    Raises
    ------
    GeerosInputError
        Any other value.
    """
    check.choice(value, what, ("discrete", "continuous"))
    return value  # type: ignore[return-value]


#: Shortest control period a design accepts, s (the loop analysis steps the physics at
#: ``dt / 10`` at least; shorter periods only lose digits in the ZOH model).
MIN_DT = 1e-4
#: Largest pole magnitude accepted in s, rad/s: 30 times the Nyquist rate of 10 ms, far
#: beyond what the IMU's 5 Hz filter lets a design reach.
MAX_POLE_RAD_S = 1e4
#: Relative error at which a placement is called numerically unreliable: the gains place
#: the poles in floating point only when the plant's controllability matrix is well
#: conditioned for them (Ackermann / Kautsky-Nichols lose digits with far-away poles).
PLACEMENT_RTOL = 1e-3


def check_dt(dt: float) -> float:
    """The control period, s, in ``[MIN_DT, 0.1]`` (MIN_DT = 1e-4 s).

    Parameters
    ----------
    dt : float
        The period given, s.

    Returns
    -------
    float

    Raises
    ------
    GeerosInputError
        If ``dt`` is not a number or outside ``[MIN_DT, 0.1]`` (MIN_DT = 1e-4 s).
    """
    return check.number(dt, "dt", low=MIN_DT, high=0.1, unit="s")


def check_finite_model(models: AugmentedModels) -> None:
    """Refuse a linearisation whose matrices are not finite (parameters at a singularity).

    Parameters
    ----------
    models : AugmentedModels
        The augmented blocks, continuous and sampled.

    Raises
    ------
    GeerosInputError
        If any matrix holds a NaN or an infinity.
    """
    mats = (models.Ac_b, models.Bc_b, models.Ad_b, models.Bd_b, models.Ac_y, models.Bc_y,
            models.Ad_y, models.Bd_y)  # fmt: skip
    if not all(np.all(np.isfinite(m)) for m in mats):
        raise GeerosInputError(
            _t(
                "the linear model is not finite with these parameters (a singular combination: "
                "check the masses, inertias and R_m)"
            )
        )  # fmt: skip


_LOOP_FR = {"balance": "d'équilibre", "yaw": "de lacet"}


def check_controllable(models: AugmentedModels, method: str) -> None:
    """Refuse parameters for which a design block is not controllable.

    The rank of the controllability matrix is tested with its columns normalised
    (their scales differ by orders of magnitude).

    Parameters
    ----------
    models : AugmentedModels
        The augmented blocks.
    method : {"discrete", "continuous"}
        Test the sampled or the continuous blocks.

    Raises
    ------
    GeerosInputError
        Naming the block (balance or yaw) that is not controllable.
    """
    if method == "discrete":
        blocks = (("balance", models.Ad_b, models.Bd_b), ("yaw", models.Ad_y, models.Bd_y))
    else:
        blocks = (("balance", models.Ac_b, models.Bc_b), ("yaw", models.Ac_y, models.Bc_y))
    for name, A, B in blocks:
        C = ct.ctrb(A, B)
        # Relative rank test: the columns of the controllability matrix span very different
        # scales (B ~ 10 V^-1, A^3 B ~ 1e5), so normalise them first.
        norms = np.linalg.norm(C, axis=0)
        if (
            not np.all(np.isfinite(C))
            or np.any(norms == 0.0)
            or np.linalg.matrix_rank(C / norms, tol=1e-9) < A.shape[0]
        ):
            raise GeerosInputError(
                _t(
                    "the {name} loop is not controllable with these parameters (check K_t, K_b "
                    "and R_m: the voltage must reach the wheels)",
                    name=name,
                    _LOOP_FR=_LOOP_FR[name]
                )
            )  # fmt: skip


def _as_complex_list(poles: Sequence[complex], what: str) -> np.ndarray:
    try:
        arr = np.asarray(list(poles), dtype=complex).reshape(-1)
    except (TypeError, ValueError):
        raise GeerosInputError(
            _t("{what} poles must be numbers, got {poles!r}", what=what, poles=poles)
        ) from None
    if not np.all(np.isfinite(arr)):
        raise GeerosInputError(
            _t("{what} poles must be finite, got {arr}", what=what, arr=arr.tolist())
        )  # fmt: skip
    return arr


def check_poles(poles: Sequence[complex], n: int, what: str, domain: str) -> np.ndarray:
    """Requested closed-loop poles, checked.

    Parameters
    ----------
    poles : sequence of complex
        The poles given (rad/s in s, dimensionless in z).
    n : int
        How many the block needs (4 balance, 2 yaw).
    what : str
        The block's name, for the error message.
    domain : {"continuous", "discrete"}
        Poles in s (real part < 0 required) or in z (``|z| < 1`` required).

    Returns
    -------
    ndarray of complex, shape (n,)

    Raises
    ------
    GeerosInputError
        Poles that are not finite numbers, a wrong count, complex poles not in conjugate
        pairs, or poles that are not stable in their domain.
    """
    arr = _as_complex_list(poles, what)
    if arr.size != n:
        raise GeerosInputError(
            _t("the {what} loop needs {n} poles, got {size}", what=what, n=n, size=arr.size)
        )
    # A real gain can only give complex poles in conjugate pairs.
    if not np.allclose(np.sort_complex(arr), np.sort_complex(arr.conj()), rtol=0, atol=1e-9):
        raise GeerosInputError(
            _t(
                "{what} poles: complex poles must come in conjugate pairs, got {arr}",
                what=what,
                arr=fmt_poles(arr),
            )
        )
    if domain == "continuous" and np.any(np.abs(arr) > MAX_POLE_RAD_S):
        raise GeerosInputError(
            _t(
                "{what} poles must have |s| <= {MAX_POLE_RAD_S:g} rad/s, got {arr}",
                what=what,
                MAX_POLE_RAD_S=MAX_POLE_RAD_S,
                arr=fmt_poles(arr)
            )
        )  # fmt: skip
    if domain == "continuous" and np.any(arr.real >= 0):
        raise GeerosInputError(
            _t(
                "{what} poles must have a negative real part (s domain), got {arr}",
                what=what,
                arr=fmt_poles(arr),
            )
        )
    if domain == "discrete" and np.any(np.abs(arr) >= 1):
        raise GeerosInputError(
            _t(
                "{what} poles must lie inside the unit circle (z domain), got {arr}",
                what=what,
                arr=fmt_poles(arr),
            )
        )
    return arr


def weights(Q: Any, R: Any) -> tuple[np.ndarray, np.ndarray]:
    """The LQR weight matrices, from mappings, diagonals or matrices (or the defaults).

    Parameters
    ----------
    Q : mapping, array (6,) or (6, 6), or None
        State weights on :data:`DESIGN_STATES`: a mapping by state name (the others keep
        Bryson's default, :data:`BRYSON_MAX`), the diagonal, or the full matrix.
    R : mapping, array (2,) or (2, 2), or None
        Input weights on :data:`DESIGN_INPUTS`, 1/V^2, likewise.

    Returns
    -------
    Q : ndarray, shape (6, 6)
    R : ndarray, shape (2, 2)

    Raises
    ------
    GeerosInputError
        An unknown name, a wrong shape, a value that is not finite, a matrix that is not
        symmetric, balance-yaw cross terms in ``Q``, an off-diagonal ``R``, ``Q`` not
        positive semidefinite or ``R`` not positive definite.
    """
    q_default = np.array([1.0 / BRYSON_MAX[s] ** 2 for s in DESIGN_STATES])
    r_default = np.array([1.0 / BRYSON_MAX[s] ** 2 for s in DESIGN_INPUTS])
    Qm = _weight_matrix(Q, q_default, DESIGN_STATES, "Q")
    Rm = _weight_matrix(R, r_default, DESIGN_INPUTS, "R")
    if np.any(Qm[:4, 4:] != 0.0):
        raise GeerosInputError(
            _t(
                "Q must not couple the balance states (theta, v_m, omega, eta_v) and the yaw "
                "states (xi, eta_xi): the two loops are designed apart"
            )
        )
    if Rm[0, 1] != 0.0:
        raise GeerosInputError(_t("R must be diagonal: V_x and V_psi are designed apart"))
    if np.min(np.linalg.eigvalsh(Qm)) < -1e-12 * max(1.0, float(np.max(np.abs(Qm)))):
        raise GeerosInputError(
            _t(
                "Q must be positive semidefinite, got eigenvalues {Qm}",
                Qm=np.linalg.eigvalsh(Qm).tolist(),
            )
        )
    if np.min(np.diag(Rm)) <= 0.0:
        raise GeerosInputError(
            _t("R must be positive definite, got diagonal {Rm}", Rm=np.diag(Rm).tolist())
        )
    return Qm, Rm


def _weight_matrix(
    value: Any, default: np.ndarray, names: tuple[str, ...], what: str
) -> np.ndarray:
    n = len(names)
    if value is None:
        return np.diag(default)
    if isinstance(value, Mapping):
        diag = default.copy()
        for key, w in value.items():
            if key not in names:
                raise GeerosInputError(
                    _t(
                        "{what}: unknown name {key!r}; names: {names}",
                        what=what,
                        key=key,
                        names=", ".join(names),
                    )
                )
            diag[names.index(key)] = _number(w, f"{what}[{key}]")
        return np.diag(diag)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise GeerosInputError(
            _t("{what} must be numbers, got {value!r}", what=what, value=value)
        ) from None
    if arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise GeerosInputError(
            _t(
                "{what} must have shape ({n},) or ({n}, {n}) over {names}, got shape {shape}",
                what=what,
                n=n,
                names=", ".join(names),
                shape=arr.shape,
            )
        )
    if not np.all(np.isfinite(arr)):
        raise GeerosInputError(_t("{what} must be finite", what=what))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.max(np.abs(arr))))):
        raise GeerosInputError(_t("{what} must be symmetric", what=what))
    return arr


def _number(value: Any, what: str) -> float:
    return check.number(value, what)


def fmt_poles(arr: np.ndarray) -> str:
    """Poles as text for messages, e.g. ``"-1+2j, -1-2j, -3"``.

    Parameters
    ----------
    arr : ndarray of complex
        The poles.

    Returns
    -------
    str
    """
    return ", ".join(f"{p.real:g}{p.imag:+g}j" if p.imag else f"{p.real:g}" for p in arr)
