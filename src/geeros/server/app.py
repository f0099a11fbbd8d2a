"""The twin's HTTP server: the robot's protocol at ``/ws``, the cockpit channel at ``/twin``,
the cockpit's static files at ``/`` (aiohttp).

The real-time loop runs in its own process (:class:`geeros.server.process.TwinProcess`);
this module runs in the asyncio event loop and never blocks it: frames arrive from the
proxy's reader thread through ``call_soon_threadsafe``, are formatted once per broadcast
(10 Hz for ``/ws``, 50 Hz for ``/twin``) and handed to each client's bounded send queue. A
slow client loses its oldest pending messages, never anyone else's, and never slows the
twin. Commands go the other way through the proxy.

Whatever clients send, the cost stays bounded: each connection has a command budget
(:mod:`geeros.server.limits`; a message beyond it is dropped unparsed, and a connection
that keeps flooding is not read for a while, so TCP flow control slows the sender), frames
over :data:`~geeros.server.protocol.MAX_MESSAGE_BYTES` close the connection, HTTP headers
must arrive in time, idle keep-alive connections are closed, and one address may hold a
limited number of connections (beyond, an HTTP 503 with a message); the figures are in
:mod:`geeros.server.limits` and docs/protocol.md.

``docs/protocol.md`` specifies both channels.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import gc
import json
import logging
import math
import signal
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aiohttp import WSMsgType, web

from geeros import __version__, robot
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot_programs import DEFAULT_PROGRAM, PROGRAMS, foreign_keys, unknown_keys
from geeros.server import DEFAULT_HOST, DEFAULT_PORT, limits, protocol, schema
from geeros.server.process import TwinProcess
from geeros.server.twin import Frame, TwinError

log = logging.getLogger("geeros.server")

#: The built cockpit (``web/`` builds into it).
STATIC_DIR = Path(__file__).with_name("static")
#: Pending messages kept per client before the oldest are dropped: 1 s of each stream.
ROBOT_QUEUE = 10
TWIN_QUEUE = 50
#: At most this many "ignored message" log lines per connection and second.
LOG_LINES_PER_S = 5
#: Distinct ignored keys logged per connection (each once), at most.
MAX_LOGGED_KEYS = 64
#: Longest wait for the twin's answer to a cockpit command (s); a switch builds a
#: simulation, which may compile kernels the first time.
REPLY_TIMEOUT_S = 60.0
#: Let the other connections run after this many messages read in a row from one.
YIELD_EVERY = 16

APP_KEY: web.AppKey[Hub] = web.AppKey("geeros_hub")


class _Client:
    """One WebSocket peer with its bounded send queue (drop-oldest) and writer task."""

    def __init__(self, ws: web.WebSocketResponse, maxsize: int, name: str,
                 budget: limits.RateLimit) -> None:  # fmt: skip
        self.ws = ws
        self.name = name
        self.budget = budget
        self.reads = 0
        self.queue: asyncio.Queue[str] = asyncio.Queue(maxsize)
        self.dropped = 0
        self._log_window = 0.0
        self._log_count = 0
        self._log_suppressed = 0
        #: Keys already logged on this connection (unknown, or another program's).
        self.logged_keys: set[str] = set()
        self.task = asyncio.create_task(self._pump(), name=f"send-{name}")

    def offer(self, text: str) -> None:
        if self.queue.full():
            self.queue.get_nowait()  # drop the oldest: a slow client gets the latest state
            self.dropped += 1
        self.queue.put_nowait(text)

    async def _pump(self) -> None:
        with contextlib.suppress(ConnectionError, asyncio.CancelledError, RuntimeError):
            while not self.ws.closed:
                await self.ws.send_str(await self.queue.get())

    def warn(self, message: str) -> None:
        """Log an ignored message, rate-limited so that a flood cannot flood the log.

        ``message`` may quote what the client sent: it is logged with non-printable
        characters (NUL, lone surrogates) escaped, as ``ascii()`` does.
        """
        message = _printable(message)
        now = time.monotonic()
        if now - self._log_window >= 1.0:
            if self._log_suppressed:
                log.warning("%s: %d more ignored messages", self.name, self._log_suppressed)
            self._log_window, self._log_count, self._log_suppressed = now, 0, 0
        if self._log_count < LOG_LINES_PER_S:
            self._log_count += 1
            log.warning("%s: ignored message: %s", self.name, message)
        else:
            self._log_suppressed += 1

    async def close(self) -> None:
        self.task.cancel()
        await self.ws.close()


@dataclass
class Hub:
    """The server's shared state: the twin, the catalogue, the connected clients.

    Attributes
    ----------
    twin : TwinProcess
        The running twin.
    controllers, presets : list of str
        Names selectable from the cockpit.
    scenarios : dict
        Shipped scenario name -> file.
    shared_socket_flag : bool
        Reproduce Geeros.py's single ``socketOK`` flag: any ``/ws`` client closing stops
        the stream for every client until one connects, and set-points received
        meanwhile are zeroed (off by default).
    """

    twin: TwinProcess
    controllers: list[str]
    presets: list[str]
    scenarios: dict[str, Path]
    robot_clients: set[_Client] = field(default_factory=set)
    twin_clients: set[_Client] = field(default_factory=set)
    loop: asyncio.AbstractEventLoop | None = None
    swap_lock: asyncio.Lock = field(default_factory=asyncio.Lock)
    robot_messages_sent: int = 0
    shared_socket_flag: bool = False
    socket_ok: bool = True

    # ---- TwinListener, called from the proxy's reader thread: hand over, return at once.

    def on_frame(self, frame: Frame, robot: bool, state: bool) -> None:
        loop = self.loop
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):  # loop closing
                loop.call_soon_threadsafe(self._publish, frame, robot, state)

    def on_event(self, name: str, t: float) -> None:
        loop = self.loop
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._broadcast_twin, schema.event(name, t))

    # ---- in the event loop

    def _publish(self, frame: Frame, robot: bool, state: bool) -> None:
        if robot and self.robot_clients and self.socket_ok:
            # The running program's own message (its keys and decimals), made by the twin.
            text = json.dumps(dict(frame.ws), ensure_ascii=False)
            for client in self.robot_clients:
                client.offer(text)
            self.robot_messages_sent += 1
        if state and self.twin_clients:
            self._broadcast_twin(state_message(frame))

    def _broadcast_twin(self, msg: Mapping[str, Any]) -> None:
        if self.twin_clients:
            text = schema.encode(msg)
            for client in self.twin_clients:
                client.offer(text)

    def hello(self) -> dict[str, Any]:
        f = self.twin.frame
        return schema.hello(__version__, self.controllers, self.presets, sorted(self.scenarios),
                            f.controller, f.preset, program=f.program,
                            geometry=f.geometry)  # fmt: skip


def _num(tick: Mapping[str, Any], name: str) -> float:
    value = float(tick.get(name, 0.0))
    return value if math.isfinite(value) else 0.0


def _finite_or_zero(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        return 0.0
    return value if math.isfinite(value) else 0.0


def state_message(frame: Frame) -> dict[str, Any]:
    """The ``/twin`` ``state`` message of a frame (docs/protocol.md)."""
    tick = frame.tick
    fields: dict[str, Any] = {name: _num(tick, name) for name in (
        "t", "x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi", "theta_est",
        "V_RD", "V_RG")}  # fmt: skip
    fields["vref"] = _num(tick, "vxref")
    fields["xiref"] = _num(tick, "xiref")
    fields.update(
        running=frame.running, fallen=frame.fallen, paused=frame.paused,
        replaying=frame.replaying, recording=frame.recording, missed=frame.missed,
        ticks=frame.ticks, gains=dict(frame.gains), controller=frame.controller,
        preset=frame.preset, program=frame.program,
        values={k: _finite_or_zero(v) for k, v in frame.ws.items()},
    )  # fmt: skip
    return schema.state(fields)


# ------------------------------------------------------------------ handlers


async def _robot_ws(request: web.Request) -> web.WebSocketResponse:
    """``/ws``: the robot's protocol."""
    hub = request.app[APP_KEY]
    ws = _websocket()
    await ws.prepare(request)
    budget = limits.RateLimit(limits.ROBOT_RATE_PER_S, limits.ROBOT_BURST)
    client = _Client(ws, ROBOT_QUEUE, f"/ws {request.remote}", budget)
    hub.robot_clients.add(client)
    hub.socket_ok = True  # Geeros.py's open(): socketOK = True
    log.info("%s connected (%d robot-protocol clients)", client.name, len(hub.robot_clients))
    try:
        async for msg in ws:
            if msg.type in (WSMsgType.TEXT, WSMsgType.BINARY):
                if budget.allow():
                    _robot_command(hub, client, msg.data)
                    await _fair_share(client)
                else:
                    client.warn(f"over {limits.ROBOT_RATE_PER_S:g} messages per second: dropped")
                    await budget.pause()
            elif msg.type == WSMsgType.ERROR:
                log.warning("%s: connection closed: %s", client.name, ws.exception())
                break
    finally:
        hub.robot_clients.discard(client)
        if hub.shared_socket_flag:
            hub.socket_ok = False  # on_close(): socketOK = False, for every client
        await client.close()
        log.info("%s left (close code %s)", client.name, ws.close_code)
    return ws


