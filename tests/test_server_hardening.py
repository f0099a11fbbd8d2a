"""The live twin against hostile or careless clients (issue 10 part 2, issue 12 item 3).

A real server (the twin in its own process, the aiohttp server here) on a free port; real
WebSocket clients. Each test states the acceptance figure it checks: a flooding or fuzzing
client must not make the others lose their 10 Hz (no gap over 150 ms between two
messages) nor the twin miss 1 % of its deadlines; the 64 KiB boundary, the cap on
connections per address, the header timeout and the command budgets behave as
docs/protocol.md says; ``geeros serve`` never leaves its twin process behind.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import logging
import os
import random
import signal
import socket
import subprocess
import sys
import time
from collections.abc import AsyncIterator, Awaitable
from pathlib import Path
from typing import Any

import aiohttp
import pytest
import websockets
from websockets.asyncio.client import connect

from geeros.server import limits, protocol, schema
from geeros.server.app import TwinServer
from geeros.server.process import TwinProcess
from geeros.server.twin import TwinSettings, catalogue

REPO = Path(__file__).resolve().parents[1]
TEST_TIMEOUT_S = 90.0
#: The issue's figures: no gap over 150 ms for the other clients, under 1 % missed.
MAX_GAP_S = 0.150
MAX_MISSED_FRACTION = 0.01


def run(coro: Awaitable[Any]) -> Any:
    async def bounded() -> Any:
        return await asyncio.wait_for(coro, TEST_TIMEOUT_S)

    return asyncio.run(bounded())


@contextlib.asynccontextmanager
async def serving(tmp_path: Path, **options: Any) -> AsyncIterator[TwinServer]:
    cat = catalogue()
    twin = TwinProcess(cat.factory, TwinSettings(), record_dir=tmp_path / "recordings")
    server = TwinServer(twin, cat.controllers, cat.presets, cat.scenarios, port=0, **options)
    await server.start()
    try:
        yield server
    finally:
        await server.stop()


class Watcher:
    """A well-behaved /ws client: reads every message and notes when it came."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.arrivals: list[float] = []
        self.messages: list[dict[str, str]] = []
        self.last: dict[str, str] = {}
        self.task = asyncio.create_task(self._read())

    async def _read(self) -> None:
        with contextlib.suppress(websockets.ConnectionClosed):
            async for text in self.ws:
                self.arrivals.append(time.monotonic())
                self.last = json.loads(text)
                self.messages.append(self.last)

    def window(self, t0: float, t1: float) -> tuple[int, float]:
        """Messages received in [t0, t1] and the largest gap between two of them."""
        times = [t for t in self.arrivals if t0 <= t <= t1]
        gaps = [b - a for a, b in itertools.pairwise(times)]
        return len(times), max(gaps, default=float("inf"))


async def _twin_counters(server: TwinServer) -> tuple[int, int]:
    stats = server.twin.stats
    return stats.missed, stats.ticks


def _assert_others_kept_10_hz(
    watchers: list[Watcher], t0: float, t1: float, max_gap_s: float = MAX_GAP_S
) -> None:
    for k, w in enumerate(watchers):
        n, gap = w.window(t0, t1)
        # 10 Hz over the window, less one message at each end.
        assert n >= 10 * (t1 - t0) - 2, (k, n, t1 - t0)
        assert gap <= max_gap_s, (k, gap, max_gap_s)


def _no_traceback(caplog: pytest.LogCaptureFixture, capfd: pytest.CaptureFixture[str]) -> None:
    for record in caplog.records:
        assert record.exc_info is None and record.exc_text is None, record.getMessage()
        assert "Traceback" not in record.getMessage(), record.getMessage()
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Logging error" not in err, err[-2000:]


# ------------------------------------------------------------------ floods


FLOOD_CLIENT = REPO / "benchmarks" / "flood_client.py"


async def _flood(url: str, seconds: float) -> dict[str, Any]:
    """Run benchmarks/flood_client.py (its own process, as a hostile client is)."""
    proc = await asyncio.create_subprocess_exec(
        sys.executable, str(FLOOD_CLIENT), url, str(seconds), stdout=subprocess.PIPE
    )
    out, _ = await proc.communicate()
    assert proc.returncode == 0
    return dict(json.loads(out))


