"""CommandeEnTension2.py (``tension``) and AsservissementVitesse2.py (``vitesse``) on the stand.

Wheels free, body held (:class:`geeros.sim.stand.Stand`: each wheel a rotor on the seed's
motor, the programs' 6 V clip, PWM, 100 ms count window). ``shared/reference/
lab-programs.md``, sections 3 and 4:

* the generator (:func:`geeros.sim.stand.signal_generator`) runs on ``Temps``; ``Consigne``
  is its output before routing, clipping and timeout;
* ``tension``: each routed motor gets ``clip(Consigne, -6, 6)``, 0 V during a timeout;
* ``vitesse``: the generator gives a speed set-point; both wheels are always under the
  PID (an unused wheel, or both during a timeout, held at 0 rad/s); the program's PID with
  its quirks (``Tt`` from ``Ti = Ki / (Kp + 0.01)`` and ``Td = Kp / Kd``, ``ad``/``bd`` kept
  while ``Kd <= 0``, back-calculation ``br = dt2 / (Tt + 0.01)``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from geeros.params import ParameterSet
from geeros.robot import BATTERY_DEFAULT_V, BATTERY_FLOOR_V, UMAX_V
from geeros.server.programs.base import LabCore, base_tick
from geeros.sim.stand import Stand, route, signal_generator

#: The PID's derivative filter time constant, s (``Tf = 0.02``).
PID_TF_S = 0.02
#: AsservissementVitesse2.py's gains at launch (``Kp``, ``Ki``, ``Kd``).
VITESSE_DEFAULT_GAINS = (0.25, 1.5, 0.006)


def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


class _StandProgram(LabCore):
    def __init__(self, name: str, params: ParameterSet, dt: float = 0.01) -> None:
        self.stand = Stand(params, v_batt=BATTERY_DEFAULT_V)
        self.v_batt_used = max(BATTERY_FLOOR_V, BATTERY_DEFAULT_V)
        super().__init__(name, dt)

    def _reset_program(self) -> None:
        self.stand.reset()
        self.type_signal, self.offset, self.amplitude, self.frequence = 0, 0.0, 0.0, 0.0
        self.moteurint = 0
        self.consigne = 0.0
        self.omega_meas = np.zeros(2)
        self.u = np.zeros(2)
        self.V = np.zeros(2)

    def _apply(self, key: str, value: float) -> None:
        if key == "typeSignal":
            self.type_signal = int(value)
        elif key == "moteurint":
            self.moteurint = int(value)
        elif key in ("offset", "amplitude", "frequence"):
            setattr(self, key, value)
        else:
            self._apply_gain(key, value)

    def _apply_gain(self, key: str, value: float) -> None:
        raise KeyError(key)

    def _generator(self) -> float:
        out = signal_generator(np.array([self.temps]), self.type_signal, self.offset,
                               self.amplitude, self.frequence)  # fmt: skip
        return float(out[0])

    def _tick(self, running: bool) -> dict[str, Any]:
        omega = self.stand.omega
        return base_tick(
            theta_m=float(np.mean(self.stand.angle)), omega_RD=float(self.omega_meas[0]),
            omega_RG=float(self.omega_meas[1]), V_RD=float(self.V[0]), V_RG=float(self.V[1]),
            V_RD_cmd=float(self.u[0]), V_RG_cmd=float(self.u[1]),
            omega_RD_true=float(omega[0]), omega_RG_true=float(omega[1]),
            consigne=self.consigne, running=float(running),
        )  # fmt: skip

    def _idle(self) -> dict[str, Any]:
        # No control thread yet: the wheels are read by nobody, the motors are at 0.
        self.stand.step((0.0, 0.0))
        return self._tick(False)

    def _values(self) -> dict[str, float]:
        return {"Temps": self.temps, "Consigne": self.consigne,
                "omegaDroit": float(self.omega_meas[0]), "omegaGauche": float(self.omega_meas[1]),
                "commandeDroit": float(self.u[0]), "commandeGauche": float(self.u[1]),
                "TensionAlim": self.v_batt_used, "tensionAlim": self.v_batt_used}  # fmt: skip


class TensionProgram(_StandProgram):
    """CommandeEnTension2.py: the generator's voltage on the selected motors, open loop."""

    def __init__(self, params: ParameterSet, dt: float = 0.01) -> None:
        super().__init__("tension", params, dt)

    def _control(self) -> dict[str, Any]:
        self.consigne = self._generator()
        right, left = route(np.array(self.consigne), self.moteurint)
        u = np.array([float(right), float(left)])
        if self.timed_out:
            u[:] = 0.0
        self.u = np.clip(u, -UMAX_V, UMAX_V)
        self.omega_meas, self.V = self.stand.step(self.u)
        return self._tick(True)


class VitesseProgram(_StandProgram):
    """AsservissementVitesse2.py: each wheel's speed under the program's PID."""

    def __init__(self, params: ParameterSet, dt: float = 0.01) -> None:
        super().__init__("vitesse", params, dt)

    def _reset_program(self) -> None:
        super()._reset_program()
        self.Kp, self.Ki, self.Kd = VITESSE_DEFAULT_GAINS
        self.I = np.zeros(2)
        self.D = np.zeros(2)
        self.prev = np.zeros(2)
        self.ad = self.bd = 0.0
        self.br = 0.0
        self.Tt = 0.0
        self.vref = np.zeros(2)

    def _apply_gain(self, key: str, value: float) -> None:
        setattr(self, key, value)

    def _pid(self, dt2: float) -> None:
        Kp, Ki, Kd, Tf = self.Kp, self.Ki, self.Kd, PID_TF_S
        Ti = Ki / (Kp + 0.01) if Kp + 0.01 != 0 else math.inf
        if Kd > 0:
            self.ad = Tf / (Tf + dt2)
            self.bd = Kd / (Tf + dt2)
            Td = Kp / Kd
            # sqrt of a negative product would stop the robot's control thread (ValueError);
            # the twin keeps the last Tt instead.
            if Ti * Td >= 0 and math.isfinite(Ti * Td):
                self.Tt = math.sqrt(Ti * Td)
        elif math.isfinite(Ti):
            self.Tt = 0.5 * Ti
        if self.Tt + 0.01 != 0:
            self.br = dt2 / (self.Tt + 0.01)
        omega = self.omega_meas
        e = self.vref - omega
        P = Kp * e
        self.D = self.ad * self.D - self.bd * (omega - self.prev)
        v = P + self.I + self.D
        u = np.clip(v, -UMAX_V, UMAX_V)
        self.I = self.I + Ki * dt2 * e + self.br * (u - v)
        self.prev = omega.copy()
        self.u = u

    def _control(self) -> dict[str, Any]:
        dt2 = self.control_dt
        self.consigne = self._generator()
        right, left = route(np.array(self.consigne), self.moteurint)
        self.vref = np.array([float(right), float(left)])
        if self.timed_out:
            self.vref[:] = 0.0
        # This period's measurement first (the window up to now), then the law on it.
        self.omega_meas = self.stand.measure()
        self._pid(dt2)
        self.V = self.stand.apply(self.u)
        tick = self._tick(True)
        tick.update(vref_RD=float(self.vref[0]), vref_RG=float(self.vref[1]))
        return tick