def _websocket() -> web.WebSocketResponse:
    # aiohttp closes a frame of max_msg_size bytes or more; the limit is "over 64 KiB".
    return web.WebSocketResponse(max_msg_size=protocol.MAX_MESSAGE_BYTES + 1,
                                 heartbeat=limits.HEARTBEAT_S)  # fmt: skip


async def _fair_share(client: _Client) -> None:
    # aiohttp hands over buffered messages without suspending: after a few in a row from
    # one connection, let the others (and the frames to send) run.
    client.reads += 1
    if client.reads % YIELD_EVERY == 0:
        await asyncio.sleep(0)


#: Longest error text sent or logged about one client message (characters).
MAX_ERROR_CHARS = 300


def _printable(text: str) -> str:
    # Log lines and error texts quote client input: escape what a terminal or an encoder
    # would choke on (NUL, control characters, lone surrogates), and keep them short.
    if len(text) > MAX_ERROR_CHARS:
        text = text[: MAX_ERROR_CHARS - 3] + "..."
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


def _robot_command(hub: Hub, client: _Client, data: str | bytes) -> None:
    try:
        message = protocol.decode_message(data)
    except protocol.RobotMessageError as exc:
        client.warn(str(exc))  # not JSON: the program's timeout is not restarted
        return
    program = hub.twin.frame.program
    for kind, keys in (
        ("unknown", unknown_keys(message)),
        (f"another program's (not {program})", foreign_keys(program, message)),
    ):
        new = [str(k)[:40] for k in keys if str(k)[:40] not in client.logged_keys]
        for key in new:  # one line per key and connection; MyViz resends every 100 ms
            if len(client.logged_keys) >= MAX_LOGGED_KEYS:
                break  # a client inventing keys cannot grow the set (or the log) forever
            client.logged_keys.add(key)
            log.warning("%s: %s key %r ignored", client.name, kind, key)
    # Fire and forget: the robot's protocol has no answers. The program reads the keys in
    # the twin's process; a value it refuses is logged there (the log reaches this one).
    hub.twin.post("ws", message=message, zero_setpoints=not hub.socket_ok)


