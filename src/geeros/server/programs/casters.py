"""GeerosAvecBoules.py (``boules``): speed and yaw-rate PI loops on ball casters.

The set-up is :class:`geeros.sim.casters.CasterPlant` (pitch held, rolling resistance);
encoders as on the stand (816 counts per revolution, 100 ms window, the program's constants).
The law (``shared/reference/lab-programs.md``, section 6), set-points ``x1`` (m/s) and ``x2``
(rad/s, the program's yaw sign, > 0 turning right)::

    u_vx = Kpvx Kp2 (x1 - vxmes) + I_vx,      I_vx += Kivx Ki2 dt2 (x1 - vxmes)
    u_xi = Kpxi Kpxi2 (x2 - ximes) + I_xi + D_xi,  I_xi += Kixi Kixi2 dt2 (x2 - ximes)
    right = u_vx - u_xi,  left = u_vx + u_xi     (no 6 V clip: only the PWM's +-Vb)

``Kpvx = 1``, ``Kivx = 10``, ``Kpxi = 0.1``, ``Kixi = 1``; the derivative gains are 0, so
``Kd2ref`` and ``Kdxi2ref`` are read and have no effect. No anti-windup, no reset. Timeout:
``x1 = x2 = 0``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from geeros.params import ParameterSet
from geeros.robot import (
    BATTERY_DEFAULT_V,
    COUNTS_PER_REV,
    PROGRAM_PI,
    PROGRAM_R_M,
    PROGRAM_W_M,
    SPEED_WINDOW,
    yaw_rate_from_program,
)
from geeros.server.programs.base import LabCore, base_tick
from geeros.sim.casters import CasterPlant
from geeros.sim.stand import StandProgram

#: GeerosAvecBoules.py's base gains.
CASTER_GAINS = {"Kpvx": 1.0, "Kivx": 10.0, "Kdvx": 0.0, "Kpxi": 0.1, "Kixi": 1.0, "Kdxi": 0.0}
#: Its derivative filter, s.
CASTER_TF_S = 0.02


class _Encoders:
    """Both wheels' counts and the program's window speed (as :class:`~geeros.sim.stand.Stand`)."""

    def __init__(self, dt: float) -> None:
        self._cpr = COUNTS_PER_REV / (2 * math.pi)
        self._factor = 2 * PROGRAM_PI / (COUNTS_PER_REV * SPEED_WINDOW * dt)
        self._hist = [np.zeros(2) for _ in range(SPEED_WINDOW)]

    def measure(self, angle: np.ndarray) -> np.ndarray:
        counts = np.floor(angle * self._cpr)
        meas = (counts - self._hist[0]) * self._factor
        self._hist.pop(0)
        self._hist.append(counts)
        return meas


class BoulesProgram(LabCore):
    """GeerosAvecBoules.py on the twin (see the module's docstring)."""

    def __init__(self, params: ParameterSet, dt: float = 0.01) -> None:
        self.plant = CasterPlant(params, dt)
        self.pwm = StandProgram(dt=dt, v_limit=None)
        super().__init__("boules", dt)

    def _reset_program(self) -> None:
        self.plant.reset()
        self.encoders = _Encoders(self.control_dt)
        self.x1 = self.x2 = 0.0
        self.mult = dict.fromkeys(("Kp2", "Ki2", "Kd2", "Kpxi2", "Kixi2", "Kdxi2"), 1.0)
        self.I_vx = self.I_xi = self.D_vx = self.D_xi = 0.0
        self.prev_vx = self.prev_xi = 0.0
        self.omega_meas = np.zeros(2)
        self.u = np.zeros(2)
        self.V = np.zeros(2)
        self.vxmes = self.ximes = 0.0

    def _apply(self, key: str, value: float) -> None:
        if key == "vref":
            self.x1 = value / 100.0
        elif key == "xiref":
            self.x2 = value * PROGRAM_PI / 180.0
        else:  # Kp2ref ... Kdxi2ref
            self.mult[key[:-3]] = value

    def _advance(self, u: np.ndarray) -> None:
        self.V = self.pwm.applied(u, np.full(2, BATTERY_DEFAULT_V))
        self.plant.step(self.V)

    def _tick(self, running: bool) -> dict[str, Any]:
        p = self.plant
        return base_tick(
            x_m=p.x, y_m=p.y, psi=p.psi, theta_m=float(np.mean(p.phi)), v_m=p.v, xi=p.xi,
            V_RD=float(self.V[0]), V_RG=float(self.V[1]), V_RD_cmd=float(self.u[0]),
            V_RG_cmd=float(self.u[1]), vxref=self.x1, xiref=yaw_rate_from_program(self.x2),
            vx_meas=self.vxmes, xi_meas=yaw_rate_from_program(self.ximes),
            omega_RD=float(self.omega_meas[0]), omega_RG=float(self.omega_meas[1]),
            running=float(running),
        )  # fmt: skip

    def _idle(self) -> dict[str, Any]:
        self.encoders.measure(self.plant.phi)
        self._advance(np.zeros(2))
        return self._tick(False)

    def _control(self) -> dict[str, Any]:
        g, m, dt2, Tf = CASTER_GAINS, self.mult, self.control_dt, CASTER_TF_S
        if self.timed_out:
            self.x1 = self.x2 = 0.0
        w = self.encoders.measure(self.plant.phi)
        self.omega_meas = w
        self.vxmes = float((w[0] + w[1]) * PROGRAM_R_M / 2)
        self.ximes = float(-(w[0] - w[1]) * PROGRAM_R_M / PROGRAM_W_M)
        e_vx, e_xi = self.x1 - self.vxmes, self.x2 - self.ximes
        # D terms: computed as the program does, with Kd = 0 they stay 0 (D_vx never added).
        ad = Tf / (Tf + dt2)
        self.D_vx = ad * self.D_vx - g["Kdvx"] * m["Kd2"] / (Tf + dt2) * (self.vxmes - self.prev_vx)
        self.D_xi = ad * self.D_xi - g["Kdxi"] * m["Kdxi2"] / (Tf + dt2) * (
            self.ximes - self.prev_xi
        )
        u_vx = g["Kpvx"] * m["Kp2"] * e_vx + self.I_vx
        u_xi = g["Kpxi"] * m["Kpxi2"] * e_xi + self.I_xi + self.D_xi
        self.I_vx += g["Kivx"] * m["Ki2"] * dt2 * e_vx
        self.I_xi += g["Kixi"] * m["Kixi2"] * dt2 * e_xi
        self.prev_vx, self.prev_xi = self.vxmes, self.ximes
        self.u = np.array([u_vx - u_xi, u_vx + u_xi])
        self._advance(self.u)
        return self._tick(True)

    def _values(self) -> dict[str, float]:
        return {"Temps": self.temps, "Consigne vitesse longitudinale": self.x1,
                "Consigne vitesse de rotation": math.degrees(self.x2),
                "Vitesse longitudinale": self.vxmes,
                "Vitesse de rotation": math.degrees(self.ximes),
                "omegaDroit": float(self.omega_meas[0]), "omegaGauche": float(self.omega_meas[1]),
                "commandeDroit": float(self.u[0]), "commandeGauche": float(self.u[1])}  # fmt: skip
