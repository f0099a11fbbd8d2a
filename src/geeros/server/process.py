"""The twin in its own process: the real-time loop out of reach of the network's load.

The asyncio server (:mod:`geeros.server.app`) parses, formats and sends every WebSocket
message; in one process it shares the interpreter lock with the twin's loop, so that a
busy network (a browser rendering the cockpit, a flooding client) delays the ticks.
:class:`TwinProcess` runs :class:`~geeros.server.twin.Twin` (the state machine, its
command handlers and its loop thread, unchanged) in a child process and is its proxy in
the server's process, with the same surface the server uses: :meth:`TwinProcess.submit`
(a future per command), :meth:`TwinProcess.post` (no answer, batched and merged: the
robot's protocol), :attr:`TwinProcess.frame`, :attr:`TwinProcess.stats`,
listeners, :meth:`TwinProcess.start_loop` and :meth:`TwinProcess.stop_loop`.

Transport. Commands go down a pipe, read by a receiver thread of the child that queues
them for the next tick (the twin's own command queue). Frames, events, command replies
and the child's log records come back through a :class:`multiprocessing.Queue`, whose
feeder thread pickles and writes them, so that the loop thread never blocks on the pipe;
a reader thread of the server process hands them to the listeners. If the server stops
reading, the child drops frames beyond :data:`MAX_PENDING_FRAMES` (never replies or
events). Commands that take milliseconds to seconds (``switch``: building a simulation
for new settings; ``replay``: reading a recording) are prepared by the receiver thread,
never by the loop.

Life cycle. The child is started by the constructor, which waits for it to build the
first core: a bad scenario or parameter file raises there, as the in-process twin did.
It ignores SIGINT (Ctrl-C reaches the whole process group; the server stops it), stops
cleanly on SIGTERM, and stops by itself when the server process disappears (end of file
on its command pipe), so no orphan survives. An exception in the child is logged through
the server's logging (with its traceback); if the child ends without being asked,
:attr:`TwinProcess.failure` says why and the ``on_exit`` callbacks are called.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import dataclasses
import functools
import gc
import itertools
import logging
import logging.handlers
import multiprocessing
import multiprocessing.connection
import os
import pickle
import queue
import signal
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.server.twin import (
    CONTROL_DT_S,
    LATE_THRESHOLD_S,
    CoreFactory,
    Frame,
    Twin,
    TwinError,
    TwinListener,
    TwinSettings,
    TwinStats,
    load_recording,
)

log = logging.getLogger("geeros.server.process")

#: Frames the child keeps queued for a server that does not read them (2 s at 50 Hz).
MAX_PENDING_FRAMES = 100
#: How long the constructor waits for the child's first core (s): the first start may
#: compile the C kernels.
START_TIMEOUT_S = 120.0
#: How long :meth:`TwinProcess.stop_loop` waits for the child before terminating it (s).
STOP_TIMEOUT_S = 10.0
#: The twin's process asks the kernel for a real-time round-robin priority: its loop needs
#: about 0.5 ms every 10 ms on time whatever else loads the machine (at normal priority,
#: with a browser and other programs busy on 2 cores, 4 to 11 % of the deadlines were
#: missed; at this priority, under 0.1 %). The kernel keeps 5 % of each second for
#: ordinary programs (sched_rt_runtime_us), and the loop sleeps between ticks. Every
#: thread of the twin's process has a real-time priority: one of them preempted while
#: holding the interpreter lock would hold up the loop (building a simulation for a
#: switch, in the receiver thread, then shares a core with the loop for its
#: milliseconds). Refused
#: without the privilege (CAP_SYS_NICE, or RLIMIT_RTPRIO): then a lower niceness is
#: tried, then the server's priority is kept; the log says which.
TWIN_RT_PRIORITY = 10
#: The other threads of the twin's process (commands, frames) run one real-time level
#: below the loop, so that the loop preempts them whenever its tick is due.
HELPER_RT_PRIORITY = 5
TWIN_NICENESS = -10

_Message = tuple[Any, ...]


def _context() -> Any:
    # forkserver: children forked from a small single-threaded server (the geeros modules
    # preloaded there), never from the threaded server process; spawn elsewhere.
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["geeros.server.process"])
        return ctx
    return multiprocessing.get_context("spawn")


class TwinProcess:
    """A :class:`~geeros.server.twin.Twin` run in a child process, and its proxy here.

    Parameters
    ----------
    factory : callable
        Builds a core from :class:`~geeros.server.twin.TwinSettings`; must be picklable
        (a module-level class or function, ``SimulationCore`` in production).
    settings : TwinSettings, optional
        The initial controller, preset and scenario.
    record_dir : path
        Where recordings are written; replay reads only from there.
    dt : float
        Control period (s).
    late_threshold_s : float
        Start lateness counted in ``stats.late_starts`` (s).

    Notes
    -----
    The child is forked from multiprocessing's fork server (spawned where there is
    none), which imports the main module as ``__mp_main__``: a script that creates a
    ``TwinProcess`` must keep its own work under ``if __name__ == "__main__":``, as
    for any multiprocessing program.

    Raises
    ------
    GeerosInputError
        The first core cannot be built (unknown controller, bad scenario file, ...).
    TwinError
        The child process did not start.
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
        self.record_dir = Path(record_dir)
        self.dt = dt
        self.stats = TwinStats()
        self.failure: str | None = None
        self._listeners: list[TwinListener] = []
        self._exit_callbacks: list[Callable[[str], None]] = []
        self._futures: dict[int, concurrent.futures.Future[dict[str, Any]]] = {}
        self._ids = itertools.count()
        self._lock = threading.Lock()
        self._stopping = False
        self._closed = False
        self._outbox: list[tuple[str, dict[str, Any]]] = []
        ctx = _context()
        child_end, self._commands = ctx.Pipe(duplex=False)
        self._events: Any = ctx.Queue()
        level = logging.getLogger("geeros").getEffectiveLevel()
        self._proc = ctx.Process(
            target=_child_main,
            args=(factory, settings or TwinSettings(), str(record_dir), dt, late_threshold_s,
                  child_end, self._events, level),
            name="geeros-twin",
            daemon=True,
        )  # fmt: skip
        self._proc.start()
        child_end.close()
        try:
            self._frame, self.settings = self._wait_ready()
        except BaseException:
            self._kill()
            raise
        self._reader = threading.Thread(target=self._read, name="geeros-twin-reader", daemon=True)
        self._reader.start()
        log.info("twin process started (pid %s)", self._proc.pid)

    # ------------------------------------------------------------ the server's side

    @property
    def frame(self) -> Frame:
        """The latest frame received from the child."""
        return self._frame

    @property
    def pid(self) -> int | None:
        """The child's process id."""
        return self._proc.pid

    @property
    def alive(self) -> bool:
        """Whether the child process runs."""
        return self._proc.is_alive()

    def add_listener(self, listener: TwinListener) -> None:
        """Receive frames and events (called from the reader thread, must return at once)."""
        self._listeners = [*self._listeners, listener]

    def remove_listener(self, listener: TwinListener) -> None:
        self._listeners = [x for x in self._listeners if x is not listener]

    def on_exit(self, callback: Callable[[str], None]) -> None:
        """Call ``callback(reason)`` from the reader thread if the child ends unasked."""
        self._exit_callbacks.append(callback)

    def with_settings(self, **changes: Any) -> TwinSettings:
        """The current settings with some fields changed."""
        return dataclasses.replace(self.settings, **changes)

    def submit(self, kind: str, **args: Any) -> concurrent.futures.Future[dict[str, Any]]:
        """Send a command to the twin; the future gives the ack detail or raises.

        The kinds of :meth:`geeros.server.twin.Twin.submit`, except that ``swap`` and
        ``replay`` take what the child prepares them from: ``switch`` (``settings``: the
        child builds the core and swaps it in) and ``replay`` (``path`` of the recording).
        """
        future: concurrent.futures.Future[dict[str, Any]] = concurrent.futures.Future()
        self._flush()  # posts made before go first
        with self._lock:
            if self._closed or not self._proc.is_alive():
                future.set_exception(TwinError("the twin has stopped"))
                return future
            ident = next(self._ids)
            self._futures[ident] = future
            try:
                self._commands.send(("cmd", ident, kind, args))
            except (OSError, ValueError, pickle.PicklingError) as exc:
                del self._futures[ident]
                future.set_exception(TwinError(f"the twin cannot receive {kind!r}: {exc}"))
        return future

    def post(self, kind: str, **args: Any) -> None:
        """Send a command without waiting for an answer (the robot's protocol has none).

        Posts made in one turn of the running asyncio loop go down the pipe together,
        and consecutive ``drive`` (or ``gains``) posts are merged into one, as the twin
        would apply them in the same tick: 1,000 clients at 10 Hz cost the twin one
        command per batch, not 10,000 a second. A post the twin refuses is logged there.
        """
        with self._lock:
            box = self._outbox
            last = box[-1] if box else None
            if last is not None and last[0] == kind and kind in ("drive", "gains", "servo"):
                merged = dict(last[1])
                merged.update({k: v for k, v in args.items() if v is not None or kind != "drive"})
                box[-1] = (kind, merged)
            else:
                box.append((kind, args))
            first = len(box) == 1
        if first:
            try:
                asyncio.get_running_loop().call_soon(self._flush)
            except RuntimeError:  # no running loop: at once
                self._flush()

    def _flush(self) -> None:
        with self._lock:
            box, self._outbox = self._outbox, []
            if not box or self._closed:
                return
            with contextlib.suppress(OSError, ValueError):
                self._commands.send(("posts", box))

    def start_loop(self) -> None:
        """Start the twin's real-time loop in the child."""
        with self._lock:
            self._commands.send(("start",))

    def stop_loop(self, timeout: float = STOP_TIMEOUT_S) -> None:
        """Stop the loop and the child (a recording is saved); idempotent."""
        with self._lock:
            if self._closed:
                return
            self._stopping = True
            with contextlib.suppress(OSError, ValueError):
                self._commands.send(("stop",))
        self._proc.join(timeout)
        if self._proc.is_alive():
            log.error("the twin process did not stop within %.0f s: terminated", timeout)
            self._kill()
        self._reader.join(timeout)
        self._close()

    # ------------------------------------------------------------ internals

    def _wait_ready(self) -> tuple[Frame, TwinSettings]:
        waited = 0.0
        while waited < START_TIMEOUT_S:
            try:
                msg = self._events.get(timeout=0.2)
            except queue.Empty:
                waited += 0.2
                if not self._proc.is_alive():
                    raise TwinError(
                        _t(
                            "the twin process ended at start (exit code {exitcode})",
                            exitcode=self._proc.exitcode,
                        )
                    ) from None
                continue
            if msg[0] == "log":
                _log_record(msg[1])
            elif msg[0] == "ready":
                return msg[1], msg[2]
            elif msg[0] == "init_error":
                raise msg[1]
        raise TwinError(
            _t(
                "the twin process did not start within {START_TIMEOUT_S:.0f} s",
                START_TIMEOUT_S=START_TIMEOUT_S,
            )
        )

    def _read(self) -> None:
        while True:
            try:
                msg = self._events.get(timeout=0.5)
            except queue.Empty:
                if self._proc.is_alive():
                    continue
                break
            except (EOFError, OSError):
                break
            try:
                if not self._dispatch(msg):
                    break
            except Exception:
                # A listener's bug must not stop the frames: report it, carry on.
                log.exception("handling the twin's %r message failed", msg[0])
        reason = None
        if not self._stopping:
            code = self._proc.exitcode
            reason = f"the twin process ended unexpectedly (exit code {code})"
            self.failure = reason
            log.error("%s; the server stops", reason)
        self._fail_pending()
        if reason is not None:
            for callback in self._exit_callbacks:
                callback(reason)

    def _dispatch(self, msg: _Message) -> bool:
        kind = msg[0]
        if kind == "frame":
            _, frame, robot, state, stats, settings = msg
            self._frame, self.stats, self.settings = frame, stats, settings
            for listener in self._listeners:
                listener.on_frame(frame, robot, state)
        elif kind == "event":
            for listener in self._listeners:
                listener.on_event(msg[1], msg[2])
        elif kind == "reply":
            _, ident, ok, payload = msg
            with self._lock:
                future = self._futures.pop(ident, None)
            if future is not None:
                if ok:
                    future.set_result(payload)
                else:
                    future.set_exception(payload)
        elif kind == "log":
            _log_record(msg[1])
        elif kind == "stopped":
            self.stats = msg[1]
            return False
        return True

    def _fail_pending(self) -> None:
        with self._lock:
            futures, self._futures = self._futures, {}
        for future in futures.values():
            future.set_exception(TwinError("the twin has stopped"))

    def _kill(self) -> None:
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(2.0)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(2.0)

    def _close(self) -> None:
        with self._lock:
            self._closed = True
            self._commands.close()
        self._fail_pending()
        self._events.close()
        self._events.join_thread()