async def _twin_ws(request: web.Request) -> web.WebSocketResponse:
    """``/twin``: the cockpit channel."""
    hub = request.app[APP_KEY]
    ws = _websocket()
    await ws.prepare(request)
    budget = limits.RateLimit(limits.TWIN_RATE_PER_S, limits.TWIN_BURST)
    client = _Client(ws, TWIN_QUEUE, f"/twin {request.remote}", budget)
    client.offer(schema.encode(hub.hello()))
    client.offer(schema.encode(state_message(hub.twin.frame)))
    hub.twin_clients.add(client)
    log.info("%s connected", client.name)
    try:
        async for msg in ws:
            if msg.type in (WSMsgType.TEXT, WSMsgType.BINARY):
                if not budget.allow():
                    client.warn(f"over {limits.TWIN_RATE_PER_S:g} messages per second: dropped")
                    client.offer(RATE_LIMITED)
                    await budget.pause()
                    continue
                reply = await _twin_command(hub, msg.data)
                if reply["type"] == "error":
                    client.warn(reply["message"])
                client.offer(schema.encode(reply))
                await _fair_share(client)
            elif msg.type == WSMsgType.ERROR:
                log.warning("%s: connection closed: %s", client.name, ws.exception())
                break
    finally:
        hub.twin_clients.discard(client)
        await client.close()
        log.info("%s left", client.name)
    return ws


