"""The live twin through real WebSocket clients, against a server started in-process.

Each test starts the real twin (the simulation engine with the stock controller, paced in
real time) on a free port and talks to it as dashboards do: the ``websockets`` package
for the robot's protocol ``/ws``, aiohttp's client for the cockpit channel ``/twin``.
Times are real: a 3 s drive takes 3 s.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import re
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path
from typing import Any

import aiohttp
import pytest
import websockets
from websockets.asyncio.client import connect

from geeros.server import protocol, schema
from geeros.server.app import TwinServer
from geeros.server.process import TwinProcess
from geeros.server.twin import TwinSettings, catalogue

TEST_TIMEOUT_S = 60.0  # hard bound on one test's asyncio part


def run(coro: Awaitable[Any]) -> Any:
    async def bounded() -> Any:
        return await asyncio.wait_for(coro, TEST_TIMEOUT_S)

    return asyncio.run(bounded())


@contextlib.asynccontextmanager
async def serving(tmp_path: Path, **settings: Any) -> AsyncIterator[TwinServer]:
    cat = catalogue()
    twin = TwinProcess(cat.factory, TwinSettings(**settings), record_dir=tmp_path / "recordings")
    server = TwinServer(twin, cat.controllers, cat.presets, cat.scenarios, port=0)
    await server.start()
    try:
        yield server
    finally:
        await server.stop()


class Cockpit:
    """A /twin client that validates every server message and keeps what it saw."""

    def __init__(self, ws: aiohttp.ClientWebSocketResponse) -> None:
        self.ws = ws
        self.states: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        self.replies: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        self.hello: dict[str, Any] | None = None
        self.task = asyncio.create_task(self._read())

    async def _read(self) -> None:
        async for msg in self.ws:
            data = schema.validate_server_message(json.loads(msg.data))
            kind = data["type"]
            if kind == "state":
                self.states.append(data)
            elif kind == "event":
                self.events.append(data)
            elif kind == "hello":
                self.hello = data
            else:
                await self.replies.put(data)

    async def send(self, body: dict[str, Any] | str) -> dict[str, Any]:
        """Send one command; its ack or error."""
        await self.ws.send_str(body if isinstance(body, str) else json.dumps({"v": 1, **body}))
        return await asyncio.wait_for(self.replies.get(), 10.0)

    async def ok(self, body: dict[str, Any]) -> dict[str, Any]:
        reply = await self.send(body)
        assert reply["type"] == "ack" and reply["request"] == body["type"], reply
        return reply

    @property
    def last(self) -> dict[str, Any]:
        return self.states[-1]

    async def wait_for(self, what: Callable[[dict[str, Any]], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.states and what(self.states[-1]):
                return True
            await asyncio.sleep(0.02)
        return False


@contextlib.asynccontextmanager
async def cockpit(server: TwinServer) -> AsyncIterator[Cockpit]:
    async with aiohttp.ClientSession() as session:
        ws = await session.ws_connect(server.url + "twin")
        c = Cockpit(ws)
        try:
            yield c
        finally:
            await ws.close()
            c.task.cancel()


async def lift(c: Cockpit, settle_s: float = 1.0) -> None:
    """Start control and let the robot settle."""
    await c.ok({"type": "start"})
    await asyncio.sleep(settle_s)
    assert c.last["running"] and not c.last["fallen"], c.last


FORMATS = {key: dec for key, _, _, dec in protocol.ROBOT_FIELDS}


def check_robot_message(text: str) -> dict[str, str]:
    """Parse a /ws message and check every key and its string format (docs/protocol.md)."""
    msg = json.loads(text)
    assert list(msg) == list(protocol.ROBOT_KEYS)
    for key, value in msg.items():
        assert isinstance(value, str), (key, value)
        assert re.fullmatch(rf"-?\d+\.\d{{{FORMATS[key]}}}", value), (key, value)
    return msg


# ------------------------------------------------------------------ the robot's protocol


def test_drive_through_the_robots_protocol_then_command_timeout(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await lift(c)
            async with connect(server.robot_url) as ws:
                received: list[tuple[float, dict[str, str]]] = []

                async def reader() -> None:
                    async for text in ws:
                        received.append((time.monotonic(), check_robot_message(str(text))))

                task = asyncio.create_task(reader())
                # As MyViz does: the set-point every 100 ms, here for 3 s.
                t_end = time.monotonic() + 3.0
                t_last_send = time.monotonic()
                while t_last_send < t_end:
                    await ws.send(json.dumps({"vref": 20}))
                    t_last_send = time.monotonic()
                    await asyncio.sleep(0.1)
                speed = float(received[-1][1]["Vitesse longitudinale"])
                assert received[-1][1]["Consigne vitesse longitudinale"] == "0.20"
                # The stock speed loop (poles -1.09 +- 1.04j, the integrator acting alone
                # on the set-point) brings the speed to 0.20 m/s with a time constant near
                # 1 s: its linear digital closed loop (stock_closed_loop) gives 0.203-0.207
                # over 2.5-3 s. Bound 0.02: that, plus an encoder count over the 10-period
                # window (0.0035 m/s), the 2-decimal format (0.005) and sensor noise.
                assert abs(speed - 0.20) < 0.02, received[-1]
                await asyncio.sleep(2.6)
                task.cancel()
            zero = [(t, m) for t, m in received if t > t_last_send
                    and m["Consigne vitesse longitudinale"] == "0.00"]  # fmt: skip
            assert zero, "set-points never fell to zero"
            delay = zero[0][0] - t_last_send
            # 2 s of timeout, then the next 100 ms message; the twin runs in real time,
            # 30 ms of slack below (the last send lands on the next 10 ms tick), 0.3 s above.
            assert 1.97 <= delay <= 2.3, delay
            assert all(m["Consigne vitesse longitudinale"] == "0.20"
                       for t, m in received if t_last_send < t < t_last_send + 1.9)  # fmt: skip

    run(scenario())


def test_every_key_and_format_and_10_hz(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, connect(server.robot_url) as ws:
            msgs = [check_robot_message(str(await ws.recv())) for _ in range(12)]
            temps = [float(m["Temps"]) for m in msgs]
            # One message per 10 control periods of simulated time, as the robot's 100 ms.
            assert all(abs(b - a - 0.1) < 0.006 for a, b in itertools.pairwise(temps))

    run(scenario())


def test_malformed_floods_and_oversized_messages_do_not_disturb_the_twin(tmp_path: Path) -> None:
    malformed = [
        '{"vref": 2',
        "vref=20",
        '{"vref": "fast"}',
        '{"vref": NaN}',
        '{"vref": Infinity}',
        '{"vref": -Infinity}',
        "[20, 30]",
        '{"vref": {"value": 20}}',
        '{"vref": [20]}',
        '{"nonsense": 1}',
        '{"vref": true}',
        "",
    ]

    async def scenario() -> None:
        async with serving(tmp_path) as server:
            twin = server.twin
            # The spammer never reads what the twin sends: a slow client as well (its
            # socket fills up; the twin drops its oldest messages, nobody else's).
            async with (
                connect(server.robot_url) as watcher,
                connect(server.robot_url, close_timeout=0.5) as spammer,
            ):
                await watcher.recv()
                missed0, ticks0 = twin.stats.missed, twin.stats.ticks
                seen: list[dict[str, str]] = []

                async def watch() -> None:
                    async for text in watcher:
                        seen.append(check_robot_message(str(text)))

                task = asyncio.create_task(watch())
                # 1000 messages per second for 2 s from one client, every kind of bad one.
                t0 = time.monotonic()
                for k in range(2000):
                    await spammer.send(malformed[k % len(malformed)])
                    await asyncio.sleep(max(0.0, t0 + (k + 1) / 1000 - time.monotonic()))
                # A 1 MB payload: that connection is closed, nobody else's.
                async with connect(server.robot_url, max_size=None, compression=None) as big:
                    await big.send("{" + " " * 1_000_000 + "}")
                    with pytest.raises(websockets.ConnectionClosed) as info:
                        while True:
                            await asyncio.wait_for(big.recv(), 5.0)
                    assert info.value.rcvd is not None and info.value.rcvd.code == 1009
                # The flooder is still connected and still commands the robot, once its
                # budget (50 messages per second, docs/protocol.md) has refilled: what it
                # sent beyond it was dropped.
                await asyncio.sleep(1.0)
                await spammer.send('{"vref": "15"}')
                await asyncio.sleep(0.5)
                task.cancel()
                elapsed_ticks = twin.stats.ticks - ticks0
                missed = twin.stats.missed - missed0
            # Nothing of the flood was applied, then the valid command was.
            assert all(m["Consigne vitesse longitudinale"] == "0.00" for m in seen[:-6])
            assert seen[-1]["Consigne vitesse longitudinale"] == "0.15"
            # The watcher got every 100 ms message: consecutive Temps 0.10 s apart.
            temps = [float(m["Temps"]) for m in seen]
            gaps = [b - a for a, b in itertools.pairwise(temps)]
            assert len(seen) >= 0.09 * elapsed_ticks, (len(seen), elapsed_ticks)
            assert max(gaps) < 0.106 and min(gaps) > 0.094, gaps
            # The loop kept its period: at most 1 % of the deadlines missed (on a loaded
            # 2-core test machine; 0 is typical).
            assert missed <= 0.01 * elapsed_ticks, (missed, elapsed_ticks)

    run(scenario())


# ------------------------------------------------------------------ the cockpit channel


def test_twin_channel_hello_schema_acks_and_errors(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await c.wait_for(lambda s: True, 2.0)
            assert c.hello is not None and c.hello["controller"] == "stock"
            assert "stock" in c.hello["controllers"] and "document" in c.hello["presets"]
            for body in ({"type": "pause", "paused": True}, {"type": "pause", "paused": False},
                         {"type": "drive", "vref": 10, "xiref": 0},
                         {"type": "gains", "Kp2": 1.2}):  # fmt: skip
                await c.ok(body)
            for text in ('{"v": 1, "type": "fly"}', '{"v": 1, "type": "drive", "vref": 99, '
                         '"xiref": 0}', "not json", '{"v": 1, "type": "start", "x": 1}',
                         '{"v": 1, "type": "controller", "name": "nope"}',
                         '{"v": 1, "type": "replay", "path": "../../etc/passwd"}',
                         '{"v": 1, "type": "record", "action": "stop"}'):  # fmt: skip
                reply = await c.send(text)
                assert reply["type"] == "error", (text, reply)
            await asyncio.sleep(0.3)
            last = c.last
            assert last["gains"]["Kp2"] == 1.2 and last["vref"] == pytest.approx(0.10)
            # 50 Hz: state times 0.02 s apart.
            ts = [s["t"] for s in c.states[-10:]]
            assert all(abs(b - a - 0.02) < 0.006 for a, b in itertools.pairwise(ts)), ts

    run(scenario())


def test_push_small_recovers_big_falls_then_reset(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            assert not c.states or not c.states[-1]["running"]
            await lift(c)
            assert any(e["name"] == "start" for e in c.events)
            await c.ok({"type": "push", "direction": "forward", "force": 1.0})
            tilted = await c.wait_for(lambda s: abs(s["theta"]) > 0.01, 1.0)
            assert tilted, "a 1 N push should tilt the body measurably"
            await asyncio.sleep(3.0)
            assert not c.last["fallen"] and abs(c.last["theta"]) < 0.05, c.last
            await c.ok({"type": "push", "direction": "back", "force": 20.0, "duration": 0.5})
            assert await c.wait_for(lambda s: s["fallen"], 3.0), c.last
            assert any(e["name"] == "fall" for e in c.events)
            await c.ok({"type": "reset"})
            assert await c.wait_for(lambda s: not s["fallen"] and s["t"] < 0.5, 2.0)
            assert not c.last["running"] and abs(c.last["theta"]) < 0.01
            assert any(e["name"] == "reset" for e in c.events)

    run(scenario())


def test_pause_freezes_simulated_time(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await c.ok({"type": "pause", "paused": True})
            await asyncio.sleep(0.1)
            t0, n0 = c.last["t"], len(c.states)
            await asyncio.sleep(0.5)
            assert c.last["t"] == t0 and c.last["paused"]
            assert len(c.states) - n0 >= 20, "the frozen state is still sent at 50 Hz"
            await c.ok({"type": "pause", "paused": False})
            await asyncio.sleep(0.3)
            assert c.last["t"] > t0 + 0.2 and not c.last["paused"]
            assert [e["name"] for e in c.events][-2:] == ["pause", "resume"]

    run(scenario())


def test_record_then_replay_round_trip(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await lift(c, 0.5)
            started = await c.ok({"type": "record", "action": "start"})
            await c.ok({"type": "drive", "vref": 20, "xiref": 30})
            await asyncio.sleep(1.5)
            stopped = await c.ok({"type": "record", "action": "stop"})
            path = Path(stopped["detail"]["path"])
            assert path == Path(started["detail"]["path"]) and path.is_file()
            header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
            assert header[0] == "t (s)" and "theta (rad)" in header and "x_m (m)" in header
            rows = stopped["detail"]["rows"]
            assert 140 <= rows <= 160  # 1.5 s at 100 Hz, +-0.1 s of message latency
            assert not list(path.parent.glob(".*"))  # nothing half-written left
            live_t = c.last["t"]
            replay = await c.ok({"type": "replay", "path": path.name})
            assert replay["detail"]["rows"] == rows
            assert await c.wait_for(lambda s: s["replaying"], 1.0)
            await asyncio.sleep(0.3)
            during = c.last
            assert during["replaying"] and during["t"] < live_t
            assert await c.wait_for(lambda s: not s["replaying"], 3.0)
            assert any(e["name"] == "replay_end" for e in c.events)
            # The replayed states are the recorded ones: compare one by time.
            table = [line.split(",") for line in path.read_text().splitlines()[1:]]
            by_t = {round(float(r[0]), 2): r for r in table}
            theta_col = header.index("theta (rad)")
            replayed = [s for s in c.states if s["replaying"]]
            assert replayed
            for s in replayed[::10]:
                assert s["theta"] == pytest.approx(float(by_t[round(s["t"], 2)][theta_col]),
                                                   rel=1e-8, abs=1e-12)  # fmt: skip
            # After the replay the live twin continues where it was.
            assert c.last["t"] >= live_t

    run(scenario())


def test_controller_and_preset_switching(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await c.ok({"type": "gains", "Kp2": 0.8})
            reply = await c.ok({"type": "controller", "name": "lqr"})
            assert reply["detail"]["controller"] == "lqr"
            assert await c.wait_for(lambda s: s["controller"] == "lqr", 2.0)
            assert not c.last["running"]  # restarts standing still
            await lift(c)
            await asyncio.sleep(1.0)
            assert not c.last["fallen"] and abs(c.last["theta"]) < 0.05
            reply = await c.ok({"type": "preset", "name": "manual"})
            assert await c.wait_for(lambda s: s["preset"] == "manual", 2.0)
            assert c.last["controller"] == "lqr" and c.last["gains"]["Kp2"] == 0.8
            reply = await c.send({"type": "preset", "name": "unknown"})
            assert reply["type"] == "error" and "preset" in reply["message"]
            # A shipped scenario brings its own controller and start: push.toml balances
            # from t = 0 with the stock law (its push comes at t = 3 s).
            reply = await c.ok({"type": "scenario", "name": "push"})
            assert reply["detail"]["controller"] == "stock"
            assert reply["detail"]["scenario"].endswith("push.toml")
            assert await c.wait_for(lambda s: s["running"] and s["controller"] == "stock", 2.0)

    run(scenario())


def test_static_cockpit_and_unbuilt_page(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, aiohttp.ClientSession() as session:
            async with session.get(server.url) as r:
                assert r.status == 200 and "<html" in (await r.text()).lower()
        cat = catalogue()
        twin = TwinProcess(cat.factory, record_dir=tmp_path)
        bare = TwinServer(twin, cat.controllers, cat.presets, {}, port=0, static_dir=tmp_path)
        await bare.start()
        try:
            async with aiohttp.ClientSession() as session, session.get(bare.url) as r:
                text = await r.text()
                assert r.status == 503
                assert "not built" in text and "pas construit" in text
        finally:
            await bare.stop()

    run(scenario())


@pytest.mark.slow
def test_twenty_clients_for_ten_seconds_miss_under_one_percent(tmp_path: Path) -> None:
    async def scenario() -> tuple[int, int, list[int]]:
        async with serving(tmp_path) as server:
            twin = server.twin
            counts = [0] * 20

            async def client(k: int) -> None:
                async with connect(server.robot_url) as ws:
                    async for _ in ws:
                        counts[k] += 1
                        await ws.send(json.dumps({"vref": 5, "xiref": 10}))

            tasks = [asyncio.create_task(client(k)) for k in range(20)]
            await asyncio.sleep(0.5)
            m0, t0 = twin.stats.missed, twin.stats.ticks
            await asyncio.sleep(10.0)
            missed, ticks = twin.stats.missed - m0, twin.stats.ticks - t0
            summary.append(twin.stats.summary())
            for task in tasks:
                task.cancel()
            return missed, ticks, counts

    summary: list[str] = []
    missed, ticks, counts = run(scenario())
    # The issue's acceptance figure: under 1 % of the deadlines missed with 20 clients.
    assert ticks >= 990 and missed < 0.01 * ticks, (missed, ticks, summary)
    # Each client is served at 10 Hz: ~105 messages in 10.5 s (10 % margin).
    assert min(counts) >= 95, counts


def test_start_while_running_is_refused_and_a_fallen_robot_lies_still(tmp_path: Path) -> None:
    # Geeros.py only starts from its waiting loop: a second start is an error, not a start
    # kept for the next fall. Pushed over, the robot lies: its gyro reads its bias (not the
    # full scale), its tilt gravity alone (about 1 g), the motors get 0 V, its speed 0.
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await lift(c, 0.5)
            reply = await c.send({"type": "start"})
            assert reply["type"] == "error" and "already running" in reply["message"], reply
            await c.ok({"type": "push", "direction": "forward", "force": 15.0})
            assert await c.wait_for(lambda s: s["fallen"] and abs(s["theta"]) > 1.5, 5.0)
            await asyncio.sleep(1.5)  # lying: the 5 Hz filters have settled
            msg: dict[str, str] = {}
            async with connect(server.robot_url) as ws:
                async for text in ws:
                    msg = check_robot_message(str(text))
                    break
            assert abs(float(msg["omega"])) < 0.2  # the bias (2.5 deg/s std), not 4.363
            assert 0.85 < float(msg["thetames"]) < 1.15  # on its face: +1 g plus the offset
            assert msg["commandeDroit"] == msg["commandeGauche"] == "0.00"
            assert float(msg["Vitesse longitudinale"]) == 0.0
            assert not c.last["running"]
            # The twin's start lifts it: upright and balancing again.
            await lift(c, 1.0)
            assert abs(c.last["theta"]) < 0.1

    run(scenario())


def test_shared_socket_flag_quirk_when_asked(tmp_path: Path) -> None:
    # Geeros.py keeps one socketOK flag for every client: open() sets it, on_close() clears
    # it, and each client's 100 ms sender writes only while it is set. With the option, one
    # client leaving silences the others until someone connects again.
    async def count(ws: Any, seconds: float) -> int:
        n = 0
        with contextlib.suppress(TimeoutError):
            async with asyncio.timeout(seconds):
                async for _ in ws:
                    n += 1
        return n

    async def scenario() -> None:
        cat = catalogue()
        twin = TwinProcess(cat.factory, TwinSettings(), record_dir=tmp_path / "recordings")
        server = TwinServer(twin, cat.controllers, cat.presets, cat.scenarios, port=0,
                            shared_socket_flag=True)  # fmt: skip
        await server.start()
        try:
            async with connect(server.robot_url) as b:
                async with connect(server.robot_url):  # a second client, a
                    assert await count(b, 0.5) >= 3
                await asyncio.sleep(0.2)  # a has closed: the flag is down for b too
                await count(b, 0.15)  # drain what was queued before the close
                assert await count(b, 0.6) == 0
                async with connect(server.robot_url):
                    assert await count(b, 0.5) >= 3  # a new client raised the flag
        finally:
            await server.stop()

    run(scenario())
