"""The real-time twin: one simulated robot paced by the wall clock.

A dedicated thread runs the control loop: one :meth:`TwinCore.step` (a 10 ms control
period of the engine, the plant at 1 kHz inside, in C) per period, on the absolute
deadlines of :mod:`geeros.server.scheduler` (missed deadlines, late starts and
resynchronisation are counted in :class:`TwinStats`). This module holds the twin's state
machine: live, paused, replaying, recording, and the commands that move between them.

Everything else talks to the loop through a thread-safe command queue, drained at the
start of each tick (:meth:`Twin.submit` returns a future), and listens to it through
:class:`TwinListener` callbacks made from the loop thread: a :class:`Frame` every
:data:`STATE_EVERY` ticks (50 Hz, the cockpit) and every :data:`ROBOT_EVERY` ticks (10 Hz,
the robot's protocol), and events. Listeners must return at once (the server hands the
frame to its event loop and formats there); network I/O never runs in the loop thread.

While the twin is paused the loop keeps its period and keeps publishing the frozen
frame; the simulated clock stops. Set-points fall back to zero after
:data:`~geeros.robot.COMMAND_TIMEOUT_S` of simulated time without a drive
command, as on the robot.

Recording (:mod:`geeros.server.recording`) writes the tick signals to CSV, time first,
complete or not at all. A reset, or a controller, preset or scenario switch, ends the
recording. Replay plays such a file back at its own pace; the live simulation is
frozen meanwhile and continues where it was when the replay ends.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import os
import queue
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot import COMMAND_TIMEOUT_S, CONTROL_PERIOD_S, MULTIPLIERS
from geeros.robot_programs import DEFAULT_PROGRAM, PROGRAMS
from geeros.server.programs.balance import BalanceProgram
from geeros.server.protocol import RobotCommand
from geeros.server.recording import Recorder, Recording, RecordingError, load_recording
from geeros.server.scheduler import (
    LATE_THRESHOLD_S,
    RESYNC_AFTER_S,
    TwinStats,
    fine_switch_interval,
    run_periodic,
)
from geeros.sim.references import CommandTimeout

log = logging.getLogger("geeros.server.twin")

#: Control period (s), the program's dt.
CONTROL_DT_S = CONTROL_PERIOD_S
#: Publish a frame for the cockpit every this many ticks of 10 ms (50 Hz) ...
STATE_EVERY = 2
#: ... and for the robot's protocol every this many (10 Hz, Geeros.py's 100 ms; each
#: program has its own period, :attr:`Twin.robot_every`).
ROBOT_EVERY = 10
#: The cockpit's frame period, s.
STATE_PERIOD_S = 0.02
GAIN_NAMES = MULTIPLIERS


__all__ = [
    "LATE_THRESHOLD_S",
    "RESYNC_AFTER_S",
    "Frame",
    "Recording",
    "RecordingError",
    "SimulationCore",
    "Twin",
    "TwinCore",
    "TwinError",
    "TwinListener",
    "TwinSettings",
    "TwinStats",
    "catalogue",
    "load_recording",
]


class TwinError(GeerosInputError):
    """A twin command that cannot be carried out (unknown controller, bad file, ...)."""


class TwinCore(Protocol):
    """What the twin needs from the simulation engine (``geeros.sim.engine.Simulation``)."""

    def reset(self) -> None:
        """Back to the initial state, standing still, control off."""
        ...

    def start(self) -> None:
        """Emulated lift: control starts, integrators and estimate reset."""
        ...

    def set_references(self, vxref_mps: float, xiref_radps: float) -> None:
        """Set-points in the model's convention (m/s, rad/s > 0 turning left)."""
        ...

    def push(
        self,
        force_N: float,
        duration_s: float,
        height_m: float | None = None,
        direction: str = "forward",
    ) -> None:
        """A horizontal force on the body, from now on for ``duration_s``."""
        ...

    def set_gain_multipliers(self, **gains: float) -> None:
        """The program's remote gain multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``."""
        ...

    def step(self) -> Mapping[str, Any]:
        """One control period; the tick's signals (names of ``SimResult``, ``t``, ``fallen``)."""
        ...

    def receive(self, message: Mapping[str, Any]) -> RobotCommand:
        """One decoded ``/ws`` message, read as the program reads it (see
        :mod:`geeros.server.programs`); what the twin applies itself comes back."""
        ...

    def ws_message(self, tick: Mapping[str, Any]) -> dict[str, str]:
        """The program's ``/ws`` message for the latest tick."""
        ...