#: The answer to a ``/twin`` message beyond the connection's budget (encoded once).
RATE_LIMITED = schema.encode(schema.error(
    f"over {limits.TWIN_RATE_PER_S:g} messages per second (burst {limits.TWIN_BURST}): "
    "message dropped"))  # fmt: skip


async def _twin_command(hub: Hub, data: str | bytes) -> dict[str, Any]:
    """Carry out one cockpit command; the ``ack`` or ``error`` to send back."""
    try:
        cmd = schema.parse_client_message(data)
    except schema.SchemaError as exc:
        return schema.error(_printable(str(exc)), exc.request)
    try:
        detail = await asyncio.wait_for(_dispatch(hub, cmd), REPLY_TIMEOUT_S)
    except GeerosInputError as exc:
        return schema.error(_printable(f"{cmd.type}: {exc}"), cmd.type)
    except TimeoutError:
        return schema.error(f"{cmd.type}: the twin did not answer within "
                            f"{REPLY_TIMEOUT_S:g} s", cmd.type)  # fmt: skip
    return schema.ack(cmd.type, detail)


async def _dispatch(hub: Hub, cmd: schema.ClientCommand) -> dict[str, Any] | None:
    twin, a = hub.twin, cmd.args
    if cmd.type == "drive":
        # The cockpit drives in cm/s and deg/s, model sign (> 0 turning left).
        fut = twin.submit("drive", vxref_mps=robot.speed_from_dashboard(a["vref"]),
                          xiref_radps=math.radians(a["xiref"]))  # fmt: skip
    elif cmd.type in ("controller", "preset", "scenario", "program"):
        detail = await _switch(hub, cmd.type, a["name"])
        hub._broadcast_twin(hub.hello())  # the program, geometry may have changed
        return detail
    elif cmd.type == "ws":
        fut = twin.submit("ws", message=a["values"])
    elif cmd.type == "replay":
        # The twin's process reads the file (not its loop thread).
        fut = twin.submit("replay", path=str(_recording_path(twin.record_dir, a["path"])))
    else:
        fut = twin.submit(cmd.type, **a)
    detail = await asyncio.wrap_future(fut)
    return detail or None


def _recording_path(record_dir: Path, name: str) -> Path:
    """A recording's file, which must lie in the recordings directory."""
    base = record_dir.resolve()
    refusal = TwinError(f"replay reads only .csv recordings in {base}; got {name[:200]!r}")
    if "\x00" in name or not name.isprintable():
        raise refusal  # no file name holds a NUL or a control character
    try:
        name.encode("utf-8")  # a lone surrogate names no file
        path = (base / name).resolve()
    except (ValueError, OSError):
        raise refusal from None
    if base not in path.parents or path.suffix != ".csv":
        raise refusal
    return path


