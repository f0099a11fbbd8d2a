"""The wheels-free set-up: the robot held still, each wheel spinning in the air.

This is the set-up of the lab programs CommandeEnTension2.py (open-loop voltage) and
AsservissementVitesse2.py (wheel-speed PID) (``shared/reference/lab-programs.md``,
sections 1-4): the body does not move, so each wheel is a rotor of inertia
``J = J_W + n^2 J_m`` (the wheel and the motor's rotor reflected through the gears, the
seed's eq. 18 with ``theta' = 0``) driven by the seed's motor (eqs. 26-30, inductance
neglected as in the ``rigid`` variant)::

    J domega/dt = n K_t i - d omega,   i = (V - n K_b omega) / R_m

i.e. ``domega/dt = (b V - c omega) / J`` with ``b = n K_t / R_m`` and
``c = n^2 K_t K_b / R_m + d``. With the voltage held over each 10 ms period the solution
is exact (no integrator error): ``omega_{k+1} = omega_ss + (omega_k - omega_ss) e^{-c T / J}``,
``omega_ss = b V / c``, and the angle its integral. No wheel-ground friction ``f_w`` (the
wheel is in the air). The electrical time constant ``L / R_m`` (1 ms with eq. 56) is
neglected beside the mechanical one ``J R_m / (n^2 K_t K_b + d R_m)`` (about 85 ms);
``tests/test_stand.py`` measures what that costs against the inductance model.

What the programs do each period (lab-programs.md, 2.2, 2.3, 3):

* the set-point ``u`` (the generator's output, routed to the selected motors) is clipped to
  +-6 V (``umin``/``umax``, applied by these programs), turned into
  ``PWM = trunc(400 u / Vb)`` (``Vb = max(6.4, battery)``) saturated to +-400; the motor
  sees ``PWM / 400 * battery``;
* the wheel speed is measured from encoder counts: 816 counts per wheel revolution
  (``floor`` of the angle), summed over the last 10 periods, ``omega = 2 (2 pi_p counts /
  1632) / (10 dt)`` with the program's ``pi_p = 3.141592``: a resolution of 0.0770 rad/s
  and a mean lag of 50 ms.

In program units a positive voltage gives a positive speed on either wheel (the speed PID
relies on it), so each wheel is simulated in its own program units.

:class:`Stand` runs the same set-up one period at a time, for the twin's ``tension`` and
``vitesse`` programs (:mod:`geeros.server.programs`); :mod:`geeros.identify` fits the motor
parameters with :func:`simulate_stand`.

>>> import numpy as np
>>> from geeros.params import preset
>>> u = np.full(300, 3.0)                      # 3 V for 3 s on the right motor
>>> res = simulate_stand(preset(), u, np.zeros(300), v_batt=7.4)
>>> round(float(res.omega_true[-1, 0, 0]), 2)  # steady state b V / c, rad/s
8.28
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import ParameterSet
from geeros.sim.actuators import PWM_FULL_SCALE

#: The program's voltage clip on the stand, V (``umin``/``umax``, applied there).
STAND_V_LIMIT = 6.0
#: Lowest battery voltage the programs use in their PWM computation, V.
V_BATT_FLOOR = 6.4


@dataclass(frozen=True)
class StandProgram:
    """What the wheels-free programs do to their set-points and counts.

    Attributes
    ----------
    dt : float
        Control period, s (0.01).
    window : int
        Speed window, periods (10).
    counts_per_rev : int
        Encoder counts per wheel revolution (816).
    pi : float
        The programs' pi (3.141592).
    v_limit : float or None
        Voltage clip, V (6; ``None`` for none).
    quantise : bool
        Integer encoder counts (``False``: the expected, unquantised window speed).
    pwm : bool
        The PWM truncation (``False``: the clipped set-point is applied exactly).
    """

    dt: float = 0.01
    window: int = 10
    counts_per_rev: int = 816
    pi: float = 3.141592
    v_limit: float | None = STAND_V_LIMIT
    quantise: bool = True
    pwm: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise GeerosInputError(
                _t("stand dt = {dt!r} must be a positive number of s", dt=self.dt)
            )
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 1:
            raise GeerosInputError(
                _t("stand window = {window!r} must be an integer >= 1", window=self.window)
            )

    @property
    def resolution(self) -> float:
        """One count in the window, as a wheel speed, rad/s (0.0770)."""
        return 2.0 * self.pi / (self.counts_per_rev * self.window * self.dt)

    def applied(self, u: np.ndarray, v_batt: np.ndarray) -> np.ndarray:
        """Voltages reaching the motors for set-points ``u`` (V) and battery ``v_batt`` (V)."""
        u = np.asarray(u, float)
        if self.v_limit is not None:
            u = np.clip(u, -self.v_limit, self.v_limit)
        vb = np.broadcast_to(np.asarray(v_batt, float), u.shape)
        if not self.pwm:
            return np.clip(u, -vb, vb)
        pwm = np.trunc(PWM_FULL_SCALE * u / np.maximum(vb, V_BATT_FLOOR))
        pwm = np.clip(pwm, -PWM_FULL_SCALE, PWM_FULL_SCALE)
        return pwm / PWM_FULL_SCALE * vb


@dataclass
class StandResult:
    """A stand run: arrays ``(ticks, N, 2)`` with wheels ``[RD, RG]`` in program units.

    Attributes
    ----------
    t : array (ticks,)
        Tick times, s (tick ``k`` at ``k dt``; its measurement covers ``[t_k - 10 dt, t_k]``
        and its voltage applies over ``[t_k, t_k + dt]``).
    V : array
        Applied voltages, V.
    omega_meas : array
        The program's wheel speeds, rad/s.
    omega_true : array
        True wheel speeds at the ticks, rad/s.
    """

    t: np.ndarray
    V: np.ndarray
    omega_meas: np.ndarray
    omega_true: np.ndarray


def motor_coefficients(params: ParameterSet | Sequence[ParameterSet]) -> tuple[np.ndarray, ...]:
    """``(b, c, J)`` per parameter set: ``domega/dt = (b V - c omega) / J`` on the stand."""
    ps = [params] if isinstance(params, ParameterSet) else list(params)
    b = np.array([p.n * p.K_t / p.R_m for p in ps])
    c = np.array([p.n**2 * p.K_t * p.K_b / p.R_m + p.d for p in ps])
    J = np.array([p.J_W + p.n**2 * p.J_m for p in ps])
    return b, c, J


def simulate_stand(
    params: ParameterSet | Sequence[ParameterSet],
    u_RD: np.ndarray,
    u_RG: np.ndarray,
    v_batt: float | np.ndarray = 7.4,
    program: StandProgram | None = None,
    omega0: tuple[float, float] = (0.0, 0.0),
) -> StandResult:
    """Both wheels in the air under the program's voltage path, for a batch of robots.

    Parameters
    ----------
    params : ParameterSet or sequence of ParameterSet
        One robot or a batch (``N``).
    u_RD, u_RG : array (ticks,)
        Voltage set-points per period (before the clip and the PWM), V.
    v_batt : float or array (ticks,)
        Battery voltage, V.
    program : StandProgram, optional
        The program's constants and effects (default :class:`StandProgram`).
    omega0 : (float, float)
        Wheel speeds at ``t = 0`` (held for the speed window before), rad/s.

    Returns
    -------
    StandResult

    Raises
    ------
    GeerosInputError
        Set-points of different lengths or not finite.
    """
    prog = StandProgram() if program is None else program
    u = np.stack([np.asarray(u_RD, float), np.asarray(u_RG, float)], axis=1)
    if u.ndim != 2 or not np.isfinite(u).all():
        raise GeerosInputError(_t("stand set-points must be finite arrays of equal length"))
    ticks = u.shape[0]
    vb = np.broadcast_to(np.asarray(v_batt, float), (ticks,))
    V = prog.applied(u, vb[:, None])  # (ticks, 2)
    b, c, J = motor_coefficients(params)
    N, T = b.size, prog.dt
    a = c / J
    decay = np.exp(-a * T)  # (N,)
    # (1 - e^{-aT}) / a, exact also for a -> 0 (a motor without damping)
    aT = a * T
    gain_int = np.where(aT > 1e-12, -np.expm1(-aT) / np.where(a > 0, a, 1.0), T)
    w_ss_per_volt = np.where(c > 0, b / np.where(c > 0, c, 1.0), np.inf)
    omega = np.broadcast_to(np.asarray(omega0, float), (N, 2)).copy()
    angle = np.zeros((N, 2))
    cpr = prog.counts_per_rev / (2.0 * math.pi)
    factor = 2.0 * prog.pi / (prog.counts_per_rev * prog.window * T)
    # Counts before t = 0: the wheels at omega0 for the window
    lag = np.arange(-prog.window, 0) * T
    hist = (lag[:, None, None] * omega[None]) * cpr  # (window, N, 2)
    if prog.quantise:
        hist = np.floor(hist)
    hist = list(hist)
    meas = np.empty((ticks, N, 2))
    true = np.empty((ticks, N, 2))
    for k in range(ticks):
        counts = angle * cpr
        if prog.quantise:
            counts = np.floor(counts)
        meas[k] = (counts - hist[0]) * factor
        hist.pop(0)
        hist.append(counts)
        true[k] = omega
        Vk = V[k][None, :]
        if np.all(c > 0):
            w_ss = w_ss_per_volt[:, None] * Vk
            angle = angle + w_ss * T + (omega - w_ss) * gain_int[:, None]
            omega = w_ss + (omega - w_ss) * decay[:, None]
        else:  # no damping at all: constant acceleration b V / J
            acc = (b / J)[:, None] * Vk
            angle = angle + omega * T + 0.5 * acc * T**2
            omega = omega + acc * T
    return StandResult(
        t=np.arange(ticks) * T,
        V=np.broadcast_to(V[:, None, :], (ticks, N, 2)),
        omega_meas=meas,
        omega_true=true,
    )


class Stand:
    """One robot on the stand, one period at a time: :func:`simulate_stand` as a stepper.

    Parameters
    ----------
    params : ParameterSet
        The robot.
    program : StandProgram, optional
        The program's constants and effects.
    v_batt : float
        Battery voltage, V.

    Examples
    --------
    >>> from geeros.params import preset
    >>> stand = Stand(preset())
    >>> for _ in range(300):
    ...     meas, V = stand.step((3.0, 0.0))
    >>> round(float(stand.omega[0]), 2), float(stand.omega[1])
    (8.28, 0.0)
    """

    def __init__(
        self, params: ParameterSet, program: StandProgram | None = None, v_batt: float = 7.4
    ) -> None:
        self.program = StandProgram() if program is None else program
        self.v_batt = float(v_batt)
        b, c, J = motor_coefficients(params)
        self.b, self.c, self.J = float(b[0]), float(c[0]), float(J[0])
        if not self.c > 0:
            raise GeerosInputError(_t("the stand needs a motor with damping (c > 0)"))
        T = self.program.dt
        a = self.c / self.J
        self._decay = math.exp(-a * T)
        self._gain_int = -math.expm1(-a * T) / a
        self._cpr = self.program.counts_per_rev / (2.0 * math.pi)
        self._factor = 2.0 * self.program.pi / (self.program.counts_per_rev
                                                * self.program.window * T)  # fmt: skip
        self.reset()

    def reset(self) -> None:
        """Wheels at rest, counts at zero."""
        self.omega = np.zeros(2)
        self.angle = np.zeros(2)
        self._hist = [np.zeros(2) for _ in range(self.program.window)]

    @property
    def steady_speed_per_volt(self) -> float:
        """``b / c``, rad/s per V."""
        return self.b / self.c

    @property
    def time_constant(self) -> float:
        """``J / c``, s."""
        return self.J / self.c

    def measure(self) -> np.ndarray:
        """This period's wheel speeds as the program computes them, ``[RD, RG]`` rad/s
        (the window of counts up to now); call once per period, before :meth:`apply`."""
        counts = self.angle * self._cpr
        if self.program.quantise:
            counts = np.floor(counts)
        meas = (counts - self._hist[0]) * self._factor
        self._hist.pop(0)
        self._hist.append(counts)
        return meas

    def apply(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """Hold set-points ``u = [RD, RG]`` (V) for one period; the applied voltages (V,
        after the clip and the PWM)."""
        T = self.program.dt
        V = self.program.applied(np.asarray(u, float), np.full(2, self.v_batt))
        w_ss = self.b / self.c * V
        self.angle = self.angle + w_ss * T + (self.omega - w_ss) * self._gain_int
        self.omega = w_ss + (self.omega - w_ss) * self._decay
        return V

    def step(self, u: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`measure`, then :meth:`apply` ``u``: ``(omega_meas, V)``."""
        meas = self.measure()
        return meas, self.apply(u)