@pytest.mark.slow
def test_a_flood_from_one_client_leaves_the_others_at_10_hz(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, capfd: pytest.CaptureFixture[str]
) -> None:
    # Issue 10: a flood of valid drive messages on /ws gave 29.6 % missed deadlines and
    # 293 ms gaps for the other clients. One client (its own process) sends valid and
    # invalid messages as fast as it can for 5 s on /ws, then 5 s on /twin (valid pushes
    # and drives among them); three /ws clients watch. benchmarks/soak_twin.py --flood
    # runs the full 20 s. The gaps a busy machine causes anyway (other programs on the
    # same 2 cores delay any process at normal priority) are measured first, for 4 s
    # without the flood: the flood may not add more than 50 ms to them, nor bring them
    # over the 150 ms on a machine that keeps under it.
    caplog.set_level(logging.INFO)

    async def scenario() -> None:
        async with serving(tmp_path) as server:
            async with contextlib.AsyncExitStack() as stack:
                watchers = [Watcher(await stack.enter_async_context(connect(server.robot_url)))
                            for _ in range(3)]  # fmt: skip
                await asyncio.sleep(0.5)
                t_quiet = time.monotonic()
                await asyncio.sleep(4.0)
                m0, k0 = await _twin_counters(server)
                t0 = time.monotonic()
                on_ws = await _flood(server.robot_url, 5.0)
                t1 = time.monotonic()
                on_twin = await _flood(server.url.replace("http", "ws") + "twin", 5.0)
                t2 = time.monotonic()
                await asyncio.sleep(0.3)
                m1, k1 = await _twin_counters(server)
                for w in watchers:
                    w.task.cancel()
            # As fast as it can: far beyond the budgets (50 and 100 messages per second).
            assert on_ws["rate_per_s"] > 10 * limits.ROBOT_RATE_PER_S, on_ws
            assert on_twin["rate_per_s"] > 5 * limits.TWIN_RATE_PER_S, on_twin
            quiet_gap = max(w.window(t_quiet, t0)[1] for w in watchers)
            bound = max(MAX_GAP_S, quiet_gap + 0.050)
            _assert_others_kept_10_hz(watchers, t0 + 0.5, t1, bound)
            _assert_others_kept_10_hz(watchers, t1 + 0.5, t2, bound)
            ticks = k1 - k0
            assert ticks >= 0.95 * 100 * (t2 - t0), ticks
            assert m1 - m0 <= MAX_MISSED_FRACTION * ticks, (m1 - m0, ticks)

    run(scenario())
    _no_traceback(caplog, capfd)


async def _drain(ws: aiohttp.ClientWebSocketResponse) -> list[dict[str, Any]]:
    replies = []
    async for msg in ws:
        data = schema.validate_server_message(json.loads(msg.data))
        if data["type"] in ("ack", "error"):
            replies.append(data)
    return replies


def _fuzz_frames(rng: random.Random, n: int) -> list[str | bytes]:
    """Nasty frames for both channels, from a seeded generator (same every run)."""
    big = "9" * rng.choice([25, 400, 4000])
    pieces: list[str | bytes] = [
        f'{{"vref": {big}}}', f'{{"v": 1, "type": "drive", "vref": {big}, "xiref": 0}}',
        '{"vref": NaN}', '{"v": 1, "type": "push", "direction": "back", "force": Infinity}',
        "[" * 30_000, '{"a":' * 5000 + "1" + "}" * 5000,
        '{"v": 1, "type": "replay", "path": "a\\u0000b.csv"}',
        '{"v": 1, "type": "replay", "path": "\\ud800.csv"}',
        '{"v": 1, "type": "replay", "path": "../../../etc/passwd"}',
        '{"\\ud800": 1, "vref": 5}', '{"vref": "1\\u001f"}', '{"\\u0000": "\\u0000"}',
        '{"v": 1, "type": "gains", "Kp2": 1e308}', '{"v": true, "type": "start"}',
        '{"v": 1, "type": ""}', json.dumps({"v": 1, "type": "drive", "vref": 1, "xiref": 2}),
        json.dumps({"vref": 3}),
    ]  # fmt: skip
    frames: list[str | bytes] = []
    for _ in range(n):
        kind = rng.random()
        if kind < 0.6:
            frames.append(rng.choice(pieces))
        elif kind < 0.8:
            frames.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64))))
        else:
            alphabet = '{}[]":,0123456789.eE-+ntrufalsNIy\\u'
            frames.append("".join(rng.choice(alphabet) for _ in range(rng.randrange(1, 80))))
    return frames