async def _switch(hub: Hub, what: str, name: str) -> dict[str, Any]:
    twin = hub.twin
    if what == "controller":
        if name not in hub.controllers:
            raise TwinError(
                _t(
                    "unknown controller {name!r}; controllers: {controllers}",
                    name=name,
                    controllers=", ".join(hub.controllers),
                )
            )
        settings = twin.with_settings(controller=name)
    elif what == "program":
        if name not in PROGRAMS:
            raise TwinError(_t(
                "unknown program {name!r}; programs: {PROGRAMS}",
                name=name,
                PROGRAMS=', '.join(PROGRAMS)
            ))  # fmt: skip
        settings = twin.with_settings(program=name)
    elif what == "preset":
        if name not in hub.presets:
            raise TwinError(
                _t(
                    "unknown preset {name!r}; presets: {presets}",
                    name=name,
                    presets=", ".join(hub.presets),
                )
            )
        settings = twin.with_settings(preset=name)
    else:
        if name not in hub.scenarios:
            raise TwinError(
                _t(
                    "unknown scenario {name!r}; scenarios: {scenarios}",
                    name=name,
                    scenarios=", ".join(sorted(hub.scenarios)),
                )
            )
        # The scenario's own controller and parameters; scenarios run Geeros.py.
        settings = twin.with_settings(scenario=str(hub.scenarios[name]), controller=None,
                                      preset=None, program=DEFAULT_PROGRAM)  # fmt: skip
    async with hub.swap_lock:
        # The twin's process builds the simulation (milliseconds to seconds), never in
        # its loop's thread, then swaps it in.
        detail = await asyncio.wrap_future(twin.submit("switch", settings=settings))
    return detail


def _unbuilt_page() -> str:
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>Geeros twin</title></head>"
        "<body><h1>The cockpit is not built</h1>"
        "<p>Build it with <code>cd web &amp;&amp; npm ci &amp;&amp; npm run build</code>; "
        "the twin itself runs: robot protocol at <code>/ws</code>, cockpit channel at "
        "<code>/twin</code>.</p>"
        "<h1 lang='fr'>Le cockpit n'est pas construit</h1>"
        "<p lang='fr'>Construisez-le avec <code>cd web &amp;&amp; npm ci &amp;&amp; npm run "
        "build</code> ; le jumeau fonctionne : protocole du robot sur <code>/ws</code>, "
        "canal du cockpit sur <code>/twin</code>.</p></body></html>"
    )


def _index_handler(static_dir: Path) -> Callable[[web.Request], Any]:
    async def index(request: web.Request) -> web.StreamResponse:
        page = static_dir / "index.html"
        if not page.is_file():
            return web.Response(status=503, text=_unbuilt_page(), content_type="text/html")
        return web.FileResponse(page, headers={"Cache-Control": "no-cache"})

    return index


def create_app(hub: Hub, static_dir: Path = STATIC_DIR) -> web.Application:
    """The aiohttp application for a hub (routes ``/ws``, ``/twin``, ``/``)."""
    app = web.Application(client_max_size=protocol.MAX_MESSAGE_BYTES)
    app[APP_KEY] = hub
    app.router.add_get("/ws", _robot_ws)
    app.router.add_get("/twin", _twin_ws)
    app.router.add_get("/", _index_handler(static_dir))
    if (static_dir / "index.html").is_file():
        app.router.add_static("/", static_dir, show_index=False, follow_symlinks=False)

    async def on_startup(app: web.Application) -> None:
        hub.loop = asyncio.get_running_loop()

    async def on_shutdown(app: web.Application) -> None:
        for client in [*hub.robot_clients, *hub.twin_clients]:
            await client.ws.close(code=1001, message=b"server shutdown")

    app.on_startup.append(on_startup)
    app.on_shutdown.append(on_shutdown)
    return app


# ------------------------------------------------------------------ running it