@dataclass(frozen=True)
class TwinSettings:
    """What a core is built from: controller, parameter preset, scenario file, equations.

    ``None`` for the controller, the preset or the equations means the scenario's (else
    ``stock``, ``document``, ``exact``). ``program``: the robot's program
    (:data:`geeros.robot_programs.PROGRAMS`; controller and scenario apply to ``geeros``).
    ``params_file``: a parameter TOML (``geeros serve --params``, e.g. written by
    ``geeros identify``), used when ``preset`` is ``None``. A core may expose the
    resolved names as its own ``settings``.
    """

    controller: str | None = "stock"
    preset: str | None = "document"
    scenario: str | None = None
    equations: str | None = None
    params_file: str | None = None
    program: str = DEFAULT_PROGRAM


CoreFactory = Callable[[TwinSettings], TwinCore]


@dataclass(frozen=True)
class Frame:
    """What listeners receive: one tick's signals and the twin's status at that tick."""

    tick: Mapping[str, float]
    running: bool
    fallen: bool
    paused: bool
    replaying: bool
    recording: bool
    missed: int
    ticks: int
    gains: Mapping[str, float]
    controller: str
    preset: str
    program: str = DEFAULT_PROGRAM
    #: The program's ``/ws`` message at this tick (strings with its decimals).
    ws: Mapping[str, str] = field(default_factory=dict)
    #: The robot's track ``W`` and wheel radius ``R`` (m), of the running parameters.
    geometry: tuple[float, float] = (0.17, 0.045)


class TwinListener(Protocol):
    """Callbacks from the loop thread; each must return at once."""

    def on_frame(self, frame: Frame, robot: bool, state: bool) -> None:
        """A frame due for the robot's protocol (``robot``) and/or the cockpit (``state``)."""
        ...

    def on_event(self, name: str, t: float) -> None:
        """An event: ``start``, ``fall``, ``reset``, ``pause``, ``resume``, ``replay_end``."""
        ...


def _flag(value: object) -> bool:
    return bool(value) and not (isinstance(value, float) and math.isnan(value))


@dataclass
class _Command:
    kind: str
    args: dict[str, Any] = field(default_factory=dict)
    future: concurrent.futures.Future[dict[str, Any]] = field(
        default_factory=concurrent.futures.Future
    )


