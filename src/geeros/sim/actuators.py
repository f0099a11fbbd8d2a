"""Motor drive as on the robot: voltage limit, PWM quantisation, battery.

The program turns a voltage command ``V`` into a PWM duty for the A-Star motor board:
``pwm = int(400 * V / V_batt)`` saturated to ``+-400`` (``int`` truncates toward zero): its
only voltage limit is therefore ``+-V_batt``. Geeros.py defines ``umax = 6``, ``umin = -6``
but never applies them; the other lab programs do, so the 6 V clip stays available
(``limit=True``), off by default. The program assumes ``V_batt >= 6.4 V`` (the floor used
in its computation). The motor then sees ``pwm / 400 * V_batt`` with the true battery voltage
(2S LiPo, 7.4 V nominal). See ``docs/program.md``, *The voltage path*.

>>> import numpy as np
>>> act = Actuators(ActuatorConfig())
>>> out = act.apply(np.array([[1.0, -7.0]]), t=0.0)
>>> out.pwm.tolist(), out.V_applied.round(4).tolist()
([[54.0, -378.0]], [[0.999, -6.993]])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot import (  # the robot's constants (PWM_FULL_SCALE re-exported)
    BATTERY_DEFAULT_V,
    BATTERY_FLOOR_V,
    BATTERY_READ_PERIOD_S,
    PWM_FULL_SCALE,
    UMAX_V,
)


@dataclass(frozen=True)
class ActuatorConfig:
    """Actuator effects, each switchable.

    Attributes
    ----------
    limit : bool
        Clip voltage commands to ``+-v_limit`` (False: Geeros.py does not; its lab
        programs with a 6 V clip do).
    v_limit : float
        Command limit when ``limit``, V (6 V: the motors' rating, ``umax`` of the programs).
    pwm : bool
        Quantise through ``int(400 * V / V_batt)`` saturated to ``+-400``; if false the
        command (after the limit) is applied exactly.
    v_batt : float
        Battery voltage at ``t = 0``, V (7.4 V nominal 2S LiPo).
    v_batt_floor : float
        Lowest battery voltage the program's PWM computation uses, V (6.4 V).
    discharge : float
        Linear battery discharge rate, V/s (0: constant).
    battery_read_s : float or None
        The program reads the battery at start and then every 6001 periods
        (``decimLectureTension = 6000``: 60.01 s) and divides by that reading; ``None``
        divides by the present voltage.
    """

    limit: bool = False
    v_limit: float = UMAX_V
    pwm: bool = True
    v_batt: float = BATTERY_DEFAULT_V
    v_batt_floor: float = BATTERY_FLOOR_V
    discharge: float = 0.0
    battery_read_s: float | None = BATTERY_READ_PERIOD_S

    def __post_init__(self) -> None:
        for name in ("v_limit", "v_batt", "v_batt_floor"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise GeerosInputError(
                    _t(
                        "actuators.{name} = {value!r} must be a positive number (V)",
                        name=name,
                        value=value,
                    )
                )
        if not (np.isfinite(self.discharge) and self.discharge >= 0):
            raise GeerosInputError(
                _t(
                    "actuators.discharge = {discharge!r} must be >= 0 (V/s)",
                    discharge=self.discharge,
                )
            )
        b = self.battery_read_s
        if b is not None and not (np.isfinite(b) and b > 0):
            raise GeerosInputError(_t("actuators.battery_read_s = {b!r} must be > 0 s", b=b))

    @classmethod
    def ideal(cls) -> ActuatorConfig:
        """No limit, no quantisation: the command is the voltage."""
        return cls(limit=False, pwm=False)


@dataclass
class ActuatorOutput:
    """What the drive produced at one tick: arrays ``(N, 2)`` as ``[RD, RG]`` and ``(N,)``.

    Attributes
    ----------
    V_applied : ndarray, shape (N, 2)
        Voltages reaching the motors, V.
    pwm : ndarray, shape (N, 2)
        PWM duty, counts (+-400 full scale).
    V_batt : ndarray, shape (N,)
        True battery voltage, V.
    """

    V_applied: np.ndarray
    pwm: np.ndarray
    V_batt: np.ndarray


class Actuators:
    """Vectorised motor drive for a batch (stateless apart from the battery clock).

    Parameters
    ----------
    config : ActuatorConfig
        The drive's effects.
    """

    def __init__(self, config: ActuatorConfig) -> None:
        self.config = config

    def battery(self, t: float) -> float:
        """True battery voltage at ``t`` (s), V; never below 0.

        Parameters
        ----------
        t : float
            Time, s.
        """
        c = self.config
        return max(c.v_batt - c.discharge * t, 0.0)

    def apply(self, V_cmd: np.ndarray, t: float) -> ActuatorOutput:
        """Voltages reaching the motors for commands ``V_cmd`` ``(N, 2)`` at time ``t``.

        Parameters
        ----------
        V_cmd : ndarray, shape (N, 2)
            Voltage commands ``[V_RD, V_RG]``, V.
        t : float
            Time, s (the battery's discharge and the program's readings of it).
        """
        c = self.config
        V = np.asarray(V_cmd, float)
        if c.limit:
            V = np.minimum(np.maximum(V, -c.v_limit), c.v_limit)
        vb = self.battery(t)
        vb_arr = np.full(V.shape[0], vb)
        if c.pwm:
            # The program divides by its last reading, floored at 6.4 V (tensionAlimMin).
            P = c.battery_read_s
            vb_read = vb if P is None else self.battery(math.floor(t / P) * P)
            vb_prog = max(vb_read, c.v_batt_floor)
            # int() truncates toward zero, as the program's Python int() does.
            pwm = np.trunc(PWM_FULL_SCALE * V / vb_prog)
            pwm = np.minimum(np.maximum(pwm, -PWM_FULL_SCALE), PWM_FULL_SCALE)
            applied = pwm / PWM_FULL_SCALE * vb
        else:
            pwm = (
                np.clip(PWM_FULL_SCALE * V / vb, -PWM_FULL_SCALE, PWM_FULL_SCALE)
                if vb > 0
                else V * 0
            )
            applied = np.clip(V, -vb, vb)
        return ActuatorOutput(V_applied=applied, pwm=pwm, V_batt=vb_arr)
