"""Experiments: what the twin predicts a log should show, for candidate parameters.

Each experiment pairs a :class:`~geeros.identify.logs.Log` with the simulated set-up that
produced it and returns, for a batch of candidate parameter sets, the signals the robot
would have sent at the log's rows:

* :class:`StandExperiment` (``"stand"``): wheels free, body held; CommandeEnTension2.py
  (the ``Consigne`` voltage routed to the wheels that move) or AsservissementVitesse2.py
  (its logged ``commandeDroit``/``commandeGauche``), through :mod:`geeros.sim.stand`: the
  program's 6 V clip, the PWM, the 100 ms speed window. The expected (unquantised) window
  speed is predicted: the encoder's count is then measurement noise of one count.
* :class:`BalanceExperiment` (``"balance"``, ``"yaw"``): Geeros.py balancing, replayed
  through the closed-loop engine (:func:`geeros.sim.engine.simulate`, compiled): the stock
  program with its gain multipliers, the logged set-points, every sensor effect but the
  random noise (quantisation, the speed window, the IMU filter and timing), the gyro bias
  and accelerometer offset as parameters. The log must start with the robot balancing
  still: the twin balances ``pre_roll`` s (4 s) at the first set-points before the first
  row, so that its integrators settle on the offsets as the robot's did.

Timing of the logs: set-points and voltages are only known at the rows (every 20 ms or
100 ms); a change between two rows is placed half-way (the nearest row's value at each
10 ms tick), an error of at most half a send period, except for CommandeEnTension2's
square waves, whose edges are recomputed from the generator (:func:`square_wave`). Each
row holds the values of the period at its (rounded) ``Temps`` or of the one before,
the same along a log: :func:`choose_lag` keeps the one that fits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from geeros.i18n import _t
from geeros.identify.logs import Log, LogError
from geeros.params import PARAMETER_NAMES, ParameterSet
from geeros.sim.stand import STAND_V_LIMIT, StandProgram, signal_generator, simulate_stand

#: Control period of every lab program, s.
DT = 0.01
#: The clocks' phases of the balancing replay (IMU register latch, A-Star lag, as fractions
#: of their periods), which a log does not tell: the A-Star counting mid-period (5 of 10
#: physics steps), the IMU latching at step 3 of 5. (The replays used these since the
#: first version, when they came from robot 0's draw of seed 0; with the Philox streams
#: that draw gives a lag of 9 steps, a replay 4 ms off the middle of what is unknown.)
REPLAY_CLOCK_PHASES = (0.7, 0.5)
#: Most set-point changes of a balancing log whose times are fitted.
MAX_CHANGES = 12
#: Shortest usable logs, s.
MIN_DURATION = {"stand": 1.0, "balance": 3.0}
#: Sensor parameters fitted besides the physical ones: unit and meaning.
SENSOR_PARAMETERS = {
    "gyro_bias": ("rad/s", "gyro zero-rate bias (tilt axis)", "biais du gyromètre (tangage)"),
    "accel_offset": (
        "g",
        "accelerometer zero-g offset (forward axis)",
        "décalage du zéro de l'accéléromètre (axe avant)",
    ),
}
#: Start of a stand log simulated but not compared, s (4 mechanical time constants).
STAND_SETTLE = 0.3
#: Motor and wheel parameters the stand sees.
STAND_PARAMETERS = ("K_t", "K_b", "R_m", "d", "J_W", "J_m", "n")
#: Gyro register step, rad/s (+-250 deg/s on 16 bits): the finest a gyro reading can be.
_GYRO_LSB = math.radians(250.0) / 32768.0


@dataclass
class Prediction:
    """Predicted signals of one candidate at the experiment's rows, by signal name."""

    signals: dict[str, np.ndarray]
    status: str = "ok"


def nearest_rows(t_rows: np.ndarray, t_ticks: np.ndarray) -> np.ndarray:
    """Index of the nearest row for each tick (a change between rows falls half-way)."""
    if t_rows.size == 1:
        return np.zeros(t_ticks.size, int)
    mid = 0.5 * (t_rows[1:] + t_rows[:-1])
    return np.searchsorted(mid, t_ticks, side="right")