class Twin:
    """The simulated robot run in real time in its own thread.

    Parameters
    ----------
    factory : callable
        Builds a :class:`TwinCore` from :class:`TwinSettings` (a ``Simulation`` in
        production). Called in the caller's thread, never in the loop.
    settings : TwinSettings
        The initial controller, preset and scenario.
    record_dir : path
        Where recordings are written; replay reads only from there.
    dt : float
        Control period (s), when the core does not give its own ``control_dt``.
    late_threshold_s : float
        Start lateness beyond which a tick counts in ``stats.late_starts`` (s).
    """

    def __init__(
        self,
        factory: CoreFactory,
        settings: TwinSettings | None = None,
        *,
        record_dir: str | os.PathLike[str] = "recordings",
        dt: float = CONTROL_DT_S,
        late_threshold_s: float = LATE_THRESHOLD_S,
    ) -> None:
        self.factory = factory
        self.settings = settings or TwinSettings()
        self.record_dir = Path(record_dir)
        self.dt = dt
        self.late_threshold_s = late_threshold_s
        self.stats = TwinStats()
        self._core = factory(self.settings)
        self.settings = getattr(self._core, "settings", self.settings)
        # The real-time period is the core's control period (a scenario's control_dt).
        self.dt = float(getattr(self._core, "control_dt", dt))
        self._commands: queue.SimpleQueue[_Command] = queue.SimpleQueue()
        self._listeners: list[TwinListener] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._paused = False
        self._timeout = CommandTimeout(COMMAND_TIMEOUT_S)
        self._applied_refs = (0.0, 0.0)
        self._gains = dict.fromkeys(GAIN_NAMES, 1.0)
        self.servo_deg = 45.0
        self._recorder: Recorder | None = None
        self._replay: Recording | None = None
        self._replay_k = 0
        self._replay_clock = 0.0
        self._tick: Mapping[str, Any] = self._initial_tick()
        self._frame = self._make_frame()

    # ------------------------------------------------------------ public API

    @property
    def frame(self) -> Frame:
        """The latest frame (safe to read from any thread)."""
        return self._frame

    def add_listener(self, listener: TwinListener) -> None:
        """Receive frames and events (call before :meth:`start_loop`, or accept a race)."""
        self._listeners = [*self._listeners, listener]

    def remove_listener(self, listener: TwinListener) -> None:
        self._listeners = [x for x in self._listeners if x is not listener]

    def submit(self, kind: str, **args: Any) -> concurrent.futures.Future[dict[str, Any]]:
        """Queue a command for the next tick; the future gives the ack detail or raises.

        Kinds: ``start``, ``reset``, ``pause`` (``paused``), ``drive`` (``vxref_mps``,
        ``xiref_radps``, model convention), ``push`` (``force``, ``duration``,
        ``height``, ``direction``), ``gains`` (``Kp2`` ...), ``servo`` (``deg``),
        ``swap`` (``core``, ``settings``), ``record`` (``action``), ``replay``
        (``recording``).
        """
        cmd = _Command(kind, args)
        if self._thread is None or not self._thread.is_alive():
            # Not running (tests, or stopped): carry it out here, in the caller's thread.
            self._execute(cmd)
        else:
            self._commands.put(cmd)
        return cmd.future

    def start_loop(self) -> None:
        """Start the loop thread."""
        if self._thread is not None:
            raise RuntimeError("the twin's loop is already running")
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="geeros-twin", daemon=True)
        self._thread.start()

    def stop_loop(self, timeout: float = 5.0) -> None:
        """Stop the loop thread, finish a recording; idempotent."""
        thread = self._thread
        if thread is not None:
            self._stop.set()
            thread.join(timeout)
            self._thread = None
            log.info("twin loop stopped: %s", self.stats.summary())
        self._finish_recording()
        while True:  # fail what was still queued
            try:
                cmd = self._commands.get_nowait()
            except queue.Empty:
                break
            cmd.future.set_exception(TwinError("the twin has stopped"))

    @property
    def program(self) -> str:
        """The running program's name."""
        return self.settings.program

    @property
    def robot_every(self) -> int:
        """Ticks between two ``/ws`` messages: the program's send period."""
        return max(1, round(PROGRAMS[self.program].send_period_s / self.dt))

    @property
    def state_every(self) -> int:
        """Ticks between two cockpit frames (50 Hz)."""
        return max(1, round(STATE_PERIOD_S / self.dt))

    def run_ticks(self, n: int) -> None:
        """Run ``n`` ticks at once, without pacing (tests; the loop must not be running)."""
        if self._thread is not None:
            raise RuntimeError("run_ticks is for a twin whose loop is not running")
        for _ in range(n):
            self._tick_once(self.stats.ticks)  # tick index k = ticks run so far
            self.stats.ticks += 1

    # ------------------------------------------------------------ the loop

    def _run(self) -> None:
        with fine_switch_interval():
            run_periodic(self._tick_guarded, self.dt, self._stop, self.stats,
                         self.late_threshold_s)  # fmt: skip

    def _tick_guarded(self, k: int) -> None:
        try:
            self._tick_once(k)
        except Exception:
            # A bug in a core must not kill the server silently: log it, freeze.
            log.exception("twin tick failed; the twin pauses")
            self._paused = True

    def _tick_once(self, k: int) -> None:
        while True:
            try:
                cmd = self._commands.get_nowait()
            except queue.Empty:
                break
            self._execute(cmd)
        if self._replay is not None:
            if not self._paused:
                self._advance_replay()
        elif not self._paused:
            self._advance_live()
        robot, state = k % self.robot_every == 0, k % self.state_every == 0
        if robot or state:
            self._frame = self._make_frame()
            for listener in self._listeners:
                listener.on_frame(self._frame, robot, state)

    def _advance_live(self) -> None:
        # The program's 2 s command timeout: set-points back to zero.
        self._apply_references()
        before = self._tick
        tick = self._core.step()
        self._tick = tick
        if _flag(tick.get("running")) and not _flag(before.get("running")):
            self._emit("start", tick)
        if _flag(tick.get("fallen")) and not _flag(before.get("fallen")):
            self._emit("fall", tick)
        if self._recorder is not None:
            self._recorder.write(tick)

    def _advance_replay(self) -> None:
        rec = self._replay
        if rec is None:  # called only while replaying
            return
        self._replay_clock += self.dt
        times = rec.rows[:, 0]
        # Tolerance of a microsecond: recorded times are printed with 9 significant digits.
        k = int(np.searchsorted(times, self._replay_clock + 1e-6, side="right")) - 1
        self._replay_k = max(k, 0)
        self._tick = rec.tick(self._replay_k)
        if self._replay_k >= len(rec.rows) - 1:
            self._replay = None
            self._tick = self._live_tick
            self._emit("replay_end", self._tick)

    # ------------------------------------------------------------ commands

    def _execute(self, cmd: _Command) -> None:
        # The handler is looked up apart from its call: an AttributeError raised inside a
        # handler is a bug to report as such, never an "unknown command".
        handler = getattr(self, f"_do_{cmd.kind}", None)
        if handler is None:
            cmd.future.set_exception(TwinError(f"unknown twin command {cmd.kind!r}"))
            return
        try:
            detail = handler(**cmd.args)
        except (GeerosInputError, TypeError, ValueError) as exc:
            cmd.future.set_exception(exc)
        except Exception as exc:
            log.exception("twin command %r failed", cmd.kind)
            cmd.future.set_exception(exc)
        else:
            cmd.future.set_result(detail or {})

    def _do_start(self) -> None:
        self._leave_replay()
        self._core.start()  # refused (GeerosInputError) while the control runs
        # Geeros.py zeroes the received set-points at each start; the next command (MyViz
        # resends every 100 ms) sets them again.
        self._timeout.vxref = self._timeout.xiref = 0.0
        self._apply_references()

    def _do_reset(self) -> None:
        self._leave_replay()
        self._finish_recording()
        self._core.reset()
        self._clear_references()
        self._core.set_gain_multipliers(**self._gains)
        self._tick = self._initial_tick()
        self._emit("reset", self._tick)

    def _do_pause(self, paused: bool) -> None:
        if paused != self._paused:
            self._paused = paused
            self._emit("pause" if paused else "resume", self._tick)

    def _do_drive(self, vxref_mps: float | None = None, xiref_radps: float | None = None) -> None:
        # The robot's protocol may set one set-point and keep the other; any valid
        # command, even one setting neither, restarts the 2 s timeout (as on the robot).
        self._timeout.command(self._live_t, vxref_mps, xiref_radps)
        self._apply_references()

    def _do_ws(self, message: Mapping[str, Any], zero_setpoints: bool = False) -> dict[str, Any]:
        # One /ws message (or the cockpit's program keys). Any valid JSON object restarts
        # the 2 s timeout before its keys are read, as the programs do.
        t = self._live_t
        self._timeout.command(t)
        cmd = self._core.receive(message)
        vx, xi = cmd.vxref_mps, cmd.xiref_radps
        if zero_setpoints:
            # Geeros.py's on_message(): "if not socketOK: x1 = 0; x2 = 0".
            vx, xi = (None if vx is None else 0.0), (None if xi is None else 0.0)
        if vx is not None or xi is not None:
            self._timeout.command(t, vx, xi)
            self._apply_references()
        if cmd.gains:
            self._do_gains(**cmd.gains)
        if cmd.servo_deg is not None:
            self.servo_deg = float(cmd.servo_deg)
        return {}

    def _apply_references(self) -> None:
        refs = self._timeout.references(self._live_t)
        if refs != self._applied_refs:
            self._core.set_references(*refs)
            self._applied_refs = refs

    def _clear_references(self) -> None:
        # The core's reset has cleared its set-points (a scenario's profile applies again
        # until the next command).
        self._timeout = CommandTimeout(COMMAND_TIMEOUT_S)
        self._applied_refs = (0.0, 0.0)

    def _do_push(
        self, force: float, duration: float, direction: str, height: float | None = None
    ) -> None:
        self._core.push(force, duration, height_m=height, direction=direction)

    def _do_gains(self, **gains: float) -> dict[str, Any]:
        unknown = set(gains) - set(GAIN_NAMES)
        if unknown:
            raise TwinError(
                _t("unknown gain multiplier(s) {unknown}", unknown=", ".join(sorted(unknown)))
            )
        self._gains.update({k: float(v) for k, v in gains.items()})
        self._core.set_gain_multipliers(**self._gains)
        return {"gains": dict(self._gains)}

    def _do_servo(self, deg: float) -> None:
        self.servo_deg = float(deg)

    def _do_swap(self, core: TwinCore, settings: TwinSettings) -> dict[str, Any]:
        dt = float(getattr(core, "control_dt", self.dt))
        if self._thread is not None and abs(dt - self.dt) > 1e-12:
            raise TwinError(
                _t(
                    "the new set-up's control period {dt} s differs from the running loop's "
                    "{dt2} s; restart geeros serve with it",
                    dt=dt,
                    dt2=self.dt
                )
            )  # fmt: skip
        self.dt = dt
        self._leave_replay()
        self._finish_recording()
        self._core = core
        self.settings = getattr(core, "settings", settings)
        self._clear_references()
        core.set_gain_multipliers(**self._gains)
        self._tick = self._initial_tick()
        self._frame = self._make_frame()  # the new program and geometry, for the next hello
        self._emit("reset", self._tick)
        s = self.settings
        return {"controller": s.controller, "preset": s.preset, "scenario": s.scenario,
                "program": s.program}  # fmt: skip

    def _do_record(self, action: str) -> dict[str, Any]:
        if action == "start":
            if self._recorder is not None:
                return {"path": str(self._recorder.path), "recording": True}
            self._recorder = Recorder(self.record_dir, self._live_tick)
            return {"path": str(self._recorder.path), "recording": True}
        if action == "stop":
            if self._recorder is None:
                raise TwinError(_t("no recording in progress"))
            rows = self._recorder.rows
            path = self._finish_recording()
            return {"path": str(path), "rows": rows, "recording": False}
        raise TwinError(
            _t("record action must be 'start' or 'stop', got {action!r}", action=action)
        )

    def _do_replay(self, recording: Recording) -> dict[str, Any]:
        self._leave_replay()
        self._live_saved = self._tick
        self._replay = recording
        self._replay_k = 0
        self._replay_clock = float(recording.rows[0, 0])
        self._tick = recording.tick(0)
        return {"path": str(recording.path), "rows": len(recording.rows),
                "duration": float(recording.rows[-1, 0] - recording.rows[0, 0])}  # fmt: skip

    # ------------------------------------------------------------ helpers

    @property
    def _live_tick(self) -> Mapping[str, Any]:
        return self._live_saved if self._replay is not None else self._tick

    @property
    def _live_t(self) -> float:
        return float(self._live_tick.get("t", 0.0))

    def _leave_replay(self) -> None:
        if self._replay is not None:
            self._replay = None
            self._tick = self._live_saved

    def _finish_recording(self) -> Path | None:
        recorder, self._recorder = self._recorder, None
        if recorder is None:
            return None
        path = recorder.close()
        log.info("recording saved: %s (%d rows)", path, recorder.rows)
        return path

    def _initial_tick(self) -> Mapping[str, Any]:
        # The engine's state before its first step; a core may offer it as `initial_tick`.
        initial = getattr(self._core, "initial_tick", None)
        tick = initial() if callable(initial) else {"t": 0.0}
        self._live_saved = tick
        return tick

    def _emit(self, name: str, tick: Mapping[str, Any]) -> None:
        t = float(tick.get("t", 0.0))
        log.info("event %s at t = %.2f s", name, t)
        for listener in self._listeners:
            listener.on_event(name, t)

    def _make_frame(self) -> Frame:
        tick = self._tick
        # The program's /ws message (during a replay, Geeros.py's shows the replayed tick).
        ws_message = getattr(self._core, "ws_message", None)
        ws = ws_message(tick) if ws_message is not None else {}
        return Frame(
            tick=tick,
            running=_flag(tick.get("running")),
            fallen=_flag(tick.get("fallen")),
            paused=self._paused,
            replaying=self._replay is not None,
            recording=self._recorder is not None,
            missed=self.stats.missed,
            ticks=self.stats.ticks,
            gains=dict(self._gains),
            controller=self.settings.controller or "stock",
            preset=self.settings.preset
            or (Path(self.settings.params_file).name if self.settings.params_file else "document"),
            program=self.program,
            ws=ws,
            geometry=getattr(self._core, "geometry", (0.17, 0.045)),
        )

    def with_settings(self, **changes: Any) -> TwinSettings:
        """The current settings with some fields changed."""
        return replace(self.settings, **changes)