def signal_generator(
    t: np.ndarray, type_signal: int, offset: float, amplitude: float, frequency: float
) -> np.ndarray:
    """CommandeEnTension2's (and AsservissementVitesse2's) generator at times ``t`` (s).

    ``typeSignal = 0``: square, ``offset + amplitude`` while ``(t mod 1/f) < 1/(2f)``, else
    ``offset`` (it starts high at ``t = 0``); any other value: ``offset + amplitude
    sin(2 pi f t)``; ``f <= 0``: the constant ``offset + amplitude`` (lab-programs.md, 3).

    >>> signal_generator(np.array([0.0, 0.4, 0.6, 1.0]), 0, 1.0, 2.0, 1.0).tolist()
    [3.0, 3.0, 1.0, 3.0]
    """
    t = np.asarray(t, float)
    if frequency <= 0:
        return np.full(t.shape, offset + amplitude)
    if type_signal == 0:
        period = 1.0 / frequency
        high = np.mod(t, period) < period / 2.0
        return np.where(high, offset + amplitude, offset)
    return offset + amplitude * np.sin(2.0 * math.pi * frequency * t)


def route(consigne: np.ndarray, moteurint: int) -> tuple[np.ndarray, np.ndarray]:
    """Set-points ``(u_RD, u_RG)`` of the motor selection ``moteurint`` (0 right, 1 left,
    2 both, anything else none; an unused motor gets 0 V)."""
    zero = np.zeros_like(np.asarray(consigne, float))
    right = consigne if moteurint in (0, 2) else zero
    left = consigne if moteurint in (1, 2) else zero
    return np.asarray(right, float), np.asarray(left, float)