def square_wave(t: np.ndarray, consigne: np.ndarray) -> tuple[float, float, float] | None:
    """``(offset, amplitude, frequency)`` of CommandeEnTension2's square generator if the
    logged ``Consigne`` is one, else ``None``.

    The generator runs on the clock of ``Temps`` (lab-programs.md, 3): high
    (``offset + amplitude``) while ``(t mod 1/f) < 1/(2f)``, so its edges fall at multiples
    of the half period, which the dashboard sets in steps of 0.01 Hz. The frequency is
    taken from the mean spacing of the edges seen between rows (rounded to 0.01 Hz) and
    accepted only if the square it defines gives every row's value but those next to an
    edge (two rows each side: ``Temps`` is rounded to 10 ms).
    """
    levels = np.unique(consigne)
    if levels.size != 2 or t.size < 20:
        return None
    edges = np.flatnonzero(np.diff(consigne) != 0)
    if edges.size < 2:
        return None
    t_edge = 0.5 * (t[edges] + t[edges + 1])
    half = float(t_edge[-1] - t_edge[0]) / (t_edge.size - 1)  # mean over the log
    if not half > 0:
        return None
    f = round(1.0 / (2.0 * half), 2)
    if f <= 0:
        return None
    high = np.mod(t, 1.0 / f) < 0.5 / f
    first = float(np.median(consigne[high])) if high.any() else float(levels[0])
    other = float(levels[1] if first == levels[0] else levels[0])
    gen = np.where(high, first, other)
    near_edge = np.zeros(t.size, bool)
    for shift in (-1, 0, 1, 2):  # rows written just before or after an edge (Temps rounded)
        near_edge[np.clip(edges + shift, 0, t.size - 1)] = True
    if np.any((gen != consigne) & ~near_edge):
        return None
    return other, first - other, f


def _too_short(log: Log, kind: str) -> None:
    need = MIN_DURATION[kind]
    if log.duration < need or log.t.size < 10:
        raise LogError(
            _t(
                "{path}: too short to identify anything: {size} rows over {duration:.2f} s (at "
                "least {need:g} s and 10 rows for a {kind} experiment)",
                path=log.path,
                size=log.t.size,
                duration=log.duration,
                need=need,
                kind=kind,
            )
        )


