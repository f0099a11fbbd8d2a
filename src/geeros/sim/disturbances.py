"""External disturbances: pushes (generalised forces) and payloads (changed parameters).

Push
----
A horizontal force ``F`` (N) along the robot's heading (``F > 0`` forward) applied at a
point of the body at height ``h`` above the axle, on the body axis, optionally at a
lateral offset ``y_p`` (m, > 0 to the left). Its generalised forces follow from its
virtual power ``P = F . v_P`` at the body point. In the heading frame the point is at
``(x_m + h sin(theta), y_p, R + h cos(theta))``; with ``dx_m/dt = R dtheta_m/dt`` (rolling,
eq. 4) and the yaw rate ``xi`` turning the lateral offset, its forward velocity is
``R dtheta_m/dt + h cos(theta) dtheta/dt - y_p dpsi/dt``, so

    ``P = F R dtheta_m/dt + F h cos(theta) dtheta/dt - F y_p dpsi/dt``

and the coefficients of the generalised speeds are the generalised forces:
``Q_theta_m = F R``, ``Q_theta = F h cos(theta)``, ``Q_psi = -F y_p`` (added to eqs. 23-25).
A lateral force on the body axis does no work in this model (the wheels' no-slip
constraint takes it); ``y_p`` is how a push turns the robot. ``Q_theta`` uses ``theta`` at
the start of each control period (held over it, like the inputs); a push's start and end
that fall inside a period are counted by the fraction of the period they cover, which keeps
the impulse ``F * duration`` exact.

Payload
-------
A point mass ``m_p`` (kg) fixed to the body at height ``h_p`` above the axle and forward
offset ``d_p`` (m, perpendicular to the body axis, > 0 forward), "a pen on it". It is
folded into the body's parameters (eq. 56) by the parallel-axis theorem:

* ``M' = M + m_p``;
* the centre of gravity on the axis ``a'/2 = (M a/2 + m_p h_p) / M'`` (the model keeps it at
  ``a/2``, so ``a`` changes);
* ``J_theta' = J_theta + M (a/2 - a'/2)^2 + m_p ((h_p - a'/2)^2 + d_p^2)`` about the new
  centre of gravity;
* ``J_psi' = J_psi + m_p d_p^2`` (distance to the vertical axis through the axle when
  upright).

The forward offset moves the centre of gravity off the body axis by ``e = m_p d_p / M'``:
its potential ``-M' g e sin(theta)`` gives the constant-offset gravity torque
``Q_theta = m_p g d_p cos(theta)`` (the robot leans back to balance it). The inertial
coupling of the off-axis mass is neglected (second order in ``d_p``). Changing ``a`` also
moves the IMU only if ``h_imu`` follows ``a`` (the sensors' default).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from geeros import validation as check
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import PARAMETER_NAMES

_IX = {name: k for k, name in enumerate(PARAMETER_NAMES)}


def _finite(value: float | np.ndarray, name: str, low: float | None = None,
            low_inclusive: bool = True) -> None:  # fmt: skip
    check.array(value, name, low=low, low_open=not low_inclusive)


@dataclass(frozen=True)
class Push:
    """A push on the body (see module docstring).

    Attributes
    ----------
    t : float
        Start time, s.
    force_N : float or ndarray (N,)
        Force magnitude, N (per robot if an array).
    duration_s : float
        How long it lasts, s (> 0).
    height_m : float or None
        Height of the point of application above the axle, m (``None``: the body height
        ``a``, the top of the robot).
    direction : {"forward", "back"}
        Along the heading or against it.
    lateral_offset_m : float
        Lateral offset of the point of application, m (> 0 left); gives a yaw torque.
    """

    t: float
    force_N: float | np.ndarray
    duration_s: float
    height_m: float | None = None
    direction: str = "forward"
    lateral_offset_m: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.t, "push.t", 0.0)
        _finite(self.force_N, "push.force_N", 0.0)
        _finite(self.duration_s, "push.duration_s", 0.0, low_inclusive=False)
        if self.height_m is not None:
            _finite(self.height_m, "push.height_m", 0.0)
        _finite(self.lateral_offset_m, "push.lateral_offset_m")
        if self.direction not in ("forward", "back"):
            raise GeerosInputError(
                _t(
                    "push.direction = {direction!r}; use 'forward' or 'back'",
                    direction=self.direction,
                )
            )

    def overlap(self, t0: float, t1: float) -> float:
        """Fraction of ``[t0, t1]`` during which the push acts.

        Parameters
        ----------
        t0, t1 : float
            The period, s.
        """
        lo, hi = max(t0, self.t), min(t1, self.t + self.duration_s)
        return max(hi - lo, 0.0) / (t1 - t0)

    def generalised_forces(self, theta: np.ndarray, p: np.ndarray, fraction: float) -> np.ndarray:
        """``[Q_theta_m, Q_theta, Q_psi]`` (N m), ``(N, 3)``, scaled by ``fraction``.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Tilts, rad.
        p : ndarray, shape (N, n_p)
            Parameters in :data:`geeros.params.PARAMETER_NAMES` order.
        fraction : float
            Share of the period during which the push acts (:meth:`overlap`).
        """
        sign = 1.0 if self.direction == "forward" else -1.0
        F = sign * fraction * np.asarray(self.force_N, float)
        R = p[:, _IX["R"]]
        h = p[:, _IX["a"]] if self.height_m is None else self.height_m
        return np.stack(np.broadcast_arrays(F * R, F * h * np.cos(theta),
                                            -F * self.lateral_offset_m), axis=1)  # fmt: skip


@dataclass(frozen=True)
class Payload:
    """A point mass added to the body at ``t`` (see module docstring).

    Attributes
    ----------
    t : float
        When it is put on, s.
    mass_kg : float or ndarray (N,)
        Its mass, kg (> 0).
    height_m : float
        Height above the axle, m.
    offset_m : float
        Forward offset from the body axis, m (> 0 forward).
    """

    t: float
    mass_kg: float | np.ndarray
    height_m: float
    offset_m: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.t, "payload.t", 0.0)
        _finite(self.mass_kg, "payload.mass_kg", 0.0, low_inclusive=False)
        _finite(self.height_m, "payload.height_m", 0.0)
        _finite(self.offset_m, "payload.offset_m")

    def apply(self, p: np.ndarray) -> np.ndarray:
        """Parameters ``(N, 17)`` with the payload folded in (parallel-axis theorem).

        Parameters
        ----------
        p : ndarray, shape (N, n_p)
            Parameters in :data:`geeros.params.PARAMETER_NAMES` order.
        """
        q = np.array(p, float, copy=True)
        mp = np.broadcast_to(np.asarray(self.mass_kg, float), q.shape[:1])
        M, a = q[:, _IX["M"]], q[:, _IX["a"]]
        M2 = M + mp
        l2 = (M * a / 2 + mp * self.height_m) / M2
        q[:, _IX["J_theta"]] += M * (a / 2 - l2) ** 2 + mp * (
            (self.height_m - l2) ** 2 + self.offset_m**2
        )
        q[:, _IX["J_psi"]] += mp * self.offset_m**2
        q[:, _IX["M"]] = M2
        q[:, _IX["a"]] = 2 * l2
        return q

    def gravity_torque(self, theta: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``Q_theta`` of the forward offset, ``m_p g d_p cos(theta)`` (N m), ``(N,)``.

        Parameters
        ----------
        theta : ndarray, shape (N,)
            Tilts, rad.
        p : ndarray, shape (N, n_p)
            Parameters in :data:`geeros.params.PARAMETER_NAMES` order.
        """
        return np.asarray(self.mass_kg, float) * p[:, _IX["g"]] * self.offset_m * np.cos(theta)


def disturbance_forces(pushes: Sequence[Push], payloads: Sequence[Payload], t0: float, t1: float,
                       theta: np.ndarray, p: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """Total ``w = [Q_theta_m, Q_theta, Q_psi]`` over ``[t0, t1]`` ``(N, 3)``, or ``None``.

    Payloads count from their time on (they are applied at a control tick).

    Parameters
    ----------
    pushes : sequence of Push
        The pushes.
    payloads : sequence of Payload
        The payloads put on so far.
    t0, t1 : float
        The period, s.
    theta : ndarray, shape (N,)
        Tilts at the start of the period, rad.
    p : ndarray, shape (N, n_p)
        Parameters in :data:`geeros.params.PARAMETER_NAMES` order.
    """
    w: np.ndarray | None = None
    for push in pushes:
        frac = push.overlap(t0, t1)
        if frac > 0:
            q = push.generalised_forces(theta, p, frac)
            w = q if w is None else w + q
    for load in payloads:
        if load.t <= t0 and load.offset_m != 0.0:
            q = np.zeros((theta.shape[0], 3))
            q[:, 1] = load.gravity_torque(theta, p)
            w = q if w is None else w + q
    return w
