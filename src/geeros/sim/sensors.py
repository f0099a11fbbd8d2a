"""The robot's sensors: wheel encoders and the MPU9250's accelerometer and gyro, seeded.

Every effect can be switched off (:class:`SensorConfig`); ``ideal=True`` switches all of
them off and then means: ``thetames = theta`` exactly (not ``sin(theta)``), gyro
``= omega``, ``vx = v_m``, ``xi = xi``, wheel speeds the true ones, ``theta_m`` and ``psi``
exact. This is the "ideal sensors" case of the published closed-loop poles.

Effects modelled (defaults on; figures from the maker's Geeros.py v3.1 and mpu9250.py,
``docs/program.md``, and the InvenSense MPU-9250 product specification rev. 1.1):

* **Encoders**: 816 counts per wheel revolution (both edges of one channel on the motor
  shaft, ratio 34); counts are ``floor`` of the angle in counts. The encoder sits on the
  motor, so it measures the wheel's rotation **relative to the body**
  (``theta_wheel - theta``), as on the robot (switch ``encoder_relative``).
  Speed: the program's sliding window, ``omega_wheel = (2 pi / 816) dcounts / (10 dt)``
  over the last 10 periods (nominal ``dt``, as Geeros.py writes it).
* **Accelerometer**: ``thetames = -accel_y = -f_fwd / g`` (in g) where ``f_fwd`` is the
  specific force along the body's forward axis at the IMU height ``h_imu`` (default: the
  body height ``a``; an assumption, the IMU board sits on the top deck), from
  :meth:`geeros.model.numeric.GeerosModel.imu`. The body's own acceleration enters it: that
  is physics, not noise (switch ``accel_contamination``; off gives ``sin(theta)``).
  Noise density 300 ug/sqrt(Hz) (datasheet, accelerometer noise power spectral density).
  Plus a constant zero-g offset per robot, normal with standard deviation
  ``accel_offset_std`` (30 mg: the datasheet's zero-g initial calibration tolerance,
  +-60 mg on X and Y, read as two standard deviations; Geeros.py never calibrates it).
* **Gyro**: ``omega = -gyro_x`` = tilt rate, noise density 0.01 deg/s/sqrt(Hz)
  (datasheet, rate noise spectral density), plus a constant bias per robot, normal with
  standard deviation ``gyro_bias_std`` (2.5 deg/s: the datasheet's initial zero-rate
  output tolerance, +-5 deg/s at 25 C, read as two standard deviations; Geeros.py does no
  offset calibration at power-on, so the whole tolerance reaches its filter).
* **Low-pass**: the on-chip DLPF at its slowest setting, ``mpu9250.py`` writes
  ``DLPF_CFG = 6`` and ``A_DLPFCFG = 6`` (register map: 5 Hz, delay 33.48 ms for the gyro,
  5.05 Hz and 32.48 ms for the accelerometer, internal rate 1 kHz) and
  ``SMPLRT_DIV = 4`` (registers refreshed at 1 kHz / 5 = 200 Hz). Modelled as a
  first-order filter ``y += (1 - exp(-2 pi f h)) (u - y)`` (its DC delay ``1/(2 pi 5 Hz)
  = 32 ms`` matches the datasheet's) run at every physics step ``h`` (1 ms: the 1 kHz
  internal rate) on the specific force and rate at that instant, its output latched into
  the registers every ``1 / imu_register_hz`` (5 ms) with a per-robot phase (the chip's
  clock is not the program's); the program reads the latest latch (switch ``imu_timing``;
  off: the filter updated at the control rate at the tick, as a simpler model). White
  noise is added at the tick with the per-sample standard deviation
  ``density * sqrt(1 / (2 dt))`` (the Nyquist band of the control rate) and filtered at
  the control rate, so it has the density's variance over the filter's noise bandwidth
  (it is linear: filtering it apart from the signal changes nothing but the time step).
* **The A-Star's clock**: the motor board counts the encoders over its own 10 ms timer, not
  in step with the program: the counts the program reads at ``t_k`` were taken at
  ``t_k - lag``, ``lag`` uniform over a period per robot, rounded to the physics step
  (switch ``astar_phase``).
  The filter starts in steady state on the body held still at its initial pose (the
  static reading, without the body's acceleration).
* **Quantisation**: 16-bit registers at +-2 g (1/16384 g) and +-250 deg/s (1/131.072
  deg/s), with saturation at full scale; then ``mpu9250.py``'s ``round(y * ares, 3)``:
  the accelerometer reaches the program rounded to 0.001 g (switch ``accel_rounding``;
  the gyro's 0.001 deg/s rounding is finer than its register step and not modelled).
* **The program's conversion**: counts to wheel speeds, ``vx`` and ``xi`` with the
  program's own constants (:class:`geeros.control.program.ProgramConstants`: R = 0.045 m,
  W = 0.14 m, pi = 3.141592, 816 counts), not the plant's.

Noise comes from one counter-based stream per robot (:mod:`geeros.sim.noise`, Philox in
C, keyed by the seed and the robot's id), the very numbers the compiled engine draws, so
robot ``i`` sees the same noise alone or in a batch, in any chunk or thread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.special import ndtr

from geeros import robot
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.model.numeric import IX
from geeros.params import PARAMETER_NAMES
from geeros.sim import noise as streams
from geeros.sim.limits import MAX_SPEED_WINDOW

#: The 16-bit registers' range and mpu9250.py's rounding (geeros.robot; as in _fastloop.c).
_REG_MIN = float(-robot.IMU_REGISTER_SCALE)
_REG_MAX = float(robot.IMU_REGISTER_SCALE - 1)
_ROUNDING = 10.0**robot.ACCEL_ROUNDING_DECIMALS

#: Ticks of noise drawn at once per robot (a buffer: the streams are counter-based).
NOISE_BLOCK = 1024
#: Noise channels per tick: accelerometer and gyro normals, the jitter's uniform.
NOISE_CHANNELS = 3
_I_R, _I_W, _I_A = (PARAMETER_NAMES.index(k) for k in ("R", "W", "a"))
_G_INDEX = PARAMETER_NAMES.index("g")


@dataclass(frozen=True)
class SensorConfig:
    """Sensor effects, each switchable; ``ideal=True`` turns them all off.

    Attributes
    ----------
    ideal : bool
        Exact measurements (see module docstring).
    encoder_quantisation : bool
        Integer encoder counts.
    counts_per_rev : int
        Encoder counts per wheel revolution (816).
    speed_window : bool
        The program's sliding-window speed; off gives the exact wheel speed.
    window : int
        Window length in control periods (10).
    encoder_relative : bool
        Encoders measure the wheel relative to the body (motor-shaft encoder).
    accel_contamination : bool
        Body acceleration in the accelerometer reading.
    h_imu : float or None
        IMU height above the axle, m (``None``: the body height ``a``).
    accel_noise : bool
        Accelerometer white noise.
    accel_noise_density : float
        g/sqrt(Hz) (300e-6).
    gyro_noise : bool
        Gyro white noise.
    gyro_noise_density : float
        deg/s/sqrt(Hz) (0.01).
    gyro_bias : bool
        Constant gyro bias per robot.
    gyro_bias_std : float
        Standard deviation of the bias over robots, deg/s (2.5, uncalibrated).
    accel_offset : bool
        Constant accelerometer zero-g offset per robot.
    accel_offset_std : float
        Standard deviation of the offset over robots, g (0.030, uncalibrated).
    gyro_bias_dps, accel_offset_g : float or None
        A known bias (deg/s) and zero-g offset (g), the same for every robot, instead of
        the random draws (``None``: drawn). Used to replay a robot whose offsets were
        identified (:mod:`geeros.identify`); the streams of random numbers are unchanged.
    accel_rounding : bool
        The driver's rounding of the accelerometer to 0.001 g.
    quantisation : bool
        16-bit IMU registers with full-scale saturation.
    accel_range_g, gyro_range_dps : float
        Full scales (2 g, 250 deg/s).
    lowpass : bool
        On-chip low-pass filter.
    lowpass_hz : float
        Its bandwidth, Hz (5).
    imu_timing : bool
        The filter at the physics rate (1 kHz), registers latched at ``imu_register_hz``
        with a per-robot phase; off: the filter at the control rate, read at the tick.
    imu_register_hz : float
        Register refresh rate, Hz (200: 1 kHz / (1 + SMPLRT_DIV = 4)).
    astar_phase : bool
        Encoder counts taken on the A-Star's own clock, a per-robot lag within the period.
    clock_phases : tuple of two floats, optional
        The IMU's register phase and the A-Star's lag as fractions of their periods, in
        ``[0, 1)``, the same for every robot (a replay that does not know them); ``None``:
        drawn per robot from its noise stream.

    Raises
    ------
    GeerosInputError
        A count, window, density, standard deviation, full scale, bandwidth, IMU height
        or register rate out of range, a known bias above 100 deg/s or offset above 0.5 g,
        or a ``window`` that is not an integer.
    """

    ideal: bool = False
    encoder_quantisation: bool = True
    counts_per_rev: int = robot.COUNTS_PER_REV
    speed_window: bool = True
    window: int = robot.SPEED_WINDOW
    encoder_relative: bool = True
    accel_contamination: bool = True
    h_imu: float | None = None
    accel_noise: bool = True
    accel_noise_density: float = 300e-6
    gyro_noise: bool = True
    gyro_noise_density: float = 0.01
    gyro_bias: bool = True
    gyro_bias_std: float = 2.5
    accel_offset: bool = True
    accel_offset_std: float = 0.030
    accel_rounding: bool = True
    quantisation: bool = True
    accel_range_g: float = robot.ACCEL_FULL_SCALE_G
    gyro_range_dps: float = robot.GYRO_FULL_SCALE_DPS
    lowpass: bool = True
    lowpass_hz: float = 5.0
    imu_timing: bool = True
    imu_register_hz: float = 200.0
    astar_phase: bool = True
    gyro_bias_dps: float | None = None
    accel_offset_g: float | None = None
    clock_phases: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.ideal:
            for name in _SWITCHES:
                object.__setattr__(self, name, False)
        checks = {
            "counts_per_rev": self.counts_per_rev >= 1,
            "window": 1 <= self.window <= MAX_SPEED_WINDOW,
            "accel_noise_density": self.accel_noise_density >= 0,
            "gyro_noise_density": self.gyro_noise_density >= 0,
            "gyro_bias_std": self.gyro_bias_std >= 0,
            "accel_offset_std": 0 <= self.accel_offset_std <= 0.5,
            "accel_range_g": self.accel_range_g > 0,
            "gyro_range_dps": self.gyro_range_dps > 0, "lowpass_hz": self.lowpass_hz > 0,
            "h_imu": self.h_imu is None or 0 <= self.h_imu <= 2.0,
            "imu_register_hz": 0 < self.imu_register_hz <= 1e4,
            "gyro_bias_dps": self.gyro_bias_dps is None
            or (math.isfinite(self.gyro_bias_dps) and abs(self.gyro_bias_dps) <= 100.0),
            "accel_offset_g": self.accel_offset_g is None
            or (math.isfinite(self.accel_offset_g) and abs(self.accel_offset_g) <= 0.5),
        }  # fmt: skip
        if isinstance(self.window, bool) or not isinstance(self.window, int):
            raise GeerosInputError(
                _t("sensors.window = {window!r} must be an integer", window=self.window)
            )
        for name, ok in checks.items():
            if not ok:
                extra = _t(" (1 to {n} periods)", n=MAX_SPEED_WINDOW) if name == "window" else ""
                raise GeerosInputError(
                    _t(
                        "sensors.{name} = {value!r} is out of range{extra}",
                        name=name,
                        value=getattr(self, name),
                        extra=extra,
                    )
                )
        if self.clock_phases is not None:
            phases = tuple(self.clock_phases)
            if len(phases) != 2 or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and 0.0 <= v < 1.0
                for v in phases
            ):
                raise GeerosInputError(
                    _t(
                        "sensors.clock_phases = {clock_phases!r} must be two numbers in [0, 1)",
                        clock_phases=self.clock_phases
                    )
                )  # fmt: skip
            object.__setattr__(self, "clock_phases", tuple(float(v) for v in phases))

    def with_switches(self, **switches: bool) -> SensorConfig:
        """A copy with some effects switched (e.g. ``noise=False`` for all noise).

        Parameters
        ----------
        **switches : bool
            Field names of this class with their new values (any field, not only the
            switches); ``noise`` stands for ``accel_noise``, ``gyro_noise``, ``gyro_bias``
            and ``accel_offset`` together (a field also named explicitly wins).

        Returns
        -------
        SensorConfig
            The copy, validated again.

        Raises
        ------
        TypeError
            An unknown field name.
        """
        if "noise" in switches:
            flag = switches.pop("noise")
            switches = {"accel_noise": flag, "gyro_noise": flag, "gyro_bias": flag,
                        "accel_offset": flag, **switches}  # fmt: skip
        changes: dict[str, Any] = dict(switches)
        return replace(self, **changes)


#: The switchable effects (all False when ``ideal``).
_SWITCHES = ("encoder_quantisation", "speed_window", "encoder_relative", "accel_contamination",
             "accel_noise", "gyro_noise", "gyro_bias", "quantisation", "lowpass",
             "accel_offset", "accel_rounding", "imu_timing", "astar_phase")  # fmt: skip


@dataclass
class SensorReading:
    """Measurements at one tick, each ``(N,)``, in model conventions (see base.Measurements).

    Attributes
    ----------
    thetames : ndarray
        Accelerometer tilt measurement, ``-accel_y`` in g (``theta`` itself, rad, for
        ideal sensors).
    gyro : ndarray
        Gyro tilt rate, rad/s (bias and noise included).
    omega_RD, omega_RG : ndarray
        Right and left wheel speeds from the encoders, rad/s (> 0 rolling forward).
    vx : ndarray
        Longitudinal speed from the wheel speeds, m/s.
    xi : ndarray
        Yaw rate from the wheel speeds, rad/s (> 0 turning left).
    theta_m, psi : ndarray
        Mean wheel angle and yaw from the encoder counts, rad.

    ``vx``, ``xi`` and ``psi`` use the program's ``R`` and ``W``
    (:class:`geeros.control.program.ProgramConstants`), the plant's for ideal sensors.
    """

    thetames: np.ndarray
    gyro: np.ndarray
    omega_RD: np.ndarray
    omega_RG: np.ndarray
    vx: np.ndarray
    xi: np.ndarray
    theta_m: np.ndarray
    psi: np.ndarray


class NoiseSource:
    """Per-robot random streams (:mod:`geeros.sim.noise`), buffered :data:`NOISE_BLOCK` ticks.

    Robot ``i``'s constants (accelerometer offset, gyro bias, the IMU's register phase, the
    A-Star's clock phase, as standard normals) and its tick ``k``'s numbers are those of
    the stream keyed ``(seed, i)``: they depend on neither the batch size nor the order of
    the robots. ``robot_ids`` lets a batch reproduce given robots of a larger run.

    Parameters
    ----------
    seed : int
        The run's seed (the first word of each robot's Philox key).
    n : int
        Number of robots.
    robot_ids : array_like of int, shape (n,), optional
        The robots' indices in the run (default ``0 .. n-1``).

    Attributes
    ----------
    bias : ndarray, shape (n, 4)
        The per-robot constants as standard normals: accelerometer offset, gyro bias,
        IMU register phase, A-Star clock phase.

    Raises
    ------
    GeerosInputError
        If ``robot_ids`` does not have shape ``(n,)`` or holds ids outside ``[0, 2**64)``.
    """

    def __init__(self, seed: int, n: int, robot_ids: np.ndarray | None = None) -> None:
        ids = np.arange(n) if robot_ids is None else np.asarray(robot_ids, int)
        if ids.shape != (n,):
            raise GeerosInputError(_t("robot_ids must have shape ({n},)", n=n))
        if ids.size and (ids.min() < 0 or ids.max() >= streams.KEY_LIMIT):
            raise GeerosInputError(_t("robot_ids must be integers in [0, 2**64)"))
        self.seed = int(seed)
        self.ids = ids
        self.bias = streams.constants(self.seed, ids).reshape(n, 4)
        self._block = np.empty((n, 0, NOISE_CHANNELS))
        self._k = 0
        self._tick = 0  # the stream's tick of the buffer's first column

    def next(self) -> np.ndarray:
        """The next tick's numbers, ``(N, NOISE_CHANNELS)``.

        Returns
        -------
        ndarray, shape (N, NOISE_CHANNELS)
            Accelerometer and gyro normals and the jitter's uniform; a new block of
            :data:`NOISE_BLOCK` ticks is drawn from each robot's stream when the current one
            is used up.
        """
        if self._k >= self._block.shape[1]:
            self._tick += self._block.shape[1]
            self._block = streams.ticks(self.seed, self.ids, self._tick, NOISE_BLOCK)
            self._k = 0
        z = self._block[:, self._k, :]
        self._k += 1
        return z

    def last_uniform(self) -> np.ndarray:
        """The jitter's uniform on ``[0, 1)`` of the tick :meth:`next` gave last, ``(N,)``."""
        return self._block[:, self._k - 1, 2]


