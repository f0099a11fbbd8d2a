"""The ball-caster set-up: the robot on the floor with two balls, pitch held, not balancing.

The set-up of GeerosAvecBoules.py (``shared/reference/lab-programs.md``, section 6): balls
fitted front and rear hold the body upright (``theta = 0``), so the robot is a two-wheeled
cart. With the wheel angles ``phi_RD``, ``phi_RG`` as coordinates (rolling without slip),
``v = R (phi_RD' + phi_RG') / 2`` and ``xi = R (phi_RD' - phi_RG') / W`` (the right wheel
at ``-W/2``, ``xi > 0`` turning left), the kinetic energy

    T = (M + 2 m) v^2 / 2 + J_z xi^2 / 2 + J_e (phi_RD'^2 + phi_RG'^2) / 2,
    J_z = J_psi + m W^2 / 2 + 2 J_Wd,   J_e = J_W + n^2 J_m,

gives the mass matrix ``[[A + B + J_e, A - B], [A - B, A + B + J_e]]``, ``A = (M + 2 m)
R^2 / 4``, ``B = J_z R^2 / W^2``, and each wheel's generalised force is the seed's motor
(eqs. 26-30, inductance neglected) ``b V - c phi'`` (``b = n K_t / R_m``, ``c = n^2 K_t K_b
/ R_m + d``), the wheel-ground viscous friction ``-f_w phi'`` and the rolling resistance of
wheels and balls, ``-R C_rr (M + 2 m) g / 2 tanh(R phi' / v_eps)`` per wheel (a Coulomb
force smoothed over ``v_eps``). The balls' mass and inertia are neglected. ``C_rr`` is not
in the maker's sources: :data:`ROLLING_RESISTANCE` is a typical figure for hard balls on a
table, an assumption to change with :class:`CasterPlant`'s argument.

Integrated with RK4 at :data:`SUBSTEPS` steps per control period, voltages held.

>>> from geeros.params import preset
>>> plant = CasterPlant(preset())
>>> for _ in range(300):
...     plant.step((3.0, 3.0))
>>> 0.2 < plant.v < 0.45, abs(plant.xi) < 1e-12
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import ParameterSet

#: Rolling resistance coefficient of wheels and balls (force / weight): an assumption.
ROLLING_RESISTANCE = 0.02
#: Speed over which the Coulomb rolling resistance is smoothed, m/s.
V_EPS = 0.005
#: RK4 steps per control period.
SUBSTEPS = 10


class CasterPlant:
    """The robot on its balls: wheel speeds, pose, one control period at a time.

    Parameters
    ----------
    params : ParameterSet
        The robot (its body mass, wheels, track ``W``, motors).
    dt : float
        Control period, s.
    rolling_resistance : float
        ``C_rr`` (>= 0).

    Attributes
    ----------
    phi_dot : ndarray (2,)
        Wheel speeds ``[RD, RG]``, rad/s, > 0 rolling forward.
    phi : ndarray (2,)
        Wheel angles, rad.
    x, y, psi : float
        Pose on the floor (m, m, rad; ``psi > 0`` turned left).
    """

    def __init__(self, params: ParameterSet, dt: float = 0.01,
                 rolling_resistance: float = ROLLING_RESISTANCE) -> None:  # fmt: skip
        if not (math.isfinite(rolling_resistance) and rolling_resistance >= 0):
            raise GeerosInputError(
                _t(
                    "rolling_resistance = {rolling_resistance!r} must be a number >= 0",
                    rolling_resistance=rolling_resistance,
                )
            )
        p = params
        self.R, self.W, self.dt = p.R, p.W, float(dt)
        A = (p.M + 2 * p.m) * p.R**2 / 4
        J_z = p.J_psi + p.m * p.W**2 / 2 + 2 * p.J_Wd
        B = J_z * p.R**2 / p.W**2
        J_e = p.J_W + p.n**2 * p.J_m
        self.mass_matrix = np.array([[A + B + J_e, A - B], [A - B, A + B + J_e]])
        self._inv = np.linalg.inv(self.mass_matrix)
        self.b = p.n * p.K_t / p.R_m
        self.c = p.n**2 * p.K_t * p.K_b / p.R_m + p.d + p.f_w
        self.torque_rr = p.R * rolling_resistance * (p.M + 2 * p.m) * p.g / 2
        self.reset()

    def reset(self) -> None:
        """At rest at the origin, heading 0."""
        self.phi_dot = np.zeros(2)
        self.phi = np.zeros(2)
        self.x = self.y = self.psi = 0.0

    @property
    def v(self) -> float:
        """Forward speed, m/s."""
        return float(self.R * (self.phi_dot[0] + self.phi_dot[1]) / 2)

    @property
    def xi(self) -> float:
        """Yaw rate, rad/s, > 0 turning left."""
        return float(self.R * (self.phi_dot[0] - self.phi_dot[1]) / self.W)

    def _accel(self, w: np.ndarray, V: np.ndarray) -> np.ndarray:
        Q = self.b * V - self.c * w - self.torque_rr * np.tanh(self.R * w / V_EPS)
        return self._inv @ Q

    def step(self, V: Sequence[float] | np.ndarray) -> None:
        """Hold voltages ``V = [V_RD, V_RG]`` (V) for one control period."""
        u = np.asarray(V, float)
        h = self.dt / SUBSTEPS
        for _ in range(SUBSTEPS):
            w = self.phi_dot
            k1 = self._accel(w, u)
            k2 = self._accel(w + h / 2 * k1, u)
            k3 = self._accel(w + h / 2 * k2, u)
            k4 = self._accel(w + h * k3, u)
            w_new = w + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            # The angles and the pose with the trapezoidal rule on the speeds (O(h^2) per
            # step, far below the encoder's resolution at 1 ms).
            w_mid = (w + w_new) / 2
            v = self.R * (w_mid[0] + w_mid[1]) / 2
            xi = self.R * (w_mid[0] - w_mid[1]) / self.W
            psi_mid = self.psi + xi * h / 2
            self.x += v * math.cos(psi_mid) * h
            self.y += v * math.sin(psi_mid) * h
            self.psi += xi * h
            self.phi = self.phi + w_mid * h
            self.phi_dot = w_new
