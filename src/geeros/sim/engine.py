"""The closed-loop engine: plant + actuators + sensors + the robot's program, for a batch.

Timing (one control period ``T = control_dt``, default 0.01 s):

1. at the tick ``t_k = k T`` the sensors sample the plant (the accelerometer uses the
   accelerations ``dx = f(x, u, w)`` at that instant);
2. the program (:class:`geeros.control.program.ControlProgram`) computes the commands with
   the measured period ``dt2``; the actuators turn them into PWM and applied voltages;
3. the plant is integrated over ``[t_k, t_k + T]`` with the inputs held (zero-order hold):
   fixed-step RK4 in C (``physics_dt``, default 1 ms, one call per period) or SciPy's
   adaptive ``solve_ivp``. With a computation delay ``d`` (and jitter ``e_k``) the period
   is split: the previous command for ``d + e_k`` (rounded to the physics step), then the
   new one.

Jitter: the program wakes ``e_k`` late, ``e_k`` uniform in ``[0, jitter)``; it measures
``dt2 = T + e_k - e_{k-1}`` and uses it in the filter and integrators. The sensors are
sampled on the nominal grid and the lateness is modelled as extra latency before the
command takes effect, so that every robot of a batch shares one time axis.

Batch: every quantity carries the robot index on its leading axis; parameters, initial
states, gains, multipliers and disturbance sizes may differ per robot. Noise comes from
one counter-based stream per robot (:mod:`geeros.sim.noise`: Philox keyed by the seed and
the robot's id, in C), so a batch gives the same signals as one-by-one runs.
A robot whose state becomes non-finite is frozen with status
``"diverged"``. One that reaches the ground (``|theta| >= fall_angle``, 90 deg) lies on
it: the body rests at ``+-fall_angle`` with every rate zero (and the motor currents), its
sensors read a body at rest (the accelerometer gravity alone, about ``+1 g`` on its face,
``-1 g`` on its back, the gyro its bias), status ``"fell"``. The impact saturates the
accelerometer on the side of the fall (:meth:`Sensors.impact`) and stops the program as
its ``|thetames| >= 1 g`` test would (``signe_ax`` from the side it lies on), so the level
start rule does not fire on the ground. The others
continue. :meth:`Simulation.start` lifts a lying robot upright and starts it.

Two implementations of :func:`simulate`: this module's Python step code is the test
oracle (and :class:`Simulation`, stepped by the real-time twin, is still it); whole runs go
by default (``fast="auto"``) through :mod:`geeros.sim.fast`, the engine compiled (its batch
driver shares the robots among threads on every core; it streams the metrics and keeps
only the signals :class:`~geeros.sim.result.Record` asks for)
(``sim/_fastloop.c`` linked with the generated ``model/_kernels.c``), whenever it supports
the configuration (stock or state-feedback controller, complementary filter, fixed-step
RK4; custom Python controllers, the Kalman filter and the adaptive solver stay here).
Why C: the Python path spends ~300 us of interpreter and NumPy overhead per 10 ms tick
(the sensors see every 1 ms physics step: the IMU's filter, the A-Star's clock), so a 10 s
run takes ~320 ms, ~5x faster than python-control's ``input_output_response`` of the
same loop (~1.5 s); compiled, it takes ~4 ms, 350-420x
(``python benchmarks/bench_closed_loop.py``). ``tests/test_sim_fast.py`` checks that both
paths give the same signals bit for bit, and the same events, status and metrics.

>>> from geeros.sim.sensors import SensorConfig
>>> res = simulate(SimConfig(duration=1.0, x0=[0, 0, 0, 0, 0.05, 0, 0, 0]))
>>> res.signals["theta"].shape, str(res.status[0])
((101, 1), 'ok')
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal, get_args

import numpy as np

from geeros import robot
from geeros import validation as check
from geeros.control.estimators import make_estimator
from geeros.control.program import ControlProgram, ProgramConstants
from geeros.errors import GeerosInputError, UnsupportedConfigError
from geeros.i18n import _t
from geeros.model import ckernels
from geeros.model.numeric import (
    IX,
    GeerosModel,
    params_array,
    rhs_kernel,
    states_of,
)
from geeros.params import PARAMETER_NAMES, ParameterSet, preset
from geeros.sim import fast as fastloop
from geeros.sim import limits
from geeros.sim.actuators import ActuatorConfig, Actuators
from geeros.sim.disturbances import Payload, Push, disturbance_forces
from geeros.sim.references import CommandTimeout, Profile
from geeros.sim.result import SIGNAL_UNITS, Event, Record, SimResult, run_meta
from geeros.sim.sensors import NoiseSource, SensorConfig, Sensors

_ZERO_W = np.zeros((1, 3))


Variant = Literal["rigid", "inductance"]
Equations = Literal["exact", "seed"]
Solver = Literal["rk4", "adaptive"]
Estimator = Literal["complementary", "kalman"]
StartMode = Literal["immediate", "lift", "command"]
Backend = Literal["auto", "c", "numpy"]
#: The string fields of :class:`SimConfig` and their allowed values.
_CHOICES: dict[str, tuple[str, ...]] = {
    "variant": get_args(Variant), "equations": get_args(Equations), "solver": get_args(Solver),
    "estimator": get_args(Estimator), "start": get_args(StartMode), "backend": get_args(Backend),
}  # fmt: skip


@dataclass(frozen=True)
class SimConfig:
    """Everything a closed-loop run needs (the scenario file's content, resolved).

    Attributes
    ----------
    params : ParameterSet or sequence of ParameterSet
        Physical parameters, shared or one per robot.
    n : int or None
        Number of robots (``None``: from ``params`` or ``x0``, else 1).
    variant : {"rigid", "inductance"}
        Plant model variant.
    equations : {"exact", "seed"}
        The plant's equations: the exact non-holonomic model (default) or the seed's
        (:mod:`geeros.model.numeric`).
    duration : float
        Simulated time, s.
    physics_dt, control_dt : float
        RK4 step and control period, s (``control_dt`` a multiple of ``physics_dt``).
    solver : {"rk4", "adaptive"}
        Fixed-step RK4 (C) or SciPy ``solve_ivp`` (``method``, ``rtol``, ``atol``).
    x0 : array (n_x,) or (N, n_x), optional
        Initial state (default upright at rest).
    controller : str or Controller
        ``"stock"``, ``"lqr"``, ``"place"`` or an object with ``reset``/``step``.
    controller_options, estimator_options : dict
        Keyword options of :func:`make_controller` and :func:`make_estimator`.
    estimator : {"complementary", "kalman"}
        Tilt estimator.
    sensors, actuators : SensorConfig, ActuatorConfig
        Sensor and actuator effects.
    start : {"immediate", "lift", "command"}
        The program's start logic (:mod:`geeros.control.program`): ``"lift"`` is
        Geeros.py's level rule from power-on, ``"immediate"`` a robot held still at
        ``x0`` then released at ``t = 0``, ``"command"`` waits for :meth:`Simulation.start`.
    program_constants : ProgramConstants
        The program's own R, W, pi and counts per revolution (apart from ``params``).
    delay, jitter : float
        Computation delay and maximum wake-up lateness, s (``delay + jitter < control_dt``).
    seed : int
        Seed of the per-robot noise streams.
    robot_ids : array (N,), optional
        Which children of the seed sequence the robots use (default ``0..N-1``).
    speed, yaw_rate : Profile
        Set-point profiles in model units (m/s, rad/s > 0 left).
    pushes, payloads : sequence of Push, Payload
        Disturbances.
    multipliers : dict
        Initial gain multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``.
    command_timeout : float or None
        Set-points given through :meth:`Simulation.set_references` fall to zero after this
        long without a new one, s (2 s, the program's); ``None`` disables it.
    fall_angle : float
        ``|theta|`` at which the robot lies on the ground and is frozen, rad.
    backend : {"auto", "c", "numpy"}
        Plant integrator backend.
    name : str
        Scenario name (recorded in the result's meta).
    fast : {"auto", True, False}
        :func:`simulate` through the compiled loop :mod:`geeros.sim.fast` (``True``: or
        fail), the Python step code (``False``), or the former when it supports the
        configuration (``"auto"``). The results are the same.
    method, rtol, atol : str, float, float
        ``solve_ivp``'s method and tolerances for ``solver="adaptive"``.
    record : Record
        Which signals :func:`simulate` keeps (:class:`geeros.sim.result.Record`: signals,
        robots, every n-th tick); the metrics are computed either way (streamed).
    max_memory : float or None
        Ceiling of :func:`geeros.sim.limits.memory_estimate` checked by :func:`simulate`
        before a run, bytes (default 2 GiB; ``None``: no ceiling). The other work limits
        (``physics_dt`` >= 1e-5 s, <= 1,000 pushes and payloads; a whole run's duration
        <= 3,600 s, checked by :func:`simulate`) are fixed: :mod:`geeros.sim.limits`.
    """

    params: ParameterSet | Sequence[ParameterSet] = field(default_factory=preset)
    n: int | None = None
    variant: Variant = "rigid"
    equations: Equations = "exact"
    duration: float = 10.0
    physics_dt: float = 0.001
    control_dt: float = robot.CONTROL_PERIOD_S
    solver: Solver = "rk4"
    method: str = "RK45"
    rtol: float = 1e-8
    atol: float = 1e-10
    x0: Any = None
    controller: Any = "stock"
    controller_options: dict[str, Any] = field(default_factory=dict)
    estimator: Estimator = "complementary"
    estimator_options: dict[str, Any] = field(default_factory=dict)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    actuators: ActuatorConfig = field(default_factory=ActuatorConfig)
    start: StartMode = "immediate"
    program_constants: ProgramConstants = field(default_factory=ProgramConstants)
    delay: float = 0.0
    jitter: float = 0.0
    seed: int = 0
    robot_ids: Any = None
    speed: Profile = field(default_factory=Profile)
    yaw_rate: Profile = field(default_factory=Profile)
    pushes: Sequence[Push] = ()
    payloads: Sequence[Payload] = ()
    multipliers: Mapping[str, Any] = field(default_factory=dict)
    command_timeout: float | None = robot.COMMAND_TIMEOUT_S
    fall_angle: float = math.pi / 2
    backend: Backend = "auto"
    name: str = "custom"
    fast: bool | Literal["auto"] = "auto"
    record: Record = field(default_factory=Record)
    max_memory: float | None = limits.DEFAULT_MAX_MEMORY

    def __post_init__(self) -> None:
        # Refuse a bad field where it is set (the key named), not when a Simulation is built.
        for key, options in _CHOICES.items():
            check.choice(getattr(self, key), key, options)
        # A whole run's cap (3600 s) is simulate()'s (limits.check_run): the step-wise
        # Simulation of the twin runs without an end.
        check.number(self.duration, "duration", low=0.0, low_open=True, unit="s")
        check.number(self.physics_dt, "physics_dt", low=limits.MIN_PHYSICS_DT_S, high=0.1,
                     unit="s")  # fmt: skip
        check.number(self.control_dt, "control_dt", low=0.0, low_open=True, high=1.0, unit="s")
        for key in ("delay", "jitter"):
            check.number(getattr(self, key), key, low=0.0, unit="s")
        for key in ("rtol", "atol"):
            check.number(getattr(self, key), key, low=0.0, low_open=True)
        check.number(self.fall_angle, "fall_angle", low=0.0, low_open=True, unit="rad")
        if self.command_timeout is not None:
            check.number(self.command_timeout, "command_timeout", low=0.0, low_open=True,
                         unit="s")  # fmt: skip
        if self.n is not None:
            check.integer(self.n, "n", low=1)
        check.integer(self.seed, "seed", low=0)
        check.string(self.name, "name")
        if self.fast not in ("auto", True, False):
            check.fail("fast", _t("fast = {fast!r} must be 'auto', True or False", fast=self.fast))
        if isinstance(self.record, Mapping):
            object.__setattr__(self, "record", Record(**self.record))
        if not isinstance(self.record, Record):
            check.fail("record", _t("record = {record!r} must be a Record", record=self.record))
        if self.max_memory is not None:
            check.number(self.max_memory, "max_memory", low=0.0, low_open=True, unit="bytes")
        for key, cls in (("pushes", Push), ("payloads", Payload)):
            items = getattr(self, key)
            if isinstance(items, str | bytes) or not isinstance(items, Sequence):
                check.fail(key, _t(
                    "{key} must be a sequence of {cls}, got {items_type}",
                    key=key,
                    cls=cls.__name__,
                    items_type=type(items).__name__
                ))  # fmt: skip
            bad = next((x for x in items if not isinstance(x, cls)), None)
            if bad is not None:
                check.fail(key, _t(
                    "{key} must hold {cls} objects, got {bad_type}",
                    key=key,
                    cls=cls.__name__,
                    bad_type=type(bad).__name__
                ))  # fmt: skip
        kinds: tuple[tuple[str, type], ...] = (
            ("sensors", SensorConfig), ("actuators", ActuatorConfig),
            ("program_constants", ProgramConstants),
        )  # fmt: skip
        for key, kind in kinds:
            if not isinstance(getattr(self, key), kind):
                check.fail(key, _t(
                    "{key} must be a {kind}, got {self_type}",
                    key=key,
                    kind=kind.__name__,
                    self_type=type(getattr(self, key)).__name__
                ))  # fmt: skip
        for key in ("speed", "yaw_rate"):  # a Profile, or any callable of t (Python engine)
            if not (isinstance(getattr(self, key), Profile) or callable(getattr(self, key))):
                check.fail(key, _t(
                    "{key} must be a Profile or a function of t, got {self_type}",
                    key=key,
                    self_type=type(getattr(self, key)).__name__
                ))  # fmt: skip
        if not isinstance(self.multipliers, Mapping):
            check.fail("multipliers", _t(
                "multipliers must be a mapping of name to number, got {multipliers_type}",
                multipliers_type=type(self.multipliers).__name__
            ))  # fmt: skip
        for key in ("controller_options", "estimator_options"):
            if not isinstance(getattr(self, key), Mapping):
                check.fail(key, _t(
                    "{key} must be a mapping, got {self_type}",
                    key=key,
                    self_type=type(getattr(self, key)).__name__
                ))  # fmt: skip
        _check_params_x0_controller(self)
        _timing(self)
        limits.check_counts(self)

    def with_overrides(self, **changes: Any) -> SimConfig:
        """A copy with some fields changed.

        Parameters
        ----------
        **changes : Any
            Fields and their new values.

        Raises
        ------
        GeerosInputError
            An unknown field name, or a value its check refuses.
        """
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            known = ", ".join(f.name for f in fields(self))
            check.fail(
                unknown[0],
                _t(
                    "unknown SimConfig field(s) {unknown}; known: {known}",
                    unknown=", ".join(unknown),
                    known=known,
                ),
            )
        return replace(self, **changes)

    def robot_count(self) -> int:
        """The batch size implied by ``n``, ``params`` and ``x0``."""
        counts = set()
        if self.n is not None:
            counts.add(int(self.n))
        if not isinstance(self.params, ParameterSet):
            counts.add(len(self.params))
        if self.x0 is not None and np.ndim(self.x0) == 2:
            counts.add(int(np.shape(self.x0)[0]))
        if len(counts) > 1:
            raise GeerosInputError(
                _t(
                    "inconsistent batch sizes from n, params and x0: {counts}",
                    counts=sorted(counts),
                )
            )
        n = counts.pop() if counts else 1
        if n < 1:
            raise GeerosInputError(_t("the batch needs at least one robot, got n = {n}", n=n))
        return n


def _address(fn: Any) -> int:
    """Address of a C function of the kernel library (to call it with raw pointers)."""
    addr = ctypes.cast(fn, ctypes.c_void_p).value
    if addr is None:
        raise OSError("null C function pointer")
    return int(addr)


class _TickKernels:
    """Derivative and IMU at the tick, and the RK4 between ticks: C kernels for the whole
    batch in one call each (bit-identical per robot whatever the batch size), else NumPy."""

    def __init__(self, model: GeerosModel, n: int) -> None:
        self.model = model
        self.n = n
        self.nx = model.n_x
        lib = ckernels.load() if model.backend == "c" else None
        self.use_c = lib is not None
        self._rk4: Any = None
        if lib is not None:
            vp, lg, db = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
            tick_proto = ctypes.CFUNCTYPE(None, lg, vp, vp, vp, vp, vp, vp, vp)
            self._tick = tick_proto(_address(getattr(lib, f"geeros_{model.kernel}_tick")))
            self.x = np.zeros((n, self.nx))
            self.u = np.zeros((n, 2))
            self.w = np.zeros((n, 3))
            self.p = np.zeros((n, len(PARAMETER_NAMES)))
            self.h = np.zeros(n)
            self.dx = np.zeros((n, self.nx))
            self.out = np.zeros((n, 5))
            self._ptr = {
                k: getattr(self, k).ctypes.data for k in ("x", "u", "w", "p", "h", "dx", "out")
            }
            proto = ctypes.CFUNCTYPE(None, lg, lg, db, vp, vp, lg, vp, lg, vp, lg)
            self._rk4 = proto(_address(getattr(lib, f"geeros_{model.kernel}_rk4")))

    def rk4(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None, p: np.ndarray, h: float,
            nsteps: int) -> np.ndarray:  # fmt: skip
        """RK4 with ``u``, ``w`` held: the C kernel of :meth:`GeerosModel.step` called
        directly (no per-call argument conversions); arrays ``(N, .)``."""
        if self._rk4 is None:
            return GeerosModel(p, self.model.variant, "numpy", self.model.equations).step(
                x, u, h, nsteps, w
            )
        xb = np.array(x, dtype=np.float64, order="C")
        ub = np.ascontiguousarray(u, dtype=np.float64)
        wb = _ZERO_W if w is None else np.ascontiguousarray(w, dtype=np.float64)
        pb = np.ascontiguousarray(p, dtype=np.float64)
        self._rk4(xb.shape[0], int(nsteps), float(h), xb.ctypes.data, ub.ctypes.data, 2,
                  wb.ctypes.data, 0 if wb.shape[0] == 1 else 3, pb.ctypes.data,
                  len(PARAMETER_NAMES))  # fmt: skip
        return xb

    def derivative_and_imu(self, x: np.ndarray, u: np.ndarray, w: np.ndarray, p: np.ndarray,
                           h: np.ndarray, need_imu: bool) -> np.ndarray | None:  # fmt: skip
        """IMU outputs ``(N, 5)`` at the tick (``None`` if not needed)."""
        if not need_imu:
            return None
        if not self.use_c:
            dx = rhs_kernel(self.model.equations, self.model.variant)(x, u, w, p)
            return self.model.imu(x, dx, h)
        self.x[...] = x
        self.u[...] = u
        self.w[...] = w
        self.p[...] = p
        self.h[...] = h
        P = self._ptr
        self._tick(self.n, P["x"], P["u"], P["w"], P["p"], P["h"], P["dx"], P["out"])
        return self.out.copy()


def _check_params_x0_controller(c: SimConfig) -> None:
    """The types and shapes of ``params``, ``x0`` and ``controller`` (named when wrong)."""
    p = c.params
    if not isinstance(p, ParameterSet):
        if isinstance(p, str | bytes) or not isinstance(p, Sequence) or len(p) == 0:
            check.fail("params", _t(
                "params must be a ParameterSet or a non-empty sequence of them, got {p_type}",
                p_type=type(p).__name__
            ))  # fmt: skip
        bad = next((q for q in p if not isinstance(q, ParameterSet)), None)
        if bad is not None:
            check.fail("params", _t(
                "params must hold ParameterSet objects, got {bad_type}",
                bad_type=type(bad).__name__
            ))  # fmt: skip
    if c.x0 is not None:
        n_x = 10 if c.variant == "inductance" else 8
        x0 = check.array(c.x0, "x0")
        if x0.ndim not in (1, 2) or x0.shape[-1] != n_x:
            check.fail("x0", _t(
                "x0 must have shape ({n_x},) or (N, {n_x}) for the {variant} variant, got {shape}",
                n_x=n_x,
                variant=c.variant,
                shape=x0.shape
            ))  # fmt: skip
    ctrl = c.controller
    if isinstance(ctrl, str):
        from geeros.control.controllers import CONTROLLERS

        check.choice(ctrl, "controller", CONTROLLERS)
    elif not all(callable(getattr(ctrl, m, None)) for m in ("reset", "step")):
        check.fail("controller", _t(
            "controller must be 'stock', 'lqr', 'place' or an object with reset(n) and "
            "step(meas, ref, dt), got {ctrl_type}",
            ctrl_type=type(ctrl).__name__
        ))  # fmt: skip


def _timing(c: SimConfig) -> tuple[int, int]:
    """Physics steps per control period and ticks of ``c``, refused when they do not fit."""
    nsub = round(c.control_dt / c.physics_dt)
    if nsub < 1 or abs(nsub * c.physics_dt - c.control_dt) > 1e-9 * c.control_dt:
        check.fail("control_dt", _t(
            "control_dt = {control_dt} must be a whole multiple of physics_dt = {physics_dt}",
            control_dt=c.control_dt,
            physics_dt=c.physics_dt
        ))  # fmt: skip
    if c.delay + c.jitter >= c.control_dt:
        check.fail("delay", _t(
            "delay + jitter = {value} s must be shorter than the control period {control_dt} s",
            value=c.delay + c.jitter,
            control_dt=c.control_dt
        ))  # fmt: skip
    return nsub, round(c.duration / c.control_dt)


#: Robot status names of the compiled loop's codes (0, 1, 2).
_STATUS = ("ok", "fell", "diverged")


class Simulation:
    """Step-wise closed loop of a batch (the real-time twin drives this one tick at a time).

    Parameters
    ----------
    config : SimConfig
        The run's configuration.
    compiled : bool, optional
        Step through the compiled per-tick driver (:class:`geeros.sim.fast.Stepper`, the
        same numbers bit for bit, ~15x less time per tick) or the Python step code (the
        reference implementation, ``False``). Default: compiled when
        :func:`geeros.sim.fast.supports` the configuration and ``config.fast`` is not
        ``False``; ``True`` refuses a configuration it does not support.

    Notes
    -----
    The compiled driver keeps the robots' state in C: :attr:`x`, :attr:`status` and
    :attr:`frozen` are copies updated after each call, and the Python program and
    sensors objects (``program``, ``sensors``) hold only the set-up (gains,
    multipliers, constants).

    :meth:`step` advances one control period and returns the tick's signals as a dict of
    ``(N,)`` arrays (names of :data:`geeros.sim.result.SIGNAL_UNITS`) plus ``t`` (float,
    s), ``running`` and ``fallen`` (bool arrays). Set-points come from the profiles of the
    configuration until :meth:`set_references` is called; from then on from the commands,
    which fall to zero ``command_timeout`` s after the last one, as on the robot.
    """

    def __init__(self, config: SimConfig, compiled: bool | None = None) -> None:
        self.config = config
        if compiled is None:
            compiled = config.fast is not False and bool(fastloop.supports(config))
        elif compiled:
            why = fastloop.supports(config)
            if not why:
                raise UnsupportedConfigError(
                    _t("the fast path cannot run this configuration: {reason}", reason=why.reason)
                )
        self.compiled = bool(compiled)
        self._stepper: Any = None
        self.nsub, self.n_ticks = _timing(config)
        self.n = config.robot_count()
        n = self.n
        params = config.params
        self.params_list: list[ParameterSet] = (
            [params] * n if isinstance(params, ParameterSet) else list(params)
        )
        self.p0 = np.ascontiguousarray(
            np.broadcast_to(params_array(params), (n, len(PARAMETER_NAMES)))
        )
        self.model = GeerosModel(self.p0.copy(), variant=config.variant,
                                 backend=config.backend,
                                 equations=config.equations)  # fmt: skip
        self.n_x = self.model.n_x
        x0 = np.zeros(self.n_x) if config.x0 is None else np.asarray(config.x0, float)
        if x0.shape[-1] != self.n_x or x0.ndim > 2:
            raise GeerosInputError(
                _t(
                    "x0 must have {n_x} states ({variant}), got shape {shape}",
                    n_x=self.n_x,
                    variant=config.variant,
                    shape=x0.shape,
                )
            )
        self.x0 = np.ascontiguousarray(np.broadcast_to(x0, (n, self.n_x)), dtype=float)
        self._kernels = _TickKernels(self.model, n)
        self.actuators = Actuators(config.actuators)
        self.state_names = tuple(s.name for s in states_of(config.variant))
        self.reset()

    # -- construction of the per-run objects ---------------------------------------------
    def _make_program(self) -> ControlProgram:
        c = self.config
        if isinstance(c.controller, str):
            from geeros.control.controllers import make_controller

            nominal = self.params_list[0]
            ctrl = make_controller(
                c.controller, nominal, control_dt=c.control_dt, **c.controller_options
            )
        else:
            if c.controller_options:
                raise GeerosInputError(
                    _t("controller_options apply only to a controller given by name")
                )
            ctrl = c.controller
        est = make_estimator(c.estimator, self.params_list, c.control_dt, **c.estimator_options)
        prog = ControlProgram(ctrl, est, self.n, start=c.start)
        if c.multipliers:
            prog.set_gain_multipliers(**c.multipliers)
        return prog

    def reset(self) -> None:
        """Back to ``t = 0``: initial state, fresh noise streams, program at power-on."""
        c = self.config
        n = self.n
        self.k = 0
        self.x = self.x0.copy()
        self.p = self.p0.copy()
        self.model.p = self.p
        self.noise = NoiseSource(c.seed, n, c.robot_ids)
        self.sensors = Sensors(c.sensors, self.p, n, c.control_dt, self.noise,
                               c.program_constants, c.physics_dt)  # fmt: skip
        if getattr(self, "program", None) is None or not isinstance(c.controller, str):
            self.program = self._make_program()
        else:
            self.program.reset()
            if c.multipliers:
                self.program.set_gain_multipliers(**c.multipliers)
        self.u = np.zeros((n, 2))
        self.status = np.array(["ok"] * n, dtype=object)
        self.frozen = np.zeros(n, bool)
        self.events: list[Event] = []
        self._pushes: list[Push] = list(c.pushes)
        self._payloads_pending: list[Payload] = sorted(c.payloads, key=lambda q: q.t)
        self._payloads_on: list[Payload] = []
        self._pushes_announced: set[int] = set()
        self._e_prev = np.zeros(n)
        self._commands: CommandTimeout | None = None
        self._sensed: dict[str, Any] | None = None
        if self.compiled:  # the robots' state in C, from this set-up
            self._stepper = fastloop.Stepper(self)
            self._n_events = 0
            self._codes: np.ndarray | None = None

    def _sync(self) -> None:
        """The compiled driver's robots into :attr:`x`, :attr:`status`, :attr:`frozen`
        and :attr:`events`."""
        st = self._stepper
        self.x = st.x.copy()
        self.frozen = st.state["frozen"].astype(bool)
        codes = st.state["status"]
        if self._codes is None or not np.array_equal(codes, self._codes):
            self._codes = codes.copy()
            self.status = np.array([_STATUS[s] for s in codes], dtype=object)
        self.events += st.events[self._n_events :]
        self._n_events = len(st.events)

    # -- commands (the twin's server uses these) ----------------------------------------
    @property
    def t(self) -> float:
        """Time of the next tick, s."""
        return self.k * self.config.control_dt

    @property
    def running(self) -> np.ndarray:
        """Whether each robot's control is on, ``(N,)`` bool."""
        if self._stepper is not None:
            return self._stepper.running
        return self.program.running.copy()

    @property
    def fallen(self) -> np.ndarray:
        """Whether each robot has fallen (program's stop or on the ground), ``(N,)`` bool."""
        if self._stepper is not None:
            return self._stepper.fallen
        return self.program.fallen | (self.status == "fell")

    def start(self) -> None:
        """Emulated lift of the stopped robots: one lying on the ground is put back upright
        at rest where it lies, and control starts at the next tick (integrators, estimate
        and received set-points reset, as Geeros.py does at each start).

        Raises
        ------
        GeerosInputError
            When every robot is already running (Geeros.py starts only from its waiting
            loop; a start while balancing is refused, not kept for later).
        """
        if self._stepper is not None:
            self._stepper.start()
            self._sync()
            return
        starting = self.program.start()
        lying = starting & self.frozen & (self.status == "fell")
        if lying.any():
            self.x[lying, IX.theta] = 0.0
            self.x[lying, IX.v_m :] = 0.0  # v_m, omega, xi (and the currents)
            self.frozen[lying] = False
            self.sensors.hold_still(lying, self.x)  # held upright a moment by the hand

    def place(self, mask: Any, x: Any) -> None:
        """Put some robots down by hand in a new state and restart their program.

        The robots of ``mask`` get the state ``x``, are held still there a moment (their
        sensors settle on the pose, as at :meth:`start`), lose a ``"fell"`` or
        ``"diverged"`` status and start at once with the estimate the program would read of
        the pose; the others go on untouched. The noise streams go on (this is not a
        power-on). The batched reinforcement-learning environment
        (:class:`geeros.gym.GeerosVectorEnv`) resets its episodes this way.

        Parameters
        ----------
        mask : array_like of bool, shape (N,)
            Which robots.
        x : array_like, shape (n_x,) or (N, n_x)
            Their new states (only the rows of ``mask`` are used).

        Raises
        ------
        GeerosInputError
            ``mask`` or ``x`` of the wrong shape, or ``x`` not finite.
        """
        if self._sensed is not None:
            raise GeerosInputError(
                _t(
                    "place() between sense() and step() is refused: the tick is already "
                    "measured; call it after step()"
                )
            )  # fmt: skip
        m = np.asarray(mask, dtype=bool)
        if m.shape != (self.n,):
            raise GeerosInputError(
                _t("mask must have shape ({n},), got {shape}", n=self.n, shape=m.shape)
            )  # fmt: skip
        xs = np.asarray(x, dtype=float)
        if xs.shape not in ((self.n_x,), (self.n, self.n_x)):
            raise GeerosInputError(
                _t(
                    "x must have shape ({n_x},) or ({n}, {n_x}), got {shape}",
                    n_x=self.n_x,
                    n=self.n,
                    shape=xs.shape
                )
            )  # fmt: skip
        xs = np.broadcast_to(xs, (self.n, self.n_x))
        if not np.isfinite(xs[m]).all():
            raise GeerosInputError(_t("x must be finite"))
        if not m.any():
            return
        if self._stepper is not None:
            self._stepper.place(m, xs)
            self._sync()
            self.events += [Event(self.t, int(i), "start", "placed by hand")
                            for i in np.flatnonzero(m)]  # fmt: skip
            return
        self.x[m] = xs[m]
        # a new array: the last record's V_RD, V_RG are views of the old one
        self.u = np.where(m[:, None], 0.0, self.u)
        self.frozen[m] = False
        self.status[m] = "ok"
        self.sensors.hold_still(m, self.x)
        self.program.restart(m, self.sensors.static_thetames(self.x))
        self.events += [Event(self.t, int(i), "start", "placed by hand") for i in np.flatnonzero(m)]

    def set_references(self, vxref_mps: float, xiref_radps: float) -> None:
        """New set-points in model units (m/s; rad/s, > 0 turning left), received now.

        Parameters
        ----------
        vxref_mps : float
            Speed set-point, m/s.
        xiref_radps : float
            Yaw-rate set-point, rad/s (> 0 turning left).
        """
        for value in (vxref_mps, xiref_radps):
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise GeerosInputError(
                    _t("set-points must be finite numbers, got {value!r:.40}", value=value)
                )
        if not (math.isfinite(vxref_mps) and math.isfinite(xiref_radps)):
            raise GeerosInputError(_t("set-points must be finite numbers"))
        if self._commands is None:
            timeout = self.config.command_timeout
            self._commands = CommandTimeout(timeout if timeout is not None else math.inf)
        self._commands.command(self.t, float(vxref_mps), float(xiref_radps))

    def push(self, force_N: float, duration_s: float, height_m: float | None = None,
             direction: str = "forward", lateral_offset_m: float = 0.0) -> None:  # fmt: skip
        """Push every robot from the next tick on (see :class:`geeros.sim.disturbances.Push`).

        Parameters
        ----------
        force_N : float
            Force, N.
        duration_s : float
            How long it lasts, s.
        height_m : float, optional
            Height of its point of application above the axle, m (default the body height
            ``a``, the top of the robot).
        direction : {"forward", "back"}
            Along the heading or against it.
        lateral_offset_m : float
            Lateral offset of the point of application, m (> 0 left); gives a yaw torque.
        """
        push = Push(self.t, force_N, duration_s, height_m, direction, lateral_offset_m)
        self._pushes.append(push)
        if self._stepper is not None:
            self._stepper.push(push)

    def _drop_finished_pushes(self, t_end: float) -> None:
        # A push over by the end of this period never acts again: drop it, so that a
        # tick's cost depends on the pushes in progress, not on all those ever given
        # (30,000 pushes from a client had halved the twin's speed, issue 10).
        if not any(q.t + q.duration_s <= t_end for q in self._pushes):
            return
        keep = [j for j, q in enumerate(self._pushes) if q.t + q.duration_s > t_end]
        self._pushes_announced = {k for k, j in enumerate(keep) if j in self._pushes_announced}
        self._pushes = [self._pushes[j] for j in keep]

    def add_payload(self, mass_kg: float, height_m: float, offset_m: float = 0.0) -> None:
        """Put a payload on every robot at the next tick.

        Parameters
        ----------
        mass_kg : float
            Payload mass, kg.
        height_m : float
            Its height above the axle, m.
        offset_m : float
            Its forward offset from the body's axis, m (> 0 forward).
        """
        load = Payload(self.t, mass_kg, height_m, offset_m)
        self._payloads_pending.append(load)
        if self._stepper is not None:
            self._stepper.add_payload(load)

    def set_gain_multipliers(self, **values: Any) -> None:
        """The program's remote multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``.

        Parameters
        ----------
        **values : float
            New values of ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``.
        """
        self.program.set_gain_multipliers(**values)
        if self._stepper is not None:
            self._stepper.mult[...] = fastloop.gains_of(self.program.controller)[1]

    # -- one period ----------------------------------------------------------------------
    def _set_points(self, t: float) -> tuple[float, float]:
        """Speed and yaw-rate set-points at ``t``: the commands, else the profiles."""
        if self._commands is not None:
            v, xi = self._commands.references(t)
        else:
            v, xi = self.config.speed(t), self.config.yaw_rate(t)
        return float(v), float(xi)

    def _references(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        v, xi = self._set_points(t)
        return np.full(self.n, v), np.full(self.n, xi)

    def external_voltages(self, u: Any) -> np.ndarray:
        """``u`` checked and shaped ``(N, 2)``: a ``(2,)`` pair is given to every robot.

        Parameters
        ----------
        u : array_like
            Voltages ``[V_RD, V_RG]``, V, shape ``(N, 2)`` or ``(2,)``.

        Raises
        ------
        GeerosInputError
            ``u`` is not numeric, has another shape, or holds a NaN or an infinity.
        """
        try:
            arr = np.array(u, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeerosInputError(
                _t("u must be numbers (V_RD, V_RG in V): {exc}", exc=exc)
            ) from None  # fmt: skip
        if arr.shape == (2,):
            arr = np.broadcast_to(arr, (self.n, 2)).copy()
        if arr.shape != (self.n, 2):
            raise GeerosInputError(
                _t(
                    "u must have shape ({n}, 2) or (2,) (V_RD, V_RG per robot, V), got {shape}",
                    n=self.n,
                    shape=arr.shape
                )
            )  # fmt: skip
        bad = ~np.isfinite(arr)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            which = ("V_RD", "V_RG")[j]
            raise GeerosInputError(
                _t(
                    "u[{i}, {j}] ({which} of robot {i}) = {arr} is not a finite voltage",
                    i=i,
                    j=j,
                    which=which,
                    arr=arr[i, j]
                )
            )  # fmt: skip
        return arr

    def sense(self) -> dict[str, Any]:
        """The measurements of the coming tick, before choosing its commands.

        The sensors sample the plant at :attr:`t` and the program runs its start rule,
        estimator and fall test (the first half of :meth:`step`, which then uses this
        tick instead of sampling again): what a controller outside the program needs to
        choose ``u``. Calling it again before :meth:`step` returns the same tick.

        Returns
        -------
        dict
            ``t`` (s), the true states (names of :data:`geeros.model.numeric.STATES`),
            ``thetames`` (g), ``gyro`` (rad/s), ``omega_RD``, ``omega_RG`` (rad/s),
            ``vx_meas`` (m/s), ``xi_meas`` (rad/s), ``theta_est`` (rad), ``running``
            (bool), each ``(N,)``.

        Examples
        --------
        >>> sim = Simulation(SimConfig(x0=[0, 0, 0, 0, 0.1, 0, 0, 0]))
        >>> tick = sim.sense()
        >>> round(float(tick["theta"][0]), 3), float(tick["t"])
        (0.1, 0.0)
        >>> rec = sim.step(u=np.zeros(2)); float(sim.sense()["t"])
        0.01
        """
        if self._stepper is not None:
            if self._sensed is None:
                ctx = self._sense_tick()
                ctx["tick"] = self._stepper.sense(ctx["vxref"], ctx["xiref"], ctx["received"])
                self._sensed = ctx
            tick = self._sensed["tick"]
            ctx = self._sensed
            out_c: dict[str, Any] = {"t": ctx["t"]}
            for name in (*self.state_names, "thetames", "gyro", "omega_RD", "omega_RG",
                         "vx_meas", "xi_meas", "theta_est"):  # fmt: skip
                out_c[name] = tick[name].copy()
            out_c["running"] = tick["running"].astype(bool)
            return out_c
        ctx = self._sensed if self._sensed is not None else self._sense_tick()
        r, m = ctx["reading"], ctx["sensed"].meas
        out: dict[str, Any] = {"t": ctx["t"]}
        for j, name in enumerate(self.state_names):
            out[name] = ctx["x"][:, j].copy()
        out.update(thetames=r.thetames, gyro=r.gyro, omega_RD=r.omega_RD, omega_RG=r.omega_RG,
                   vx_meas=m.vx, xi_meas=m.xi, theta_est=np.array(m.theta_est, copy=True),
                   running=self.program.running.copy())  # fmt: skip
        return out

    def _sense_tick(self) -> dict[str, Any]:
        """Sensors and the program's first half at ``t``; kept in ``_sensed`` for step."""
        c = self.config
        T, n = c.control_dt, self.n
        t = self.t
        # Payloads put on at this tick change the parameters.
        while self._payloads_pending and self._payloads_pending[0].t <= t + 1e-12:
            load = self._payloads_pending.pop(0)
            self.p = load.apply(self.p)
            self.model.p = self.p
            self.sensors.set_params(self.p)
            self._payloads_on.append(load)
            self.events += [Event(t, i, "payload", f"{load.mass_kg} kg at {load.height_m} m")
                            for i in range(n)]  # fmt: skip
        for j, push in enumerate(self._pushes):
            if j not in self._pushes_announced and push.overlap(t, t + T) > 0:
                self._pushes_announced.add(j)
                self.events += [Event(t, i, "push", f"{push.direction} for {push.duration_s} s")
                                for i in range(n)]  # fmt: skip
        x = self.x
        if self._stepper is not None:  # the compiled driver measures the tick
            self._drop_finished_pushes(t + T)
            v, xi = self._set_points(t)
            return {"t": t, "vxref": v, "xiref": xi, "received": self._commands is not None}
        w = disturbance_forces(self._pushes, self._payloads_on, t, t + T, x[:, IX.theta], self.p)
        self._drop_finished_pushes(t + T)
        w_arr = np.zeros((n, 3)) if w is None else w
        sc = self.sensors.config
        need_imu = not sc.ideal and sc.accel_contamination and not self.sensors.imu_timed
        imu = self._kernels.derivative_and_imu(
            x, self.u, w_arr, self.p, self.sensors.h_imu, need_imu
        )
        if imu is None:
            zero = np.zeros(n)
            imu = np.column_stack([-self.sensors.g * np.sin(x[:, IX.theta]), zero, zero,
                                   x[:, IX.omega], zero])  # fmt: skip
        elif self.frozen.any():
            # A body lying at rest: gravity alone, f_fwd = -g sin(theta), no rotation.
            fz = self.frozen
            imu[fz, 0] = -self.sensors.g[fz] * np.sin(x[fz, IX.theta])
            imu[fz, 3] = 0.0
        static = self.sensors.static_thetames(x) if self.k == 0 else None
        r = self.sensors.measure(x, imu)
        # Timing: lateness e_k of this tick, measured period dt2
        if c.jitter > 0:
            e = c.jitter * self.noise.last_uniform()
            dt2: np.ndarray | float = T + e - self._e_prev
            self._e_prev = e
        else:
            e = None
            dt2 = T
        vxref, xiref = self._references(t)
        received = self._commands is not None
        sensed = self.program.sense(t, r.thetames, r.gyro, r.omega_RD, r.omega_RG, r.vx, r.xi,
                                    r.theta_m, r.psi, vxref, xiref, dt2, theta_static=static,
                                    received_refs=received)  # fmt: skip
        self._sensed = {"t": t, "x": x, "w": w, "e": e, "reading": r, "dt2": dt2,
                        "vxref": vxref, "xiref": xiref, "received": received,
                        "sensed": sensed}  # fmt: skip
        return self._sensed

    def step(self, u: Any = None) -> dict[str, Any]:
        """Advance one control period; returns the signals of the tick at the old ``t``.

        Parameters
        ----------
        u : array_like, shape (N, 2) or (2,), optional
            Voltage commands ``[V_RD, V_RG]`` (V) for this period, from outside the
            program (your controller, a policy): the program's control law is bypassed
            for this period and ``u`` goes through the actuators (the PWM's quantisation
            and saturation at the battery voltage, the 6 V clip if configured) to the
            plant. The start rule, estimator and fall test still run (``theta_est``,
            ``running`` as the robot reports them). ``None``: the program's law.

        Returns
        -------
        dict
            The tick's signals, ``(N,)`` arrays named as in
            :data:`geeros.sim.result.SIGNAL_UNITS`, plus ``t`` (s) and ``fallen``.

        Raises
        ------
        GeerosInputError
            ``u`` of the wrong shape, or not finite (nothing is advanced).

        Examples
        --------
        >>> sim = Simulation(SimConfig(duration=1.0))
        >>> rec = sim.step(u=[1.0, 1.0])
        >>> float(rec["V_RD_cmd"][0]), round(float(rec["V_RD"][0]), 3)
        (1.0, 0.999)
        """
        V_ext = None if u is None else self.external_voltages(u)
        ctx = self._sensed if self._sensed is not None else self._sense_tick()
        self._sensed = None
        if self._stepper is not None:
            return self._step_compiled(ctx, V_ext)
        n, t, x, w, e, r = self.n, ctx["t"], ctx["x"], ctx["w"], ctx["e"], ctx["reading"]
        dt2, vxref, xiref, received = ctx["dt2"], ctx["vxref"], ctx["xiref"], ctx["received"]
        out = self.program.control(ctx["sensed"], V_external=V_ext)
        if received and out.started.any() and self._commands is not None:
            # Geeros.py zeroes the received set-points (x1, x2) at each start.
            self._commands.vxref = self._commands.xiref = 0.0
        act = self.actuators.apply(out.V_cmd, t)
        self.program.note_applied(act.V_applied)
        if out.started.any():
            for i in np.flatnonzero(out.started):
                self.events.append(Event(t, int(i), "start", ""))
                if self.status[i] == "fell" and not self.frozen[i]:
                    self.status[i] = "ok"
        if out.fell.any():
            for i in np.flatnonzero(out.fell):
                self.events.append(Event(t, int(i), "fall", "|thetames| >= 1 g: control stopped"))
                self.status[i] = "fell"
        record: dict[str, Any] = {"t": t}
        for j, name in enumerate(self.state_names):
            record[name] = x[:, j].copy()
        record.update(thetames=r.thetames, gyro=r.gyro, omega_RD=r.omega_RD, omega_RG=r.omega_RG,
                      vx_meas=out.vx, xi_meas=out.xi, theta_est=np.array(out.theta_est, copy=True),
                      dt2=np.broadcast_to(dt2, (n,)).copy(),
                      V_RD_cmd=out.V_cmd[:, 0], V_RG_cmd=out.V_cmd[:, 1],
                      V_RD=act.V_applied[:, 0], V_RG=act.V_applied[:, 1],
                      pwm_RD=act.pwm[:, 0], pwm_RG=act.pwm[:, 1], V_batt=act.V_batt,
                      vxref=vxref, xiref=xiref,
                      running=self.program.running.astype(float),
                      fallen=self.fallen.copy())  # fmt: skip
        self._integrate(act.V_applied, w, e)
        self.k += 1
        return record

    def _step_compiled(self, ctx: dict[str, Any], V_ext: np.ndarray | None) -> dict[str, Any]:
        """The rest of the tick :meth:`_sense_tick` measured, through the compiled driver."""
        st = self._stepper
        out = st.step(1, ctx["vxref"], ctx["xiref"], u=None if V_ext is None else V_ext[None],
                      received=ctx["received"])  # fmt: skip
        if ctx["received"] and self._commands is not None and st.state["started"].any():
            # Geeros.py zeroes the received set-points (x1, x2) at each start.
            self._commands.vxref = self._commands.xiref = 0.0
        record: dict[str, Any] = {"t": ctx["t"]}
        record.update(st.tick_signals(out))
        record["fallen"] = st.state["fallen_tick"].astype(bool)
        self._sync()
        self.k += 1
        return record

    def _integrate(self, u_new: np.ndarray, w: np.ndarray | None, e: np.ndarray | None) -> None:
        c = self.config
        h, nsub = c.physics_dt, self.nsub
        x_old = self.x
        if c.delay == 0.0 and e is None:
            split = None
        else:
            lat = c.delay + (0.0 if e is None else e)
            split = np.clip(np.rint(np.broadcast_to(lat, (self.n,)) / h).astype(int), 0, nsub)
        if self.sensors.needs_substeps:
            x = self._integrate_substeps(x_old, u_new, w, split)
        elif c.solver == "adaptive":
            x = self._integrate_adaptive(x_old, u_new, w, split)
        elif split is None:
            x = self._kernels.rk4(x_old, u_new, w, self.p, h, nsub)
        else:
            x = x_old.copy()
            rk4 = self._kernels.rk4
            for s in np.unique(split):
                sel = split == s
                xs, ps, ws = x[sel], self.p[sel], None if w is None else w[sel]
                if s > 0:
                    xs = rk4(xs, self.u[sel], ws, ps, h, int(s))
                if s < nsub:
                    xs = rk4(xs, u_new[sel], ws, ps, h, int(nsub - s))
                x[sel] = xs
        self.u = u_new
        self._check(x_old, x)

    def _integrate_substeps(self, x_old: np.ndarray, u_new: np.ndarray, w: np.ndarray | None,
                            split: np.ndarray | None) -> np.ndarray:  # fmt: skip
        """The period one physics step at a time, the sensors seeing each step's end (the
        IMU's 1 kHz filter and 200 Hz registers, the A-Star's sampling instant)."""
        c = self.config
        h, nsub, n = c.physics_dt, self.nsub, self.n
        sens = self.sensors
        need_imu = sens.imu_timed and sens.config.accel_contamination
        w_arr = np.zeros((n, 3)) if w is None else w
        fz = self.frozen
        any_frozen = bool(fz.any())
        kern = self._kernels
        x = np.array(x_old, dtype=np.float64, order="C")
        # One RK4 step in place on the kernels' own buffers, then the IMU there, with raw
        # pointers: the cost of ten calls per period is the calls themselves.
        direct = kern._rk4 is not None and c.solver != "adaptive"
        if direct:
            ub_new = np.ascontiguousarray(u_new, dtype=np.float64)
            ub_old = np.ascontiguousarray(self.u, dtype=np.float64)
            kern.w[...] = w_arr
            kern.p[...] = self.p
            kern.h[...] = sens.h_imu
            kern.x[...] = x
            x = kern.x
            P = kern._ptr
            args = (P["w"], 3, P["p"], len(PARAMETER_NAMES))
        for j in range(1, nsub + 1):
            u = u_new if split is None else np.where((j <= split)[:, None], self.u, u_new)
            if c.solver == "adaptive":
                x = self._integrate_adaptive(x, u, w, None, t_span=h)
            elif direct:
                if split is None or (j <= split).all() or (j > split).all():
                    ub = ub_old if split is not None and j <= split[0] else ub_new
                else:
                    ub = np.ascontiguousarray(u, dtype=np.float64)
                kern._rk4(n, 1, h, x.ctypes.data, ub.ctypes.data, 2, *args)
            else:
                x = kern.rk4(x, u, w, self.p, h, 1)
            if any_frozen:
                x[fz] = x_old[fz]  # lying (or diverged) robots do not move
            imu: np.ndarray | None
            if direct and need_imu:
                kern.u[...] = ub
                kern._tick(n, P["x"], P["u"], P["w"], P["p"], P["h"], P["dx"], P["out"])
                imu = kern.out.copy()
            else:
                imu = kern.derivative_and_imu(x, u, w_arr, self.p, sens.h_imu, need_imu)
            if imu is not None and any_frozen:
                imu[fz, 0] = -sens.g[fz] * np.sin(x[fz, IX.theta])
                imu[fz, 3] = 0.0
            sens.substep(j, self.k * nsub + j, x, imu)
        return x.copy() if direct else x

    def _integrate_adaptive(self, x_old: np.ndarray, u_new: np.ndarray, w: np.ndarray | None,
                            split: np.ndarray | None,
                            t_span: float | None = None) -> np.ndarray:  # fmt: skip
        from scipy.integrate import solve_ivp

        c = self.config
        rhs = rhs_kernel(c.equations, c.variant)
        T = c.control_dt if t_span is None else t_span
        x = x_old.copy()
        for i in range(self.n):
            if self.frozen[i]:
                continue
            wi = np.zeros(3) if w is None else w[i]
            pi = self.p[i]
            t_split = 0.0 if split is None else float(split[i]) * c.physics_dt
            xi = x[i]
            for (t0, t1), ui in (((0.0, t_split), self.u[i]), ((t_split, T), u_new[i])):
                if t1 <= t0:
                    continue

                def f(_t: float, y: np.ndarray, ui: np.ndarray = ui, wi: np.ndarray = wi,
                      pi: np.ndarray = pi) -> np.ndarray:  # fmt: skip
                    return rhs(y, ui, wi, pi)

                sol = solve_ivp(f, (t0, t1), xi, method=c.method, rtol=c.rtol, atol=c.atol)
                xi = sol.y[:, -1] if sol.success else np.full_like(xi, np.nan)
            x[i] = xi
        return x

    def _check(self, x_old: np.ndarray, x: np.ndarray) -> None:
        """Freeze robots that diverged or lie on the ground; keep frozen ones frozen."""
        t_end = self.t + self.config.control_dt
        if self.frozen.any():
            x[self.frozen] = x_old[self.frozen]
        bad = ~np.isfinite(x).all(axis=1) & ~self.frozen
        ground = (np.abs(x[:, IX.theta]) >= self.config.fall_angle) & ~self.frozen
        if not (bad.any() or ground.any()):
            self.x = x
            return
        for i in np.flatnonzero(bad):
            x[i] = x_old[i]
            self.frozen[i] = True
            self.status[i] = "diverged"
            self.events.append(Event(t_end, int(i), "diverged", "non-finite state: frozen"))
        ground &= ~self.frozen
        for i in np.flatnonzero(ground):
            self.frozen[i] = True
            if self.status[i] != "fell":
                self.events.append(Event(t_end, int(i), "fall", "on the ground: frozen"))
            self.status[i] = "fell"
            # Lying at rest on the floor: the tilt at the ground, every rate zero.
            x[i, IX.theta] = math.copysign(self.config.fall_angle, x[i, IX.theta])
            x[i, IX.v_m :] = 0.0
        if ground.any():
            # Geeros.py's fall test runs only while it balances: a program already stopped
            # (by a reading >= 1 g during the fall) keeps the signe_ax of that reading.
            self.program.fall(ground & self.program.running, x[:, IX.theta])
            self.sensors.impact(ground, x[:, IX.theta])
        self.x = x


def result_meta(c: SimConfig) -> dict[str, Any]:
    """What a :class:`SimResult` records of its configuration (:func:`run_meta`).

    Parameters
    ----------
    c : SimConfig
        The run's configuration.
    """
    return run_meta(c)


def simulate(config: SimConfig | Any, n: int | None = None,
             progress: Callable[[float], None] | None = None,
             fast: bool | str | None = None) -> SimResult:  # fmt: skip
    """Run a whole closed-loop simulation.

    Parameters
    ----------
    config : SimConfig or Scenario
        The run (a :class:`geeros.sim.scenario.Scenario` is converted with ``to_config``).
    n : int, optional
        Batch size override (shared parameters and initial state).
    progress : callable, optional
        Called with the fraction done (0..1) about every 1 % of the run (the compiled
        path: of the robots, which it runs one after the other).
    fast : {"auto", True, False}, optional
        Overrides ``config.fast``: the compiled loop (:mod:`geeros.sim.fast`, the same
        results) or the Python step code.

    Returns
    -------
    SimResult
        Signals at the control rate, ``duration / control_dt + 1`` samples.

    Raises
    ------
    GeerosInputError
        Invalid configuration, or ``fast=True`` for one the compiled loop does not support.
    """
    if not isinstance(config, SimConfig):
        to_config = getattr(config, "to_config", None)
        if to_config is None:
            raise GeerosInputError(
                _t(
                    "simulate() needs a SimConfig or a Scenario, got {config_type}",
                    config_type=type(config).__name__,
                )
            )
        config = to_config()
    if n is not None:
        config = config.with_overrides(n=n)
    mode = config.fast if fast is None else fast
    if mode not in ("auto", True, False):
        raise GeerosInputError(_t("fast = {mode!r}: use 'auto', True or False", mode=mode))
    why = fastloop.supports(config) if mode is not False else None
    # duration and memory (of the engine that will run it), before anything is allocated
    limits.check_run(config, compiled=bool(why))
    if why is not None:
        if why:
            return fastloop.run(Simulation(config, compiled=False), progress=progress)
        if mode is True:
            raise GeerosInputError(_t("fast=True: {reason}", reason=why.reason))
    # the Python step code: the reference (fast=False), or what the compiled loop cannot run
    sim = Simulation(config, compiled=False)
    K = sim.n_ticks + 1
    first = sim.step()
    names = [k for k in first if k not in ("t", "fallen")]
    data = {k: np.empty((K, sim.n)) for k in names}
    for k in names:
        data[k][0] = first[k]
    every = max(K // 100, 1)
    for j in range(1, K):
        rec = sim.step()
        for k in names:
            data[k][j] = rec[k]
        if progress is not None and j % every == 0:
            progress(j / (K - 1))
    if progress is not None:
        progress(1.0)
    c = sim.config
    full = SimResult(
        t=np.arange(K) * c.control_dt,
        signals=data,
        units={k: SIGNAL_UNITS.get(k, "") for k in names},
        events=sorted(sim.events, key=lambda e: (e.t, e.robot)),
        status=np.array([str(s) for s in sim.status]),
        params=sim.params_list,
        meta=result_meta(c),
    )
    return _recorded(full, c.record)


def _recorded(full: SimResult, record: Record) -> SimResult:
    """``full`` reduced to what ``record`` keeps, its metrics computed before (streamed)."""
    kept = record.names(list(full.signals))
    columns = record.columns(full.n)
    every = int(record.every)
    samples = kept and columns.size
    return replace(
        full,
        t=full.t[::every] if samples else np.zeros(0),
        signals={k: full.signals[k][::every][:, columns] for k in kept} if samples else {},
        units={k: full.units[k] for k in kept} if samples else {},
        streamed=full.signal_metrics(),
        columns=None if record.robots is None else columns,
    )