def _log_record(record: logging.LogRecord) -> None:
    logger = logging.getLogger(record.name)
    if logger.isEnabledFor(record.levelno):
        logger.handle(record)


# ---------------------------------------------------------------- the child's side


class _Forwarder:
    """The child's listener and log sink: everything into the queue to the server."""

    def __init__(self, out: Any, twin_ref: list[Twin]) -> None:
        self.out = out
        self._twin = twin_ref
        self.frames_dropped = 0

    def put_nowait(self, record: logging.LogRecord) -> None:  # QueueHandler's sink
        self.out.put(("log", record))

    def on_frame(self, frame: Frame, robot: bool, state: bool) -> None:
        if self.out.qsize() > MAX_PENDING_FRAMES:
            self.frames_dropped += 1  # the server is not reading: keep the period
            return
        self._put_frame(frame, robot, state)

    def _put_frame(self, frame: Frame, robot: bool, state: bool) -> None:
        twin = self._twin[0]
        stats = dataclasses.replace(twin.stats, late_histogram=list(twin.stats.late_histogram))
        self.out.put(("frame", frame, robot, state, stats, twin.settings))

    def on_event(self, name: str, t: float) -> None:
        self.out.put(("event", name, t))

    def reply(self, ident: int, future: concurrent.futures.Future[dict[str, Any]]) -> None:
        # The twin's latest frame goes first, sent to no client: a command's effect (a
        # switch's program and geometry, for the hello that follows it) is in the proxy's
        # frame and settings when its reply is read.
        self._put_frame(self._twin[0].frame, False, False)
        exc = future.exception()
        if exc is None:
            self.out.put(("reply", ident, True, future.result()))
        else:
            self.out.put(("reply", ident, False, _picklable(exc)))