class TwinServer:
    """A twin and its server, started and stopped from a running event loop.

    Parameters
    ----------
    twin : TwinProcess
        The twin in its process (its loop is started by :meth:`start`).
    controllers, presets : sequence of str
        Names the cockpit may select.
    scenarios : mapping
        Shipped scenario name -> file.
    host, port : str, int
        Where to listen (port 0: a free port, see :attr:`port`).
    static_dir : path
        The built cockpit.
    shared_socket_flag : bool
        Reproduce Geeros.py's single ``socketOK`` flag (see :class:`Hub`).
    max_connections_per_address : int
        Open connections one client address may hold; beyond, HTTP 503.
    header_timeout_s : float
        Seconds a connection has to send its request headers; then HTTP 408 and close.
    """

    def __init__(
        self,
        twin: TwinProcess,
        controllers: Sequence[str],
        presets: Sequence[str],
        scenarios: Mapping[str, Path],
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        static_dir: Path = STATIC_DIR,
        shared_socket_flag: bool = False,
        max_connections_per_address: int = limits.MAX_CONNECTIONS_PER_ADDRESS,
        header_timeout_s: float = limits.HEADER_TIMEOUT_S,
    ) -> None:
        self.twin = twin
        self.hub = Hub(twin, list(controllers), list(presets), dict(scenarios),
                       shared_socket_flag=shared_socket_flag)  # fmt: skip
        self.app = create_app(self.hub, static_dir)
        self.host = host
        self.port = port
        self.connections = limits.ConnectionCounter(max_connections_per_address)
        self.header_timeout_s = header_timeout_s
        self._runner: web.AppRunner | None = None

    async def start(self) -> None:
        """Listen and start the twin's loop.

        Raises
        ------
        GeerosInputError
            If the address is in use or cannot be bound.
        """
        _raise_open_files_limit()
        self._runner = web.AppRunner(
            self.app, handle_signals=False, access_log=None, shutdown_timeout=1.0,
            keepalive_timeout=limits.KEEPALIVE_TIMEOUT_S,
        )  # fmt: skip
        await self._runner.setup()
        site = limits.GuardedSite(self._runner, self.host, self.port, self.connections,
                                  self.header_timeout_s)  # fmt: skip
        try:
            await site.start()
        except OSError as exc:
            await self._runner.cleanup()
            self._runner = None
            if exc.errno == errno.EADDRINUSE:
                raise GeerosInputError(_t(
                    "port {port} on {host} is already in use; choose another with --port",
                    port=self.port,
                    host=self.host
                )) from None  # fmt: skip
            raise GeerosInputError(
                _t(
                    "cannot listen on {host}:{port}: {strerror}",
                    host=self.host,
                    port=self.port,
                    strerror=exc.strerror
                )
            ) from None  # fmt: skip
        self.port = site.port
        self.twin.add_listener(self.hub)
        self.twin.start_loop()
        # Every object alive now (the imported libraries, the catalogues, a test runner's
        # whole heap) moves to the collector's permanent generation: a full collection
        # triggered by the traffic then scans only what serving allocates, instead of
        # stalling the event loop (and every client's frames) for a scan of the heap.
        gc.collect()
        gc.freeze()

    async def stop(self) -> None:
        """Close every connection, stop the twin's loop (a recording is saved)."""
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None
        self.twin.remove_listener(self.hub)
        await asyncio.get_running_loop().run_in_executor(None, self.twin.stop_loop)

    @property
    def url(self) -> str:
        """The cockpit's URL."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    @property
    def robot_url(self) -> str:
        """The robot protocol's URL."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}/ws"


def _raise_open_files_limit() -> None:
    # Each connection is a file descriptor: allow as many as the system lets this user
    # (1,000 clients would not fit in the usual soft limit of 1,024).
    with contextlib.suppress(ImportError, ValueError, OSError):
        import resource

        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        if soft != resource.RLIM_INFINITY and (hard == resource.RLIM_INFINITY or soft < hard):
            resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


async def serve_until_signal(
    server: TwinServer, announce: Callable[[TwinServer], None]
) -> str | None:
    """Start ``server``, call ``announce``, run until SIGINT or SIGTERM, stop cleanly.

    Returns
    -------
    str or None
        ``None`` after a signal; why, if the twin's process ended by itself (the server
        then stops too: it has nothing left to serve).
    """
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)

    def on_twin_exit(reason: str) -> None:
        with contextlib.suppress(RuntimeError):  # the loop has closed
            loop.call_soon_threadsafe(stop.set)

    server.twin.on_exit(on_twin_exit)
    try:
        await server.start()
        announce(server)
        await stop.wait()
        log.info("stopping")
        return server.twin.failure
    finally:
        await server.stop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.remove_signal_handler(sig)