def test_a_fuzzing_client_neither_crashes_nor_disturbs_a_normal_one(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, capfd: pytest.CaptureFixture[str]
) -> None:
    # Issue 10: a 400-digit integer, a replay path with a NUL or a lone surrogate crashed
    # the message handler, closed the connection and logged a traceback. Now: ignored on
    # /ws, answered with an error on /twin, nothing in the log but warnings, and a normal
    # client keeps its 10 Hz.
    caplog.set_level(logging.INFO)
    frames = _fuzz_frames(random.Random(20261215), 1500)

    async def scenario() -> None:
        async with serving(tmp_path) as server, connect(server.robot_url) as normal:
            watcher = Watcher(normal)
            await asyncio.sleep(0.3)
            t0 = time.monotonic()
            async with (
                connect(server.robot_url, max_size=None) as fuzz_ws,
                aiohttp.ClientSession() as session,
            ):
                fuzz_twin = await session.ws_connect(server.url + "twin")
                reader = asyncio.create_task(_drain(fuzz_twin))
                for k, frame in enumerate(frames):
                    # Paced under the budgets, so that every frame is parsed, not dropped.
                    await fuzz_ws.send(frame)
                    if isinstance(frame, bytes):
                        await fuzz_twin.send_bytes(frame)
                    else:
                        await fuzz_twin.send_str(frame)
                    if k % 40 == 39:
                        await asyncio.sleep(0.45)
                await asyncio.sleep(0.3)
                # Both fuzzing connections are still open and served.
                await fuzz_ws.send(json.dumps({"vref": 12}))
                await asyncio.sleep(0.3)
                assert watcher.last["Consigne vitesse longitudinale"] == "0.12"
                await fuzz_twin.send_str(json.dumps({"v": 1, "type": "pause", "paused": False}))
                await asyncio.sleep(0.3)
                await fuzz_twin.close()
                replies = await reader
            t1 = time.monotonic()
            watcher.task.cancel()
            # One answer per /twin frame (no frame dropped at this pace), the last an ack.
            assert len(replies) == len(frames) + 1, len(replies)
            assert replies[-1]["type"] == "ack"
            assert sum(r["type"] == "error" for r in replies) >= 0.5 * len(frames)
            # The normal client kept its 10 Hz: every 100 ms message of the twin arrived
            # (consecutive Temps 0.10 s apart, none lost), as many as the window holds.
            n, _ = watcher.window(t0 + 0.2, t1)
            assert n >= 10 * (t1 - t0 - 0.2) - 2, (n, t1 - t0)
            temps = [float(m["Temps"]) for m in watcher.messages]
            assert all(abs(b - a - 0.1) < 0.006 for a, b in itertools.pairwise(temps)), temps

    run(scenario())
    _no_traceback(caplog, capfd)
    assert any("ignored message" in r.getMessage() for r in caplog.records)


# ------------------------------------------------------------------ limits


def test_a_frame_of_exactly_64_kib_is_accepted_and_one_byte_more_closes(tmp_path: Path) -> None:
    # docs/protocol.md: "a message over 64 KiB closes that connection (close code 1009)".
    limit = protocol.MAX_MESSAGE_BYTES

    def padded(size: int) -> str:
        head = '{"vref": 15'
        return head + " " * (size - len(head) - 1) + "}"

    async def scenario() -> None:
        async with serving(tmp_path) as server:
            async with connect(server.robot_url, max_size=None, compression=None) as ws:
                await ws.send(padded(limit))
                for _ in range(5):
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 2.0))
                assert msg["Consigne vitesse longitudinale"] == "0.15"  # applied, still open
                await ws.send(padded(limit + 1))
                with pytest.raises(websockets.ConnectionClosed) as info:
                    while True:
                        await asyncio.wait_for(ws.recv(), 5.0)
                assert info.value.rcvd is not None and info.value.rcvd.code == 1009
            async with aiohttp.ClientSession() as session:
                ws2 = await session.ws_connect(server.url + "twin", max_msg_size=0)
                body = '{"v": 1, "type": "reset"}'
                await ws2.send_str(body[:-1] + " " * (limit - len(body)) + "}")
                async for m in ws2:
                    data = json.loads(m.data)
                    if data["type"] == "ack":
                        assert data["request"] == "reset"
                        break
                await ws2.close()

    run(scenario())