def _raise_priority() -> None:
    child_log = logging.getLogger("geeros.server.process")
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(HELPER_RT_PRIORITY))
    except (OSError, AttributeError):
        pass
    else:
        child_log.info("the twin runs at real-time priority %d (SCHED_RR)", TWIN_RT_PRIORITY)
        return
    try:
        if os.getpriority(os.PRIO_PROCESS, 0) > TWIN_NICENESS:
            os.setpriority(os.PRIO_PROCESS, 0, TWIN_NICENESS)
    except (OSError, AttributeError) as exc:
        child_log.info("the twin runs at normal priority (real-time priority and niceness "
                       "%d refused: %s)", TWIN_NICENESS, getattr(exc, "strerror", exc))  # fmt: skip
    else:
        child_log.info("the twin runs at niceness %d", os.getpriority(os.PRIO_PROCESS, 0))


@contextlib.contextmanager
def _loop_priority() -> Any:
    # The calling thread at the loop's level meanwhile (Linux: per thread), if it runs
    # at the helpers' real-time level.
    raised = False
    with contextlib.suppress(OSError, AttributeError):
        if os.sched_getscheduler(0) == os.SCHED_RR:
            os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(TWIN_RT_PRIORITY))
            raised = True
    try:
        yield
    finally:
        if raised:
            with contextlib.suppress(OSError):
                os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(HELPER_RT_PRIORITY))