@dataclass
class StandExperiment:
    """A wheels-free log (CommandeEnTension2.py or AsservissementVitesse2.py).

    Parameters
    ----------
    log : Log
        The log (program ``"tension"`` or ``"vitesse"``).
    wheels : sequence of str, optional
        ``"omega_RD"``, ``"omega_RG"``: the wheels driven (default: those that move).
    """

    log: Log
    wheels: tuple[str, ...] = ()
    lag: int = 0
    kind: str = "stand"
    depends: frozenset[str] = frozenset(STAND_PARAMETERS)
    u: np.ndarray = field(init=False, repr=False)
    v_batt: np.ndarray = field(init=False, repr=False)
    ticks: np.ndarray = field(init=False, repr=False)
    rows_tick: np.ndarray = field(init=False, repr=False)
    program: StandProgram = field(init=False, repr=False)
    keep: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        log = self.log
        if log.program not in ("tension", "vitesse"):
            raise LogError(
                _t(
                    "{path}: a stand experiment needs a CommandeEnTension2 or "
                    "AsservissementVitesse2 log, not {program}",
                    path=log.path,
                    program=log.program,
                )
            )
        voltage = ("u_set",) if log.program == "tension" else ("V_RD_cmd", "V_RG_cmd")
        log.require(
            ("omega_RD", "omega_RG", "V_batt", *voltage),
            _t("a stand experiment"),
        )
        _too_short(log, "stand")
        self.program = StandProgram(quantise=False)
        res = self.program.resolution
        if not self.wheels:
            moving = tuple(
                w for w in ("omega_RD", "omega_RG") if np.max(np.abs(log.signal(w))) > 3 * res
            )
            if not moving:
                raise LogError(
                    _t(
                        "{path}: no wheel moves (|omegaDroit|, |omegaGauche| stay below "
                        "{value:.2f} rad/s): nothing to identify",
                        path=log.path,
                        value=3 * res,
                    )
                )
            self.wheels = moving
        t0 = float(log.t[0])
        n = round(log.duration / DT) + 1
        self.ticks = t0 + np.arange(n) * DT
        t_rows = log.t - self.lag * DT  # the tick each row's values come from
        near = nearest_rows(t_rows, self.ticks)
        if log.program == "tension":
            cons = log.signal("u_set")
            u_rows = [
                cons if w in self.wheels else np.zeros_like(cons) for w in ("omega_RD", "omega_RG")
            ]
            limit, column = STAND_V_LIMIT, "u_set"
        else:
            u_rows = [log.signal("V_RD_cmd"), log.signal("V_RG_cmd")]
            limit, column = STAND_V_LIMIT - 0.005, "V_RD_cmd"
        driven = [
            u for u, w in zip(u_rows, ("omega_RD", "omega_RG"), strict=True) if w in self.wheels
        ]
        if all(np.all(np.abs(u) >= limit) for u in driven):
            raise LogError(
                _t(
                    "{path}: column {column} is saturated throughout (|u| >= {STAND_V_LIMIT:g} "
                    "V, the program's clip): the response does not depend on the motor; use "
                    "smaller steps",
                    path=log.path,
                    column=log.column_of(column),
                    STAND_V_LIMIT=STAND_V_LIMIT,
                )
            )
        self.u = np.stack([u[near] for u in u_rows], axis=1)
        if log.program == "tension":
            square = square_wave(log.t, log.signal("u_set"))
            if square is not None:  # the generator's own edges, not half-way between rows
                gen = signal_generator(self.ticks, 0, *square)
                for j, w in enumerate(("omega_RD", "omega_RG")):
                    if w in self.wheels:
                        self.u[:, j] = gen
        self.v_batt = log.signal("V_batt")[near]
        self.rows_tick = np.clip(np.rint((t_rows - t0) / DT).astype(int), 0, n - 1)
        # The wheels' state before the first row is unknown (taken steady at the first
        # measured speed): the first STAND_SETTLE s are simulated, not compared.
        self.keep = log.t - t0 >= STAND_SETTLE

    @property
    def name(self) -> str:
        return self.log.path.name

    @property
    def signals(self) -> tuple[str, ...]:
        return self.wheels

    def resolution(self, name: str) -> float:
        """Measurement resolution of a signal (one encoder count, or the written step)."""
        return max(self.program.resolution, self.log.resolution.get(name, 0.0))

    @property
    def t(self) -> np.ndarray:
        """Times of the compared rows, s."""
        return self.log.t[self.keep]

    def measured(self) -> dict[str, np.ndarray]:
        return {w: self.log.signal(w)[self.keep] for w in self.wheels}

    def predict(
        self, params: Sequence[ParameterSet], sensors: Sequence[Mapping[str, float]]
    ) -> list[Prediction]:
        del sensors  # the stand reads no IMU
        w0 = (float(self.log.signal("omega_RD")[0]), float(self.log.signal("omega_RG")[0]))
        res = simulate_stand(params, self.u[:, 0], self.u[:, 1], self.v_batt, self.program, w0)
        out = []
        for i in range(len(params)):
            sig = {}
            for j, w in enumerate(("omega_RD", "omega_RG")):
                if w in self.wheels:
                    sig[w] = res.omega_meas[self.rows_tick[self.keep], i, j]
            out.append(Prediction(sig))
        return out