# ---------------------------------------------------------------- the engine behind it


def _scalar(value: Any) -> Any:
    # The engine returns (N,) arrays for a batch; the twin runs one robot.
    if isinstance(value, np.ndarray):
        item = value.reshape(-1)[0] if value.size else 0.0
        return bool(item) if value.dtype == bool else float(item)
    return value


class SimulationCore(BalanceProgram):
    """The engine's :class:`~geeros.sim.engine.Simulation` (one robot) as a :class:`TwinCore`.

    The configuration is the scenario's (or the engine's default), with the controller
    and parameter preset of ``settings`` when given, no end time, and the engine's own
    command timeout off: the twin applies the program's 2 s timeout itself, counting from
    each received command (the engine would count from each change of set-point).
    Without a scenario, control waits for the twin's ``start`` (the emulated lift); a
    scenario keeps its own start mode, set-point profiles and disturbances (its timeline
    runs in simulated time), until a command overrides its set-points.

    Raises
    ------
    GeerosInputError
        Unknown controller or preset, or a bad scenario file.
    """

    def __init__(self, settings: TwinSettings) -> None:
        from geeros.params import preset
        from geeros.sim.engine import SimConfig, Simulation

        changes: dict[str, Any] = {"n": 1, "command_timeout": None, "duration": 1e9}
        if settings.scenario is not None:
            from geeros.sim.scenario import load_scenario

            config = load_scenario(settings.scenario).to_config(controller=settings.controller)
        else:
            config = SimConfig()
            changes["start"] = "command"
            changes["controller"] = settings.controller or "stock"
        from_file = settings.preset is None and settings.params_file is not None
        if from_file:
            from geeros.params import load_toml

            changes["params"] = load_toml(str(settings.params_file))
        elif settings.preset is not None or settings.scenario is None:
            changes["params"] = preset(settings.preset or "document")
        if settings.equations is not None:
            changes["equations"] = settings.equations
        config = config.with_overrides(**changes)
        self.sim = Simulation(config)
        controller = config.controller if isinstance(config.controller, str) else "custom"
        name = None if from_file else getattr(config.params, "name", "custom")
        self.settings = TwinSettings(controller, name, settings.scenario, config.equations,
                                     settings.params_file if from_file else None,
                                     DEFAULT_PROGRAM)  # fmt: skip
        self._x0 = self.sim.x0[0].copy()
        self.control_dt = float(config.control_dt)
        p0 = self.sim.params_list[0]
        self.geometry = (float(p0.W), float(p0.R))

    def initial_tick(self) -> dict[str, Any]:
        """The state before the first step: initial state, everything else at 0."""
        tick: dict[str, Any] = {"t": self.sim.t}
        tick.update(zip(self.sim.state_names, (float(v) for v in self.sim.x[0]), strict=True))
        tick.update(running=0.0, fallen=False)
        return tick

    def reset(self) -> None:
        self.sim.reset()

    def start(self) -> None:
        self.sim.start()

    def set_references(self, vxref_mps: float, xiref_radps: float) -> None:
        self.sim.set_references(vxref_mps, xiref_radps)

    def push(self, force_N: float, duration_s: float, height_m: float | None = None,
             direction: str = "forward") -> None:  # fmt: skip
        self.sim.push(force_N, duration_s, height_m=height_m, direction=direction)

    def set_gain_multipliers(self, **gains: float) -> None:
        self.sim.set_gain_multipliers(**gains)

    def step(self) -> dict[str, Any]:
        return {name: _scalar(value) for name, value in self.sim.step().items()}