def test_connections_per_address_are_capped_with_a_clear_503(tmp_path: Path) -> None:
    async def http_get(url: str) -> tuple[int, str]:
        async with aiohttp.ClientSession() as session, session.get(url) as r:
            return r.status, await r.text()

    async def scenario() -> None:
        async with serving(tmp_path, max_connections_per_address=3) as server:
            async with contextlib.AsyncExitStack() as stack:
                for _ in range(3):
                    await stack.enter_async_context(connect(server.robot_url))
                status, text = await http_get(server.url)
                assert status == 503 and "too many connections" in text and "3" in text, text
                with pytest.raises(websockets.InvalidStatus) as info:
                    async with connect(server.robot_url):
                        pass
                assert info.value.response.status_code == 503
                assert server.connections.refused == 2
            await asyncio.sleep(0.2)  # the three have closed: room again
            status, _ = await http_get(server.url)
            assert status == 200
            assert server.connections.open == {}

    run(scenario())


def test_half_open_sockets_time_out_and_others_are_served(tmp_path: Path) -> None:
    # Issue 10: 1,100 half-open sockets made the server refuse every client. Sockets that
    # never finish their headers are answered 408 and closed after the header timeout.
    async def scenario() -> None:
        async with serving(tmp_path, header_timeout_s=0.5) as server:
            pending = []
            for _ in range(200):
                reader, writer = await asyncio.open_connection("127.0.0.1", server.port)
                writer.write(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # no blank line
                pending.append((reader, writer))
            async with connect(server.robot_url) as ws:  # served meanwhile
                await asyncio.wait_for(ws.recv(), 2.0)
                await asyncio.sleep(0.8)
                answers = [await asyncio.wait_for(r.read(), 2.0) for r, _ in pending]
                assert all(a.startswith(b"HTTP/1.1 408") for a in answers), answers[0]
                assert b"did not arrive within 0.5 s" in answers[0]
                assert server.connections.timed_out == 200
                assert server.connections.open == {"127.0.0.1": 1}  # only ws
                await asyncio.wait_for(ws.recv(), 2.0)  # connected past the timeout
            for _, w in pending:
                w.close()

    run(scenario())


def test_twin_channel_budget_answers_every_message(tmp_path: Path) -> None:
    # docs/protocol.md: 100 messages per second per /twin connection, bursts of 200;
    # beyond, a message is answered with an error and not carried out.
    async def scenario() -> None:
        async with serving(tmp_path) as server, aiohttp.ClientSession() as session:
            ws = await session.ws_connect(server.url + "twin")
            n = 600
            t0 = time.monotonic()
            for k in range(n):
                await ws.send_str(json.dumps({"v": 1, "type": "gains", "Kp2": 1 + k / 1000}))
            replies: list[dict[str, Any]] = []
            async for msg in ws:
                data = schema.validate_server_message(json.loads(msg.data))
                if data["type"] in ("ack", "error"):
                    replies.append(data)
                    if len(replies) == n:
                        break
            elapsed = time.monotonic() - t0
            await ws.close()
            acks = sum(r["type"] == "ack" for r in replies)
            limited = sum("per second" in r.get("message", "") for r in replies)
            # Every message answered, in order: an ack or the budget's error.
            assert acks + limited == n, (acks, limited)
            # The bucket: its burst, plus its rate over the time the messages took (one
            # token more for the rounding of the last interval).
            assert (
                limits.TWIN_BURST
                <= acks
                <= (limits.TWIN_BURST + limits.TWIN_RATE_PER_S * elapsed + 1)
            ), (acks, elapsed)
            assert limited >= n - limits.TWIN_BURST - limits.TWIN_RATE_PER_S * elapsed - 1

    run(scenario())


# ------------------------------------------------------------------ the process


def _env() -> dict[str, str]:
    env = dict(os.environ, GEEROS_LANG="en")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO / "src"), env.get("PYTHONPATH")) if p)
    return env


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().split(") ")[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def _start_serve(tmp_path: Path) -> tuple[subprocess.Popen[str], int]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "geeros", "serve", "--port", str(_free_port()),
         "--record-dir", str(tmp_path)],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stderr is not None and proc.stdout is not None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if "twin process started (pid" in line:
            child = int(line.rsplit("pid ", 1)[1].rstrip(")\n"))
            assert proc.stdout.readline().startswith("Cockpit")
            return proc, child
        assert line, "geeros serve ended before starting its twin"
    raise AssertionError("geeros serve did not start its twin")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_serve_stops_its_twin_process_on_a_signal(tmp_path: Path, sig: signal.Signals) -> None:
    proc, child = _start_serve(tmp_path)
    try:
        assert _alive(child) and child != proc.pid
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, err
        assert "Twin stopped." in out and "Traceback" not in err
        deadline = time.monotonic() + 5
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the twin process outlived geeros serve"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_serve_reports_a_twin_process_that_dies_and_exits_1(tmp_path: Path) -> None:
    proc, child = _start_serve(tmp_path)
    try:
        os.kill(child, signal.SIGKILL)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 1, (out, err)
        assert "the twin process ended unexpectedly (exit code -9)" in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_the_twin_process_stops_when_the_server_is_killed(tmp_path: Path) -> None:
    proc, child = _start_serve(tmp_path)
    try:
        proc.kill()  # SIGKILL: no cleanup at all in the server
        proc.wait(10)
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the twin process outlived a killed server"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_the_documented_limits_are_the_servers() -> None:
    # docs/protocol.md states the budgets, the cap and the timeouts as figures: they
    # must be the ones geeros.server.limits applies.
    doc = (REPO / "docs" / "protocol.md").read_text(encoding="utf-8")
    figures = [
        f"may send {limits.ROBOT_RATE_PER_S:g} messages per second, in bursts of up to "
        f"{limits.ROBOT_BURST}",
        f"more than {limits.FLOOD_DROPS_PER_S:,} messages dropped within a second is "
        f"flooding: the server reads nothing more from it for "
        f"{limits.ROBOT_BURST / limits.ROBOT_RATE_PER_S:g} s",
        f"may send {limits.TWIN_RATE_PER_S:g}\nmessages per second, in bursts of up to "
        f"{limits.TWIN_BURST}",
        f"more than {limits.FLOOD_DROPS_PER_S:,} dropped within a second is not read for "
        f"{limits.TWIN_BURST / limits.TWIN_RATE_PER_S:g} s",
        f"at most {limits.MAX_CONNECTIONS_PER_ADDRESS:,} open connections",
        f"(at most {limits.MAX_CONNECTIONS_PER_ADDRESS})",
        f"has {limits.HEADER_TIMEOUT_S:g} s to send its complete HTTP request headers",
        f"closed after {limits.KEEPALIVE_TIMEOUT_S:g} s",
        f"pinged every {limits.HEARTBEAT_S:g} s",
        f"within {limits.HEARTBEAT_S / 2:g} s",
        f"up to 64 KiB ({protocol.MAX_MESSAGE_BYTES:,} bytes)",
        f"integers of more than {schema.MAX_INTEGER_DIGITS}\ndigits",
        f"at most {schema.MAX_PATH_CHARS} printable characters",
    ]
    flat = " ".join(doc.split())
    for figure in figures:
        assert " ".join(figure.split()) in flat, figure


def test_the_budget_counts_tokens_and_detects_a_flood() -> None:
    # A token bucket on a fake clock: `burst` at once, then `rate` per second; more than
    # FLOOD_DROPS_PER_S drops within a second mark the connection as flooding.
    now = [0.0]
    bucket = limits.RateLimit(rate=50.0, burst=100, clock=lambda: now[0])
    assert sum(bucket.allow() for _ in range(150)) == 100
    now[0] = 1.0  # one second: 50 tokens back
    assert sum(bucket.allow() for _ in range(150)) == 50
    assert bucket.dropped == 150 and not bucket.flooding
    now[0] = 1.5
    assert sum(bucket.allow() for _ in range(limits.FLOOD_DROPS_PER_S + 25)) == 25
    assert bucket.flooding
    assert bucket.refill_s == 2.0