@dataclass
class BalanceExperiment:
    """A Geeros.py log of the robot balancing (MyViz export or the twin's recording).

    Parameters
    ----------
    log : Log
        The log (program ``"geeros"``).
    multipliers : dict
        The gain multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2`` in force (not in the
        log; 1 by default).
    v_batt : float
        Battery voltage, V (Geeros.py does not send it; 7.4 V).
    pre_roll : float
        Balancing at the first set-points before the first row, s.
    kind : {"balance", "yaw"}
        Which parameters it is meant for (the signals are the same).
    """

    log: Log
    multipliers: Mapping[str, float] = field(default_factory=dict)
    v_batt: float = 7.4
    pre_roll: float = 4.0
    kind: str = "balance"
    depends: frozenset[str] = frozenset((*PARAMETER_NAMES, *SENSOR_PARAMETERS))
    timing: tuple[float, ...] = field(init=False)
    changes: list[tuple[str, float, float, float, float]] = field(init=False, repr=False)
    _initial: dict[str, float] = field(init=False, repr=False)
    rows_tick: np.ndarray = field(init=False, repr=False)
    duration: float = field(init=False, repr=False)
    _signals: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        log = self.log
        if log.program != "geeros":
            raise LogError(
                _t(
                    "{path}: a balancing experiment needs a Geeros.py log, not {program} (no "
                    "simulated set-up for it yet)",
                    path=log.path,
                    program=log.program,
                )
            )
        need = ("vxref", "xiref", "thetames", "gyro", "omega_RD", "omega_RG")
        log.require(need, _t("a balancing experiment"))
        _too_short(log, "balance")
        fallen = np.flatnonzero(np.abs(log.signal("thetames")) >= 1.0)
        if fallen.size:
            i = int(fallen[0])
            raise LogError(
                _t(
                    "{path}: row {lines}, column {log}: the robot is down (|thetames| >= 1 g); "
                    "keep only rows where it balances",
                    path=log.path,
                    lines=log.lines[i],
                    log=log.column_of("thetames"),
                )
            )
        sigs = ["thetames", "gyro", "omega_RD", "omega_RG"]
        cmds = [c for c in ("V_RD_cmd", "V_RG_cmd") if log.has(c)]
        if cmds:
            if all(np.all(np.abs(log.signal(c)) >= 0.999 * self.v_batt) for c in cmds):
                raise LogError(
                    _t(
                        "{path}: column {cmds} is saturated throughout (|command| >= the "
                        "battery, {v_batt:g} V)",
                        path=log.path,
                        cmds=log.column_of(cmds[0]),
                        v_batt=self.v_batt,
                    )
                )
            sigs += cmds
        self._signals = tuple(sigs)
        # A row holds the period at its rounded Temps or the one before (see choose_lag);
        # at 100 ms rows the two fit alike, so the replay takes their mean.
        t_rows = log.t - float(log.t[0]) + self.pre_roll - 0.5 * DT
        self.duration = self.pre_roll + log.duration
        self.rows_tick = np.rint(t_rows / DT + 0.5).astype(int)
        # Set-point changes: each happened between the row before and the row that shows
        # it (one period more for the rows' lag); where is a nuisance the fit estimates
        # (``timing``: the fraction of that window, 0.5 = half-way). Beyond MAX_CHANGES
        # (a joypad moved all along) they stay half-way.
        t_val = log.t - float(log.t[0]) + self.pre_roll
        self.changes = []
        for sig in ("vxref", "xiref"):
            v = log.signal(sig)
            for r in np.flatnonzero(np.diff(v) != 0) + 1:
                self.changes.append((sig, float(t_val[r - 1] - DT), float(t_val[r]),
                                     float(v[r - 1]), float(v[r])))  # fmt: skip
        self.changes.sort(key=lambda c: c[1])
        self._initial = {s: float(log.signal(s)[0]) for s in ("vxref", "xiref")}
        self.timing = (0.5,) * len(self.changes) if len(self.changes) <= MAX_CHANGES else ()

    @property
    def name(self) -> str:
        return self.log.path.name

    @property
    def signals(self) -> tuple[str, ...]:
        return self._signals

    @property
    def t(self) -> np.ndarray:
        """Times of the compared rows, s."""
        return self.log.t

    def resolution(self, name: str) -> float:
        """Measurement resolution of a signal: the written step, or the sensor's own."""
        own = {
            "thetames": 0.001,
            "gyro": _GYRO_LSB,
            "omega_RD": StandProgram().resolution,
            "omega_RG": StandProgram().resolution,
            "V_RD_cmd": 0.01,
            "V_RG_cmd": 0.01,
        }
        return max(own[name], self.log.resolution.get(name, 0.0))

    def measured(self) -> dict[str, np.ndarray]:
        return {s: self.log.signal(s) for s in self.signals}

    def profiles(self, timing: Sequence[float] | None = None) -> tuple[Any, Any]:
        """Speed and yaw-rate set-point profiles with the changes at ``timing``.

        A change at ``tau`` inside a control period is replayed as the period's mean value
        (a one-period ramp ending at ``tau``): the program's set-points enter only its
        integrators (``0*vxref`` in the speed P term, ``Kpxi = 0``), so this is exact for
        them, and the response is continuous in ``tau``.
        """
        from geeros.sim.references import Profile

        frac = list(self.timing if timing is None else timing)
        out = []
        for sig in ("vxref", "xiref"):
            times, values = [0.0], [self._initial[sig]]
            for k, (name, lo, hi, old, new) in enumerate(self.changes):
                if name != sig:
                    continue
                tau = lo + (frac[k] if k < len(frac) else 0.5) * (hi - lo)
                start = max(tau - DT, times[-1])
                times += [start, max(tau, start)]
                values += [old, new]
            out.append(Profile(tuple(times), tuple(values)))
        return out[0], out[1]

    def predict(
        self,
        params: Sequence[ParameterSet],
        sensors: Sequence[Mapping[str, float]],
        timings: Sequence[Sequence[float]] | None = None,
    ) -> list[Prediction]:
        from geeros.sim.actuators import ActuatorConfig
        from geeros.sim.engine import SimConfig, simulate
        from geeros.sim.sensors import SensorConfig

        out: list[Prediction | None] = [None] * len(params)
        groups: dict[tuple[float, ...], list[int]] = {}
        for i, s in enumerate(sensors):
            tim = tuple(self.timing if timings is None else timings[i])
            key = (float(s.get("gyro_bias", 0.0)), float(s.get("accel_offset", 0.0)), *tim)
            groups.setdefault(key, []).append(i)
        for key, idx in groups.items():
            bias, offset = key[0], key[1]
            speed, yaw_rate = self.profiles(key[2:])
            sc = SensorConfig(
                accel_noise=False,
                gyro_noise=False,
                encoder_quantisation=False,
                quantisation=False,
                accel_rounding=False,
                gyro_bias_dps=math.degrees(bias),
                accel_offset_g=offset,
                clock_phases=REPLAY_CLOCK_PHASES,
            )
            cfg = SimConfig(
                params=[params[i] for i in idx],
                duration=self.duration,
                sensors=sc,
                actuators=ActuatorConfig(v_batt=self.v_batt, pwm=False),
                speed=speed,
                yaw_rate=yaw_rate,
                multipliers=dict(self.multipliers),
                robot_ids=np.zeros(len(idx), int),
                name=self.name,
            )
            res = simulate(cfg)
            k = np.clip(self.rows_tick, 1, res.t.size - 1)
            for j, i in enumerate(idx):
                sig = {s: 0.5 * (res.signals[s][k, j] + res.signals[s][k - 1, j])
                       for s in self.signals}  # fmt: skip
                out[i] = Prediction(sig, str(res.status[j]))
        return [p for p in out if p is not None]


