"""Controller design on the true linearisation: LQR, pole placement, the stock gains.

The robot's program (``Geeros.py``) is a state feedback written as PI blocks. Its structure
is kept; only the six gains are designed. The linear model is
:func:`geeros.linear.linearize` (the Jacobian about upright at rest, gravity included,
unlike the seed's eqs. 60-62), split into two decoupled blocks through the input change
of eqs. (41)-(43):

* balance: states ``(theta, v_m, omega)``, input ``V_x``; augmented with the speed
  integrator ``eta_v[k+1] = eta_v[k] + dt (v_m - vref)``: ``z_b = [theta, v_m, omega,
  eta_v]``, ``V_x = -K_b z_b``;
* yaw: state ``xi``, input ``V_psi``; augmented with ``eta_xi[k+1] = eta_xi[k] + dt (xi -
  xiref)``: ``z_y = [xi, eta_xi]``, ``V_psi = -K_y z_y``.

The integrators are forward-Euler sums, as the program's ``I += K*dt2*err``; in continuous
time they are ``eta' = y - ref``. The positions ``x_m``, ``y_m``, ``psi`` and ``theta_m`` are
not fed back: each adds a free mode at ``s = 0`` (``z = 1``), not listed among the poles.

Gains are designed for ideal state feedback (the tilt taken as measured). How they do in
the loop the simulator runs (motor-shaft encoders, the 100 ms speed window, the IMU's
filter, the complementary estimator) is :func:`geeros.sim.loop.digital_loop`'s job, which
``geeros design`` prints too.

Mapping to the program's PI form (``docs/architecture.md``, "Designed controllers"):
``Kiomega = K_b[0]``, ``Kpvx = K_b[1]``, ``Kpomega = K_b[2]``, ``Kivx = K_b[3]``,
``Kpxi = K_y[0]``, ``Kixi = K_y[1]``. The stock law is exactly this with
``K_b = [-23.3, -15.3, -1.87, -6.8]``, ``K_y = [0, 2.14]``.

Examples
--------
>>> from geeros.params import preset
>>> d = stock_design(preset("document"))
>>> [complex(round(p.real, 2), round(p.imag, 2)) for p in d.poles_continuous[:2]]
[(-9.21+9.7j), (-9.21-9.7j)]
>>> d.pi_form()["Kivx"]
-6.8
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import control as ct
import numpy as np

from geeros import robot
from geeros.control.blocks import (
    AugmentedModels,
    Margins,
    augmented_models,
    closed_loop_poles,
    loop_margins,
    program_estimator_poles,
)
from geeros.control.design_inputs import (
    BALANCE_STATES,
    BRYSON_MAX,
    DESIGN_INPUTS,
    DESIGN_STATES,
    PLACEMENT_RTOL,
    YAW_STATES,
    Method,
    check_controllable,
    check_dt,
    check_finite_model,
    check_method,
    check_poles,
    fmt_poles,
    weights,
)
from geeros.control.design_result import Design
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import ParameterSet

__all__ = [
    "BALANCE_STATES",
    "BRYSON_MAX",
    "DESIGN_INPUTS",
    "DESIGN_STATES",
    "STOCK_K_B",
    "STOCK_K_Y",
    "YAW_STATES",
    "AugmentedModels",
    "Design",
    "Margins",
    "Method",
    "augmented_models",
    "closed_loop_poles",
    "loop_margins",
    "lqr",
    "place",
    "program_estimator_poles",
    "stock_design",
]

#: The program's gains (``Geeros.py`` v3.1) as the augmented state feedback.
STOCK_K_B = robot.STOCK_K_B
STOCK_K_Y = robot.STOCK_K_Y


def lqr(
    params: ParameterSet,
    Q: Any = None,
    R: Any = None,
    dt: float = 0.01,
    method: Method = "discrete",
) -> Design:
    """LQR gains for the balance and yaw loops with integral action.

    Minimises ``sum z'Qz + u'Ru`` (discrete) or ``int z'Qz + u'Ru dt`` (continuous) for
    each block; the blocks are decoupled on the linear model, so ``Q`` and ``R`` must be
    block diagonal.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters of the linearisation.
    Q : mapping, array (6,) or (6, 6), optional
        State weights on ``[theta, v_m, omega, eta_v, xi, eta_xi]``: a mapping by state
        name (missing names keep the default), the diagonal, or the full matrix
        (symmetric, positive semidefinite, no balance-yaw cross terms). Default: Bryson's
        rule on :data:`BRYSON_MAX`.
    R : mapping, array (2,) or (2, 2), optional
        Input weights on ``[V_x, V_psi]`` (1/V^2), positive definite and diagonal.
    dt : float
        Control period (s).
    method : {"discrete", "continuous"}
        ``"discrete"``: ``control.dlqr`` on the ZOH model augmented with the forward-Euler
        integrator. ``"continuous"``: ``control.lqr`` on the continuous augmented model,
        the gains then used at ``dt``. Margins are computed in the same domain.

    Returns
    -------
    Design

    Raises
    ------
    GeerosInputError
        Bad method, dt, weights (shape, sign, not positive definite), or a block that is
        not controllable with these parameters.

    Examples
    --------
    >>> from geeros.params import preset
    >>> d = lqr(preset("document"))
    >>> d.stable
    True
    """
    method = check_method(method, "method")
    Qm, Rm = weights(Q, R)
    models = _models(params, dt)
    check_controllable(models, method)
    K_b = _lqr_block(models, "b", Qm[:4, :4], Rm[:1, :1], method)
    K_y = _lqr_block(models, "y", Qm[4:, 4:], Rm[1:, 1:], method)
    return _make_design("lqr", method, params, models, K_b, K_y, weights={"Q": Qm, "R": Rm})


def place(
    params: ParameterSet,
    poles_b: Sequence[complex] | None = None,
    poles_y: Sequence[complex] | None = None,
    dt: float = 0.01,
    domain: Method = "continuous",
) -> Design:
    """Pole placement for the balance and yaw loops with integral action.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters.
    poles_b : sequence of 4 complex, optional
        Balance closed-loop poles (complex ones in conjugate pairs). Default: the stock
        law's published poles ``-9.21 +- 9.70j``, ``-1.09 +- 1.04j`` (continuous) or their
        images ``exp(s dt)`` (discrete).
    poles_y : sequence of 2 complex, optional
        Yaw closed-loop poles. Default ``-5``, ``-8`` rad/s (or their images).
    dt : float
        Control period (s).
    domain : {"continuous", "discrete"}
        ``"continuous"``: poles in s (rad/s, real part < 0), placed on the continuous
        augmented model. ``"discrete"``: poles in z (``|z| < 1``), placed on the sampled
        model. Margins are computed in the same domain.

    Returns
    -------
    Design

    Raises
    ------
    GeerosInputError
        Wrong number of poles, unpaired complex poles, unstable poles, or a block that is
        not controllable.

    Examples
    --------
    >>> from geeros.params import preset
    >>> d = place(preset("document"), [-10 + 10j, -10 - 10j, -2, -3], [-5, -6])
    >>> sorted(round(float(p.real), 6) for p in d.poles_continuous[4:])
    [-6.0, -5.0]
    """
    domain = check_method(domain, "domain")
    dt = check_dt(dt)
    if poles_b is None:
        poles_b = [-9.21 + 9.70j, -9.21 - 9.70j, -1.09 + 1.04j, -1.09 - 1.04j]
        if domain == "discrete":
            poles_b = [complex(np.exp(p * dt)) for p in poles_b]
    if poles_y is None:
        poles_y = [-5.0, -8.0] if domain == "continuous" else [math.exp(-5 * dt), math.exp(-8 * dt)]
    pb = check_poles(poles_b, 4, "balance", domain)
    py = check_poles(poles_y, 2, "yaw", domain)
    models = _models(params, dt)
    check_controllable(models, domain)
    if domain == "continuous":
        K_b = _place_block(models.Ac_b, models.Bc_b, pb, "balance")
        K_y = _place_block(models.Ac_y, models.Bc_y, py, "yaw")
    else:
        K_b = _place_block(models.Ad_b, models.Bd_b, pb, "balance")
        K_y = _place_block(models.Ad_y, models.Bd_y, py, "yaw")
    return _make_design(
        "place", domain, params, models, K_b, K_y, requested=np.concatenate([pb, py])
    )


def stock_design(params: ParameterSet, dt: float = 0.01) -> Design:
    """The robot's own gains (``Geeros.py`` v3.1) as a :class:`Design`, for comparison.

    The program runs at ``dt``, so the margins are those of the sampled loop.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters of the linearisation the poles and margins are computed on.
    dt : float
        Control period, s, in ``[1e-4, 0.1]`` (the program's 0.01 s).

    Returns
    -------
    Design
        ``kind = "stock"``, ``method = "discrete"``, gains :data:`STOCK_K_B`,
        :data:`STOCK_K_Y`.

    Raises
    ------
    GeerosInputError
        A bad ``dt``, or parameters with which the voltage cannot move the robot (the
        loops are not controllable, e.g. ``K_t = 0``).
    """
    models = _models(params, dt)
    check_controllable(models, "discrete")
    return _make_design(
        "stock", "discrete", params, models, np.array(STOCK_K_B), np.array(STOCK_K_Y)
    )


def _models(params: ParameterSet, dt: float) -> AugmentedModels:
    """The augmented blocks, refused unless ``params`` is a ParameterSet and they are finite."""
    if not isinstance(params, ParameterSet):
        raise GeerosInputError(
            _t(
                "params must be a ParameterSet (e.g. geeros.preset()), got {params_type}",
                params_type=type(params).__name__
            )
        )  # fmt: skip
    dt = check_dt(dt)
    if params.g <= 0.0:
        raise GeerosInputError(
            _t(
                "parameter g = 0: without gravity there is nothing to balance against (the "
                "balance loop is not controllable); a design needs g > 0"
            )
        )  # fmt: skip
    try:
        models = augmented_models(params, dt)
    except (np.linalg.LinAlgError, ValueError, OverflowError) as exc:
        if isinstance(exc, GeerosInputError):
            raise
        raise GeerosInputError(
            _t("the linear model cannot be computed with these parameters: {exc}", exc=exc)
        ) from None  # fmt: skip
    check_finite_model(models)
    return models


def _make_design(
    kind: str,
    method: str,
    params: ParameterSet,
    models: AugmentedModels,
    K_b: np.ndarray,
    K_y: np.ndarray,
    weights: dict[str, np.ndarray] | None = None,
    requested: np.ndarray | None = None,
) -> Design:
    K_b = np.asarray(K_b, float).reshape(4)
    K_y = np.asarray(K_y, float).reshape(2)
    if not (np.all(np.isfinite(K_b)) and np.all(np.isfinite(K_y))):
        raise GeerosInputError(
            _t(
                "the {kind} design gave non-finite gains with these inputs (K_b = {K_b}, K_y = "
                "{K_y}): numerically singular",
                kind=kind,
                K_b=K_b.tolist(),
                K_y=K_y.tolist()
            )
        )  # fmt: skip
    pc, pd = closed_loop_poles(models, K_b, K_y)
    margins = loop_margins(models, K_b, K_y, "continuous" if method == "continuous" else "discrete")
    return Design(
        kind=kind,
        method=method,
        dt=models.dt,
        params=params,
        K_b=K_b,
        K_y=K_y,
        poles_continuous=pc,
        poles_discrete=pd,
        margins=margins,
        weights=weights,
        requested_poles=requested,
    )


def _lqr_block(
    models: AugmentedModels, block: str, Q: np.ndarray, R: np.ndarray, method: str
) -> np.ndarray:
    if block == "b":
        Ac, Bc, Ad, Bd = models.Ac_b, models.Bc_b, models.Ad_b, models.Bd_b
    else:
        Ac, Bc, Ad, Bd = models.Ac_y, models.Bc_y, models.Ad_y, models.Bd_y
    name = "balance" if block == "b" else "yaw"
    try:
        if method == "discrete":
            K, _, _ = ct.dlqr(Ad, Bd, Q, R)
        else:
            K, _, _ = ct.lqr(Ac, Bc, Q, R)
    except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as exc:
        # The Riccati equation has no stabilising solution: typically a state weight of
        # zero on an unstable or integrating mode (Q not detectable).
        raise GeerosInputError(
            _t(
                "LQR of the {name} loop has no solution with these weights: {exc}",
                name=name,
                exc=exc,
            )
        ) from None
    return np.asarray(K, float).reshape(-1)


def _place_block(A: np.ndarray, B: np.ndarray, poles: np.ndarray, name: str) -> np.ndarray:
    # Single input: the gain is unique. scipy's place_poles refuses a pole repeated more
    # than rank(B) = 1 times; Ackermann's formula has no such limit and is well
    # conditioned enough for 2 to 4 states.
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # checked below, with a message that says what
            if len(np.unique(np.round(poles, 12))) < len(poles):
                K = ct.acker(A, B, poles)
            else:
                K = ct.place(A, B, poles)
    except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as exc:
        raise GeerosInputError(
            _t(
                "pole placement of the {name} loop failed for poles {poles}: {exc}",
                name=name,
                poles=fmt_poles(poles),
                exc=exc
            )
        ) from None  # fmt: skip
    K = np.real(np.asarray(K, complex)).reshape(-1)
    # Floating point places far-away poles only approximately: check what the gains give.
    got = np.linalg.eigvals(A - B @ K.reshape(1, -1)) if np.all(np.isfinite(K)) else None
    if got is None or not _same_poles(got, poles):
        shown = "?" if got is None else fmt_poles(np.sort_complex(got))
        raise GeerosInputError(
            _t(
                "pole placement of the {name} loop is numerically unreliable: asked for {poles}, "
                "the gains give {shown} (poles this far from the plant's cannot be placed in "
                "floating point; choose slower ones)",
                name=name,
                poles=fmt_poles(poles),
                shown=shown
            )
        )  # fmt: skip
    return K


def _same_poles(got: np.ndarray, want: np.ndarray) -> bool:
    """Whether each wanted pole has a distinct obtained one within PLACEMENT_RTOL (relative
    to max(1, |pole|)); repeated poles split by ~eps^(1/m), so their tolerance widens."""
    left = list(np.asarray(got, complex))
    for p in sorted(np.asarray(want, complex), key=abs):
        mult = int(np.sum(np.abs(np.asarray(want) - p) <= 1e-9 * max(1.0, abs(p))))
        tol = max(PLACEMENT_RTOL, 10 * np.finfo(float).eps ** (1.0 / mult)) * max(1.0, abs(p))
        dist = [abs(q - p) for q in left]
        k = int(np.argmin(dist))
        if dist[k] > tol:
            return False
        left.pop(k)
    return True