def _picklable(exc: BaseException) -> BaseException:
    # What the server can unpickle: the exception itself, else its type and text.
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        return TwinError(f"{type(exc).__name__}: {exc}")
    return exc


def _child_main(
    factory: CoreFactory,
    settings: TwinSettings,
    record_dir: str,
    dt: float,
    late_threshold_s: float,
    commands: multiprocessing.connection.Connection,
    out: Any,
    level: int,
) -> None:
    """The twin process: build the twin, obey the server's commands, forward everything."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C: the server stops us
    forwarder = _Forwarder(out, [])
    root = logging.getLogger()
    root.handlers = [logging.handlers.QueueHandler(forwarder)]  # type: ignore[arg-type]
    root.setLevel(level)
    _raise_priority()  # before any thread starts: they inherit it
    # The main thread starts and stops the loop (the loop thread inherits its real-time
    # priority); the receiver thread and SIGTERM ask it to.
    control: queue.SimpleQueue[str] = queue.SimpleQueue()
    signal.signal(signal.SIGTERM, lambda *_: control.put("stop"))
    try:
        twin = Twin(factory, settings, record_dir=record_dir, dt=dt,
                    late_threshold_s=late_threshold_s)  # fmt: skip
    except Exception as exc:
        out.put(("init_error", _picklable(exc)))
        out.close()
        out.join_thread()
        return
    forwarder._twin.append(twin)
    twin.add_listener(forwarder)
    # The simulation and the libraries are built: freeze them out of the collector's scans,
    # so that a full collection in the loop's thread costs what the ticks allocate, not a
    # scan of every object imported (a 6-million-object heap takes 0.5 s to scan).
    gc.collect()
    gc.freeze()
    out.put(("ready", twin.frame, twin.settings))
    receiver = threading.Thread(target=_receive, args=(twin, commands, forwarder, control),
                                name="geeros-twin-commands", daemon=True)  # fmt: skip
    receiver.start()
    while True:
        try:
            action = control.get(timeout=0.5)
        except queue.Empty:
            continue
        if action == "start":
            with _loop_priority():
                twin.start_loop()  # the loop thread inherits the priority
        else:
            break
    twin.stop_loop()
    out.put(("stopped", twin.stats))
    out.close()
    out.join_thread()  # everything written before the process ends


def _receive(
    twin: Twin,
    commands: multiprocessing.connection.Connection,
    forwarder: _Forwarder,
    control: queue.SimpleQueue[str],
) -> None:
    while True:
        try:
            if not commands.poll(0.5):
                continue
            msg = commands.recv()
        except (EOFError, OSError):
            logging.getLogger("geeros.server.process").warning(
                "the server process has gone: the twin stops"
            )
            break
        if msg[0] == "start":
            control.put("start")
        elif msg[0] == "stop":
            break
        elif msg[0] == "cmd":
            _, ident, kind, args = msg
            future = _prepare_and_submit(twin, kind, args)
            future.add_done_callback(functools.partial(forwarder.reply, ident))
        elif msg[0] == "posts":
            for kind, args in msg[1]:
                twin.submit(kind, **args).add_done_callback(_log_refusal)
    control.put("stop")


def _log_refusal(future: concurrent.futures.Future[dict[str, Any]]) -> None:
    exc = future.exception()
    if exc is not None:
        logging.getLogger("geeros.server.process").warning("twin command refused: %s", exc)


def _prepare_and_submit(
    twin: Twin, kind: str, args: dict[str, Any]
) -> concurrent.futures.Future[dict[str, Any]]:
    # Slow preparations here, in the receiver thread, never in the loop's.
    try:
        if kind == "switch":
            settings = args["settings"]
            return twin.submit("swap", core=twin.factory(settings), settings=settings)
        if kind == "replay":
            return twin.submit("replay", recording=load_recording(Path(args["path"])))
        return twin.submit(kind, **args)
    except Exception as exc:
        if not isinstance(exc, GeerosInputError | ValueError | TypeError):
            logging.getLogger("geeros.server.process").exception("twin command %r failed", kind)
        failed: concurrent.futures.Future[dict[str, Any]] = concurrent.futures.Future()
        failed.set_exception(exc)
        return failed