@dataclass(frozen=True)
class Catalogue:
    """What ``geeros serve`` offers: the core factory and the selectable names."""

    factory: CoreFactory
    controllers: list[str]
    presets: list[str]
    scenarios: dict[str, Path]
    programs: list[str] = field(default_factory=lambda: list(PROGRAMS))


def catalogue() -> Catalogue:
    """The engine's controllers, the parameter presets and the shipped scenarios."""
    from geeros.control.controllers import CONTROLLERS
    from geeros.params import PRESETS
    from geeros.sim.scenario import SCENARIO_DIR

    scenarios = {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}
    return Catalogue(make_core, list(CONTROLLERS), list(PRESETS), scenarios, list(PROGRAMS))


def make_core(settings: TwinSettings) -> TwinCore:
    """The core of ``settings``: the engine for ``geeros``, else the lab program's object.

    Raises
    ------
    GeerosInputError
        Unknown program, controller or preset, or a bad scenario or parameter file.
    """
    if settings.program not in PROGRAMS:
        raise TwinError(
            _t(
                "unknown program {program!r}; programs: {PROGRAMS}",
                program=settings.program,
                PROGRAMS=', '.join(PROGRAMS)
            )
        )  # fmt: skip
    if settings.program == DEFAULT_PROGRAM:
        return SimulationCore(settings)
    from geeros.params import load_toml, preset
    from geeros.server.programs import make_lab_program

    if settings.preset is None and settings.params_file is not None:
        params = load_toml(str(settings.params_file))
    else:
        params = preset(settings.preset or "document")
    core: Any = make_lab_program(settings.program, params, settings.equations)
    core.settings = replace(settings, preset=None if settings.preset is None else params.name)
    core.geometry = (float(params.W), float(params.R))
    return core