def choose_lag(experiment: Any, params: ParameterSet, sensors: Mapping[str, float]) -> Any:
    """The experiment with the row timing that fits ``params`` best: lag 0 or 1 period.

    A row's ``Temps`` is its send time rounded to 10 ms, its values those of the last
    control period before it: the period at ``Temps`` or the one before, the same all
    along a log (the send timer keeps its phase). Both are tried, the better kept. Only the
    stand's 20 ms rows tell them apart; a balancing replay takes their mean.
    """
    import dataclasses

    if not hasattr(experiment, "lag"):
        return experiment
    best, best_cost = experiment, math.inf
    for lag in (0, 1):
        e = dataclasses.replace(experiment, lag=lag)
        pred = e.predict([params], [sensors])[0].signals
        meas = e.measured()
        cost = sum(float(np.sum(((pred[s] - meas[s]) / e.resolution(s)) ** 2)) for s in e.signals)
        if cost < best_cost:
            best, best_cost = e, cost
    return best


def make_experiment(log: Log, kind: str | None = None, **options: Any) -> Any:
    """The experiment a log supports: ``"stand"`` for the wheels-free programs, else
    ``"balance"`` (``"yaw"`` the same replay, meant for the yaw parameters).

    Raises
    ------
    LogError
        If the log's program has no simulated set-up for ``kind``.
    """
    if kind is None:
        kind = "stand" if log.program in ("tension", "vitesse") else "balance"
    if kind == "stand":
        return StandExperiment(log, **{k: v for k, v in options.items() if k == "wheels"})
    if kind in ("balance", "yaw"):
        allowed = {k: v for k, v in options.items() if k in ("multipliers", "v_batt", "pre_roll")}
        return BalanceExperiment(log, kind=kind, **allowed)
    raise LogError(_t("unknown experiment {kind!r}; use stand, balance or yaw", kind=kind))