def check_gravity(accel_contamination: bool, g: Any) -> None:
    """Refuse ``g <= 0`` (any robot) when the accelerometer reads the body's acceleration.

    Parameters
    ----------
    accel_contamination : bool
        Whether the accelerometer reads the body's acceleration (in units of g).
    g : float or array_like
        Gravity of each robot, m/s^2.

    Raises
    ------
    GeerosInputError
        The accelerometer reads in units of g: undefined without gravity.
    """
    if accel_contamination and np.any(np.asarray(g) <= 0.0):
        raise GeerosInputError(
            _t(
                "parameter g = 0: the accelerometer reads in units of g (thetames = -f / g), "
                "undefined without gravity; use g > 0, or sensors without accelerometer "
                "contamination (accel_contamination = false, or ideal)"
            )
        )  # fmt: skip


class Sensors:
    """Encoders and IMU for a batch; holds the encoder history and the filters' states.

    ``program`` holds the program's constants used to turn counts into speeds
    (default :class:`geeros.control.program.ProgramConstants`); ``physics_dt`` the step at
    which :meth:`substep` is called between ticks (the IMU's internal rate, the A-Star's
    sampling instants).

    Parameters
    ----------
    config : SensorConfig
        The effects modelled.
    p : ndarray, shape (N, n_params) or (n_params,)
        Physical parameters in :data:`geeros.params.PARAMETER_NAMES` order (``R``, ``W``,
        ``a`` and ``g`` are used), one row per robot or one for all.
    n : int
        Number of robots.
    control_dt : float
        Nominal control period, s (the speed window and the noise bandwidth use it).
    noise : NoiseSource
        The robots' random streams (offsets, biases, phases, white noise).
    program : ProgramConstants, optional
        The program's constants that turn counts into speeds (default
        :class:`geeros.control.program.ProgramConstants`).
    physics_dt : float
        Physics step, s, at which :meth:`substep` is called (default 0.001: the IMU's
        1 kHz internal rate).
    """

    def __init__(self, config: SensorConfig, p: np.ndarray, n: int, control_dt: float,
                 noise: NoiseSource, program: Any = None,
                 physics_dt: float = 0.001) -> None:  # fmt: skip
        from geeros.control.program import ProgramConstants

        self.config = config
        self.n = n
        self.dt = float(control_dt)
        self.noise = noise
        self.program = ProgramConstants() if program is None else program
        self.set_params(p)
        c = config
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * c.lowpass_hz * self.dt)
        nyquist = math.sqrt(1.0 / (2.0 * self.dt))
        self._sd_acc = c.accel_noise_density * nyquist if c.accel_noise else 0.0
        self._sd_gyro = math.radians(c.gyro_noise_density) * nyquist if c.gyro_noise else 0.0
        self._bias = (math.radians(c.gyro_bias_std) * noise.bias[:, 1] if c.gyro_bias
                      else np.zeros(n))  # fmt: skip
        self._offset = (c.accel_offset_std * noise.bias[:, 0] if c.accel_offset
                        else np.zeros(n))  # fmt: skip
        if c.gyro_bias and c.gyro_bias_dps is not None:
            self._bias = np.full(n, math.radians(c.gyro_bias_dps))
        if c.accel_offset and c.accel_offset_g is not None:
            self._offset = np.full(n, float(c.accel_offset_g))
        self._lsb_acc = c.accel_range_g / float(robot.IMU_REGISTER_SCALE)
        self._lsb_gyro = math.radians(c.gyro_range_dps) / float(robot.IMU_REGISTER_SCALE)
        self._cpr = c.counts_per_rev / (2.0 * math.pi)
        # Geeros.py: omega = 2 ((2 pi_p counts) / 1632) / (Nmoy dt), its own pi and counts.
        pc = self.program
        self._spd_factor = 2.0 * pc.pi / (pc.counts_per_rev * c.window * self.dt)
        self._R_p, self._W_p = float(pc.R), float(pc.W)
        self._hist: np.ndarray | None = None
        self._filt: tuple[np.ndarray, np.ndarray] | None = None
        self._k = 0
        # Sub-period timing (sensors sampled between ticks, see :meth:`substep`).
        self.h = float(physics_dt)
        self.nsub = max(round(self.dt / self.h), 1)
        timed = not c.ideal
        self.imu_timed = timed and c.imu_timing
        self.astar_timed = timed and c.astar_phase
        self._alpha_h = 1.0 - math.exp(-2.0 * math.pi * c.lowpass_hz * self.h)
        self.reg_period = max(round(1.0 / (c.imu_register_hz * self.h)), 1)
        if c.clock_phases is not None:
            u = np.tile(np.asarray(c.clock_phases, float), (n, 1))
        else:
            u = ndtr(noise.bias[:, 2:4]) if n else np.zeros((0, 2))
        self.reg_phase = np.minimum(np.floor(u[:, 0] * self.reg_period), self.reg_period - 1)
        lag = np.minimum(np.floor(u[:, 1] * self.nsub), self.nsub - 1)
        # The A-Star samples at substep nsub - lag of each period (nsub: at the tick).
        self.astar_substep = (self.nsub - lag).astype(int) if self.astar_timed else np.full(
            n, self.nsub)  # fmt: skip
        # One phase shared by the whole batch (always for one robot): scalar tests.
        self._one_phase = bool(n) and bool(np.all(self.reg_phase == self.reg_phase[0]))
        self._one_lag = bool(n) and bool(np.all(self.astar_substep == self.astar_substep[0]))
        self._reg: tuple[np.ndarray, np.ndarray] | None = None
        self._nfilt: tuple[np.ndarray, np.ndarray] = (np.zeros(n), np.zeros(n))
        self._astar: np.ndarray | None = None

    def set_params(self, p: np.ndarray) -> None:
        """Use (possibly changed) physical parameters, one row per robot or one for all.

        Parameters
        ----------
        p : ndarray, shape (N, n_params) or (n_params,)
            Values in :data:`geeros.params.PARAMETER_NAMES` order; ``R``, ``W``, ``g`` and
            (when ``h_imu`` is ``None``) ``a`` are taken from it.
        """
        p2 = np.broadcast_to(np.asarray(p, float).reshape(-1, len(PARAMETER_NAMES)),
                             (self.n, len(PARAMETER_NAMES)))  # fmt: skip
        self.R, self.W, self.g = p2[:, _I_R].copy(), p2[:, _I_W].copy(), p2[:, _G_INDEX].copy()
        check_gravity(self.config.accel_contamination, self.g)
        h = self.config.h_imu
        self.h_imu = p2[:, _I_A].copy() if h is None else np.full(self.n, float(h))

    def reset(self) -> None:
        """Forget the encoder history and filter states (the next reading re-initialises)."""
        self._hist = None
        self._filt = None
        self._reg = None
        self._astar = None
        self._nfilt = (np.zeros(self.n), np.zeros(self.n))

    @property
    def needs_substeps(self) -> bool:
        """Whether the sensors must see the plant between ticks (:meth:`substep`)."""
        late = bool(np.any(self.astar_substep != self.nsub))
        return self.imu_timed or (self.astar_timed and late)

    def _start(self, x: np.ndarray) -> None:
        """Steady state on the body held still at ``x`` (before the first tick)."""
        if self._filt is None:
            self._filt = (self._static_acc(x), x[:, IX.omega] + self._bias)
            if self.imu_timed:
                self._reg = self._filt
        if self._astar is None and self.astar_timed:
            self._astar = self._counts(x)

    def hold_still(self, mask: np.ndarray, x: np.ndarray) -> None:
        """The robots of ``mask`` were put in pose ``x`` and held still a moment (the
        twin's lift): filters and registers settle on the static reading, the encoder
        window and the A-Star's sample on the counts of the pose.

        Does nothing for ideal sensors or before the sensors first sampled the plant.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots that were placed.
        x : ndarray, shape (N, n_x)
            Their new states (rows outside ``mask`` are not used).
        """
        if self.config.ideal or self._filt is None:
            return
        m = np.asarray(mask, bool)
        acc0, gyro0 = self._static_acc(x), x[:, IX.omega] + self._bias
        fa, fg = self._filt
        self._filt = (np.where(m, acc0, fa), np.where(m, gyro0, fg))
        if self._reg is not None:
            ra, rg = self._reg
            self._reg = (np.where(m, acc0, ra), np.where(m, gyro0, rg))
        na, ng = self._nfilt
        self._nfilt = (np.where(m, 0.0, na), np.where(m, 0.0, ng))
        counts = self._counts(x)
        if self._astar is not None:
            self._astar = np.where(m[:, None], counts, self._astar)
        if self._hist is not None:
            self._hist[m] = counts[m][:, None, :]

    def impact(self, mask: np.ndarray, theta: np.ndarray) -> None:
        """A body hitting the ground (``mask``, tilt ``theta`` at the ground): the shock,
        many g for a few ms, saturates the accelerometer on the side of the fall; the
        low-pass filter (and the registers) then hold that full scale and relax to the
        lying reading (a face-down body reads +1 g, on its back -1 g).

        Does nothing for ideal sensors or before the sensors first sampled the plant.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots that hit the ground at this instant.
        theta : ndarray, shape (N,)
            Their tilt at the ground, rad (> 0: fallen forward, the accelerometer's
            filter set to ``+accel_range_g``; otherwise ``-accel_range_g``).
        """
        c = self.config
        if c.ideal or self._filt is None:
            return
        hit = np.where(np.asarray(theta) > 0, 1.0, -1.0) * c.accel_range_g
        fa, fg = self._filt
        self._filt = (np.where(mask, hit, fa), fg)
        if self._reg is not None:
            ra, rg = self._reg
            self._reg = (np.where(mask, hit, ra), rg)

    def _counts(self, x: np.ndarray) -> np.ndarray:
        ang = self.wheel_angles(x) * self._cpr
        return np.floor(ang) if self.config.encoder_quantisation else ang

    def substep(self, j: int, g: int, x: np.ndarray, imu: np.ndarray | None) -> None:
        """The plant at the end of physics step ``j`` (1..nsub) of the period, global step
        ``g``: the IMU's 1 kHz filter and its 200 Hz latch, the A-Star's sample.

        Parameters
        ----------
        j : int
            Physics step within the control period, 1 to ``nsub`` (``nsub``: at the tick).
        g : int
            Global physics step count (the registers latch when ``g`` modulo their period
            equals the robot's phase).
        x : ndarray, shape (N, n_x)
            The plant's states at that instant.
        imu : ndarray, shape (N, 5), or None
            The ideal IMU at that instant (:meth:`geeros.model.numeric.GeerosModel.imu`);
            ``None`` when not needed (no contamination: then ``sin(theta)`` and
            ``omega``).
        """
        c = self.config
        self._start(x)
        if self.imu_timed:
            if imu is not None:
                acc = -imu[:, 0] / self.g
                gyro = imu[:, 3] + self._bias
            else:
                acc = np.sin(x[:, IX.theta])
                gyro = x[:, IX.omega] + self._bias
            acc = acc + self._offset
            fa, fg = self._filt  # type: ignore[misc]
            if c.lowpass:
                fa = fa + self._alpha_h * (acc - fa)
                fg = fg + self._alpha_h * (gyro - fg)
            else:
                fa, fg = acc, gyro
            self._filt = (fa, fg)
            if self._one_phase:
                if g % self.reg_period == self.reg_phase[0]:
                    self._reg = (fa, fg)
                self._substep_astar(j, x)
                return
            latch = np.asarray((g % self.reg_period) == self.reg_phase)
            if latch.all():
                self._reg = (fa, fg)
            elif latch.any():
                ra, rg = self._reg  # type: ignore[misc]
                self._reg = (np.where(latch, fa, ra), np.where(latch, fg, rg))
        self._substep_astar(j, x)

    def _substep_astar(self, j: int, x: np.ndarray) -> None:
        if not self.astar_timed:
            return
        if self._one_lag:
            if j == self.astar_substep[0]:
                self._astar = self._counts(x)
            return
        take = np.asarray(self.astar_substep == j)
        if take.any() and self._astar is not None:
            self._astar = np.where(take[:, None], self._counts(x), self._astar)

    def wheel_angles(self, x: np.ndarray) -> np.ndarray:
        """Angles the encoders see, ``(N, 2)`` as ``[RD, RG]``, rad (> 0 rolling forward).

        Parameters
        ----------
        x : ndarray, shape (N, n_x)
            Plant states.

        Returns
        -------
        ndarray, shape (N, 2)
            ``theta_m +- (W / 2R) psi`` (right wheel ``+``), minus the tilt ``theta`` when
            the encoders sit on the motors (``encoder_relative``).
        """
        half = self.W / (2.0 * self.R) * x[:, IX.psi]  # right wheel at -W/2 turns more for psi > 0
        rel = x[:, IX.theta] if self.config.encoder_relative else 0.0
        return np.stack([x[:, IX.theta_m] + half - rel, x[:, IX.theta_m] - half - rel], axis=1)

    def _static_acc(self, x: np.ndarray) -> np.ndarray:
        """The accelerometer's reading of a body at rest at ``x`` (gravity alone), offset
        included, before the filter: ``-f_fwd / g`` with ``f_fwd = -g sin(theta)``."""
        if self.config.accel_contamination:
            acc = -(-self.g * np.sin(x[:, IX.theta])) / self.g
        else:
            acc = np.sin(x[:, IX.theta])
        return acc + self._offset

    def _registers(self, acc: np.ndarray, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """16-bit registers (with saturation) and the driver's 0.001 g rounding."""
        c = self.config
        if c.quantisation:
            la, lg = self._lsb_acc, self._lsb_gyro
            acc = np.minimum(np.maximum(np.round(acc / la), _REG_MIN), _REG_MAX) * la
            gyro = np.minimum(np.maximum(np.round(gyro / lg), _REG_MIN), _REG_MAX) * lg
        if c.accel_rounding:
            acc = np.round(acc * _ROUNDING) / _ROUNDING  # mpu9250.py: round(y * ares, 3)
        return acc, gyro

    def static_thetames(self, x: np.ndarray) -> np.ndarray:
        """What the program reads of the body held still at ``x``: the filter's steady
        state on the static reading, through the registers (``start="immediate"``).

        Parameters
        ----------
        x : ndarray, shape (N, n_x)
            Plant states, the body at rest.

        Returns
        -------
        ndarray, shape (N,)
            The accelerometer reading, g, offset, quantisation and rounding included
            (``theta`` itself, rad, for ideal sensors); no noise is drawn.
        """
        if self.config.ideal:
            return x[:, IX.theta].copy()
        return self._registers(self._static_acc(x), x[:, IX.omega] + self._bias)[0]

    def measure(self, x: np.ndarray, imu: np.ndarray) -> SensorReading:
        """Readings for states ``x`` ``(N, n_x)`` and ideal IMU outputs ``imu`` ``(N, 5)``.

        One call advances the noise stream, the filters and the encoder window by a tick.

        Parameters
        ----------
        x : ndarray, shape (N, n_x)
            Plant states at the tick.
        imu : ndarray, shape (N, 5)
            :meth:`geeros.model.numeric.GeerosModel.imu` at the sensor height (specific
            force, m/s^2, and rates, rad/s); used when the IMU is not timed at the
            physics rate (:meth:`substep` feeds it otherwise).

        Returns
        -------
        SensorReading
        """
        c = self.config
        z = self.noise.next()
        R, W = self.R, self.W
        Rp, Wp = self._R_p, self._W_p
        # Encoders (right wheel RD at -W/2 turns faster when psi increases)
        if c.ideal:
            half = W / (2.0 * R) * x[:, IX.psi]
            ang_D, ang_G = x[:, IX.theta_m] + half, x[:, IX.theta_m] - half
            spd_D = (x[:, IX.v_m] + W / 2 * x[:, IX.xi]) / R
            spd_G = (x[:, IX.v_m] - W / 2 * x[:, IX.xi]) / R
            vx = (spd_D + spd_G) * (R / 2.0)
            xi = (spd_D - spd_G) * (R / W)
            theta_m = (ang_D + ang_G) / 2.0
            psi = (ang_D - ang_G) * (R / W)
        else:
            self._start(x)
            counts = self._astar.copy() if self.astar_timed else self._counts(x)  # type: ignore[union-attr]
            ang_D, ang_G = counts[:, 0] / self._cpr, counts[:, 1] / self._cpr
            if c.speed_window:
                if self._hist is None:
                    self._hist = np.repeat(counts[:, None, :], c.window + 1, axis=1)
                    self._k = 0
                oldest = self._hist[:, (self._k + 1) % (c.window + 1), :]
                # Geeros.py: omega = 2 (2 pi counts / 1632) / (10 dt), counts over 10 periods
                spd = (counts - oldest) * self._spd_factor
                self._hist[:, self._k % (c.window + 1), :] = counts
                self._k += 1
                spd_D, spd_G = spd[:, 0], spd[:, 1]
            else:
                rel = x[:, IX.omega] if c.encoder_relative else 0.0
                spd_D = (x[:, IX.v_m] + W / 2 * x[:, IX.xi]) / R - rel
                spd_G = (x[:, IX.v_m] - W / 2 * x[:, IX.xi]) / R - rel
            # The program's vxmes and ximes (model yaw sign), with its own R and W.
            vx = (spd_D + spd_G) * (Rp / 2.0)
            xi = (spd_D - spd_G) * (Rp / Wp)
            theta_m = (ang_D + ang_G) / 2.0
            psi = (ang_D - ang_G) * (Rp / Wp)
        # IMU
        if c.ideal:
            acc, gyro = x[:, IX.theta].copy(), x[:, IX.omega].copy()
        elif self.imu_timed:
            # The registers' latest latch, plus the white noise filtered at the tick rate.
            na, ng = self._nfilt
            if c.lowpass:
                na = na + self._alpha * (self._sd_acc * z[:, 0] - na)
                ng = ng + self._alpha * (self._sd_gyro * z[:, 1] - ng)
            else:
                na, ng = self._sd_acc * z[:, 0], self._sd_gyro * z[:, 1]
            self._nfilt = (na, ng)
            ra, rg = self._reg  # type: ignore[misc]
            acc, gyro = self._registers(ra + na, rg + ng)
        else:
            acc = -imu[:, 0] / self.g if c.accel_contamination else np.sin(x[:, IX.theta])
            acc = acc + self._offset
            gyro = imu[:, 3] + self._bias
            if self._sd_acc:
                acc = acc + self._sd_acc * z[:, 0]
            if self._sd_gyro:
                gyro = gyro + self._sd_gyro * z[:, 1]
            if c.lowpass:
                self._start(x)  # steady state on the body held still at its initial pose
                fa, fg = self._filt  # type: ignore[misc]
                self._filt = (fa + self._alpha * (acc - fa), fg + self._alpha * (gyro - fg))
                acc, gyro = self._filt
            acc, gyro = self._registers(acc, gyro)
        return SensorReading(thetames=acc, gyro=gyro, omega_RD=spd_D, omega_RG=spd_G, vx=vx,
                             xi=xi, theta_m=theta_m, psi=psi)  # fmt: skip
