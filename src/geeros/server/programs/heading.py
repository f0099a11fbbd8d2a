"""AsservissementAngle.py (``angle``): heading control on top of balancing.

The plant, sensors, start rule and fall test are the engine's
(:class:`geeros.sim.engine.Simulation`, started by the twin's ``start``, the emulated lift);
the law is :class:`HeadingLaw` (``shared/reference/lab-programs.md``, section 5): Geeros.py's
speed and tilt blocks (multipliers fixed at 1) and, for yaw, a heading loop
``xiref = PID_0(psiref - psimes)`` limited to ``+-ximax`` feeding a yaw-rate loop
``u_xi = PID_1(xiref - ximes)`` limited to +-6 V, with ``psimes`` the encoders' yaw rate
integrated with the fixed ``dt`` from launch (never reset). The z gyro
(``Vitesse de rotation gyro``, only displayed) reads the body's yaw rate, in the program's
sign, rounded to 0.001 deg/s (the twin models no bias or noise on it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from geeros.control.base import Measurements, References
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import ParameterSet
from geeros.robot import (
    PROGRAM_PI,
    STOCK_GAINS,
    UMAX_V,
    yaw_rate_from_program,
    yaw_rate_to_program,
)
from geeros.server.programs.base import LabCore

#: The heading loops' defaults: outer (angle) Kp, Ki, Kd, inner (rate) Kpv, Kiv, Kdv, and
#: the outer limit ximax (deg/s) at launch.
HEADING_DEFAULTS = {"Kp": 2.0, "Ki": 0.0, "Kd": 0.0, "Kpv": 0.0, "Kiv": 2.14, "Kdv": 0.0,
                    "ximax": 50.0}  # fmt: skip
#: Both PIDs' derivative filter, s.
HEADING_TF_S = 0.01


class _Pid:
    """AsservissementAngle.py's PID: derivative of the error, filtered; clamped output;
    anti-windup ``(u - v) / (Kp + 0.0001)``."""

    def __init__(self) -> None:
        self.I = self.D = self.e_prev = 0.0

    def __call__(self, e: float, Kp: float, Ki: float, Kd: float, limit: float,
                 dt2: float) -> float:  # fmt: skip
        Tf = HEADING_TF_S
        P = Kp * e
        self.D = Tf / (Tf + dt2) * self.D + Kd / (Tf + dt2) * (e - self.e_prev)
        if Ki == 0:
            self.I = 0.0
        v = P + self.I + self.D
        u = min(max(v, -limit), limit)
        if Kp + 0.0001 != 0:
            self.I += Ki * dt2 * (e + (u - v) / (Kp + 0.0001))
        self.e_prev = e
        return u


class HeadingLaw:
    """The law of AsservissementAngle.py as an engine controller (one robot).

    ``en`` is set by the program before each step (1 while balancing); while it is 0 the
    program's step function does not run, so nothing here moves.
    """

    name = "angle"

    def __init__(self, dt: float = 0.01) -> None:
        self.dt = dt
        self.gains = dict(HEADING_DEFAULTS)
        self.en = 0.0
        self.x1 = 0.0  # m/s
        self.x2 = 0.0  # rad
        self.reset(1)

    def reset(self, n: int) -> None:
        if n != 1:
            raise GeerosInputError(_t("the heading program runs one robot"))
        self.I_vx = 0.0
        self.psimes = 0.0
        self.outer, self.inner = _Pid(), _Pid()
        self.xiref = self.ximes = self.vxmes = 0.0
        self.u = np.zeros(2)

    def reset_robots(self, mask: np.ndarray) -> None:
        # At each start: I_vx and the received set-points; not psimes nor the heading PIDs.
        if mask.any():
            self.I_vx = 0.0
            self.x1 = self.x2 = 0.0

    def step(self, meas: Measurements, ref: References, dt: float | np.ndarray) -> np.ndarray:
        dt2 = float(np.asarray(dt).reshape(-1)[0])
        g, en = STOCK_GAINS, self.en
        if en == 0:
            self.u = np.zeros(2)
            return self.u[None, :]
        self.vxmes = float(meas.vx[0])
        self.ximes = float(yaw_rate_to_program(meas.xi[0]))  # rad/s, > 0 right
        self.psimes += self.ximes * self.dt
        vxref = self.x1 * en
        u_vx = g["Kpvx"] * (0.0 * vxref - self.vxmes) + self.I_vx
        self.I_vx += g["Kivx"] * dt2 * (vxref - self.vxmes)
        u_th = g["Kpomega"] * (0.0 - float(meas.omega_est[0])) + g["Kiomega"] * (
            0.0 - float(meas.theta_est[0])
        )
        k = self.gains
        psiref = self.x2 * en
        self.xiref = self.outer(psiref - self.psimes, k["Kp"], k["Ki"], k["Kd"],
                                k["ximax"] * PROGRAM_PI / 180.0, dt2)  # fmt: skip
        u_xi = self.inner(self.xiref - self.ximes, k["Kpv"], k["Kiv"], k["Kdv"], UMAX_V, dt2)
        self.u = np.array([(u_vx + u_th - u_xi) * en, (u_vx + u_th + u_xi) * en])
        return self.u[None, :]


class AngleProgram(LabCore):
    """AsservissementAngle.py on the twin: the engine's balancing robot, this law."""

    def __init__(
        self, params: ParameterSet, equations: str | None = None, dt: float = 0.01
    ) -> None:
        from geeros.sim.engine import SimConfig, Simulation

        self.law = HeadingLaw(dt)
        config = SimConfig(n=1, controller=self.law, start="command", command_timeout=None,
                           duration=1e9, params=params, control_dt=dt)  # fmt: skip
        if equations is not None:
            config = config.with_overrides(equations=equations)
        self.sim = Simulation(config)
        self.params = params
        self._last: dict[str, Any] = {}
        super().__init__("angle", dt)

    def _reset_program(self) -> None:
        self.sim.reset()
        self.law.reset(1)
        self.law.gains = dict(HEADING_DEFAULTS)
        self.law.x1 = self.law.x2 = 0.0
        self._last = self._record()

    def start(self) -> None:
        if self.waiting:
            raise GeerosInputError(
                _t("the angle program is still in its 5 s start-up wait; lift the robot after it")
            )  # fmt: skip
        self.sim.start()

    def push(self, force_N: float, duration_s: float, height_m: float | None = None,
             direction: str = "forward") -> None:  # fmt: skip
        self.sim.push(force_N, duration_s, height_m=height_m, direction=direction)

    def _apply(self, key: str, value: float) -> None:
        if key == "vref":
            self.law.x1 = value / 100.0
        elif key == "psiref":
            self.law.x2 = value * PROGRAM_PI / 180.0
        else:
            self.law.gains[key] = value

    def _record(self, rec: dict[str, Any] | None = None) -> dict[str, Any]:
        if rec is None:
            tick: dict[str, Any] = {"t": self.sim.t}
            tick.update(zip(self.sim.state_names, (float(v) for v in self.sim.x[0]), strict=True))
            tick.update(running=0.0, fallen=False)
        else:
            tick = {k: (float(v.reshape(-1)[0]) if isinstance(v, np.ndarray) else v)
                    for k, v in rec.items()}  # fmt: skip
            tick["fallen"] = bool(tick.get("fallen", False))
        law = self.law
        gz = round(-math.degrees(float(tick.get("xi", 0.0))), 3)  # deg/s, > 0 right
        tick.update(vxref=law.x1, xiref=yaw_rate_from_program(law.xiref), psimes=law.psimes,
                    psiref=law.x2, gz=gz)  # fmt: skip
        return tick

    def _idle(self) -> dict[str, Any]:
        self.law.en = 0.0
        self._last = self._record(self.sim.step(np.zeros(2)))
        return dict(self._last)

    def _control(self) -> dict[str, Any]:
        sensed = self.sim.sense()
        self.law.en = 1.0 if bool(np.asarray(sensed["running"]).reshape(-1)[0]) else 0.0
        if self.timed_out:
            self.law.x1 = self.law.x2 = 0.0
        self._last = self._record(self.sim.step())
        return dict(self._last)

    def _values(self) -> dict[str, float]:
        tick, law = self._last, self.law
        return {"Temps": self.temps, "commandeDroit": float(law.u[0]),
                "commandeGauche": float(law.u[1]), "omega": float(tick.get("gyro", 0.0)),
                "omegaDroit": float(tick.get("omega_RD", 0.0)),
                "omegaGauche": float(tick.get("omega_RG", 0.0)),
                "thetames": float(tick.get("thetames", 0.0)),
                "Consigne vitesse longitudinale": law.x1,
                "Consigne vitesse de rotation": math.degrees(law.xiref),
                "consigne_psi": math.degrees(law.x2), "Vitesse longitudinale": law.vxmes,
                "Vitesse de rotation": math.degrees(law.ximes),
                "Vitesse de rotation gyro": float(tick.get("gz", 0.0)),
                "Angle": math.degrees(law.psimes)}  # fmt: skip

    def initial_tick(self) -> dict[str, Any]:
        tick = self._record()
        tick.update(t=0.0, Temps=0.0)
        return tick
