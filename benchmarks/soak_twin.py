#!/usr/bin/env python3
"""Soak test of the live twin: N robot-protocol clients for D seconds, missed deadlines.

Starts ``python -m geeros serve`` on a free port (a separate process, as deployed; the
twin's loop runs in a process of its own under it), connects ``--clients`` WebSocket
clients to ``/ws`` that each read every message and answer with a set-point, as MyViz
does at 10 Hz, plus one ``/twin`` cockpit client that reads the twin's own ``missed`` and
``ticks`` counters. Options add the loads of issue 10 and issue 12:

* ``--browser``: the cockpit page open in headless Chromium (``/usr/bin/chromium``, the
  flags of ``web/e2e/cockpit.e2e.mjs``) for the whole window, rendering its plots at
  50 Hz on the same cores (issue 12's target: under 0.5 % missed over 60 s).
* ``--flood S``: during the first S seconds of the window, one more client
  (``benchmarks/flood_client.py``, its own process) sends valid and invalid messages on
  ``/ws`` as fast as it can (issue 10's target: the others keep 10 Hz with no gap over
  150 ms, under 1 % missed).

Prints the missed deadlines over the window, the ticks, the percentage, the messages
each client received per second and the largest gap between two of them (during the
flood too, with ``--flood``).

    .venv/bin/python benchmarks/soak_twin.py [--clients 20] [--duration 60] [--browser]
        [--flood 20] [--json]

Exit code 0 when the targets hold (missed < 0.5 % with ``--browser``, else < 1 %; every
client served at >= 9 Hz; with ``--flood``, no gap over 150 ms during the flood), else 1.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import itertools
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from websockets.asyncio.client import connect

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--window-size=1440,900"]  # fmt: skip
FLOOD_CLIENT = REPO / "benchmarks" / "flood_client.py"
MAX_GAP_S = 0.150


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


async def latest_state(url: str) -> dict[str, Any]:
    async with connect(url) as ws:
        while True:
            msg = json.loads(await ws.recv())
            if msg["type"] == "state":
                return msg


def max_gap(times: list[float], t0: float, t1: float) -> float:
    inside = [t for t in times if t0 <= t <= t1]
    return max((b - a for a, b in itertools.pairwise(inside)), default=float("inf"))


async def soak(port: int, clients: int, duration: float, flood_s: float) -> dict[str, Any]:
    base = f"ws://127.0.0.1:{port}"
    arrivals: list[list[float]] = [[] for _ in range(clients)]
    stop = asyncio.Event()

    async def client(k: int) -> None:
        async with connect(f"{base}/ws") as ws:
            async for _ in ws:
                arrivals[k].append(time.monotonic())
                if stop.is_set():
                    return
                await ws.send(json.dumps({"vref": 5, "xiref": 10 if k % 2 else -10}))

    tasks = [asyncio.create_task(client(k)) for k in range(clients)]
    await asyncio.sleep(1.0)  # everyone connected
    before = await latest_state(f"{base}/twin")
    t0 = time.monotonic()
    flood: dict[str, Any] | None = None
    if flood_s > 0:
        proc = await asyncio.create_subprocess_exec(
            sys.executable, str(FLOOD_CLIENT), f"{base}/ws", str(flood_s),
            stdout=subprocess.PIPE,
        )  # fmt: skip
        out, _ = await proc.communicate()
        flood = json.loads(out) if proc.returncode == 0 else {"error": proc.returncode}
        t_flood_end = time.monotonic()
    await asyncio.sleep(max(0.0, t0 + duration - time.monotonic()))
    after = await latest_state(f"{base}/twin")
    t1 = time.monotonic()
    elapsed = t1 - t0
    stop.set()
    await asyncio.wait(tasks, timeout=2.0)
    for task in tasks:
        task.cancel()
    received = [sum(t0 <= t <= t1 for t in times) for times in arrivals]
    missed = after["missed"] - before["missed"]
    ticks = after["ticks"] - before["ticks"]
    result: dict[str, Any] = {
        "clients": clients,
        "duration_s": round(elapsed, 2),
        "ticks": ticks,
        "missed": missed,
        "missed_percent": round(100.0 * missed / max(ticks, 1), 3),
        "min_rate_hz": round(min(received) / elapsed, 2),
        "max_rate_hz": round(max(received) / elapsed, 2),
        "max_gap_ms": round(1e3 * max(max_gap(a, t0, t1) for a in arrivals), 1),
    }
    if flood is not None:
        result["flood"] = flood
        result["flood_max_gap_ms"] = round(
            1e3 * max(max_gap(a, t0 + 0.2, t_flood_end) for a in arrivals), 1
        )
    return result


def start_browser(url: str, profile: str) -> subprocess.Popen[bytes]:
    if not CHROMIUM.exists():
        raise SystemExit(f"--browser needs {CHROMIUM} (apt-get install chromium)")
    return subprocess.Popen(
        [str(CHROMIUM), *CHROMIUM_ARGS, f"--user-data-dir={profile}",
         "--remote-debugging-port=0", url],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip


def stop_process_group(proc: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--duration", type=float, default=60.0, help="soak window, s")
    parser.add_argument("--browser", action="store_true",
                        help="the cockpit open in headless Chromium meanwhile")  # fmt: skip
    parser.add_argument("--flood", type=float, default=0.0, metavar="S",
                        help="one client floods /ws for the first S s of the window")  # fmt: skip
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    args = parser.parse_args(argv)

    port = free_port()
    env = dict(os.environ, GEEROS_LANG="en")
    log = tempfile.NamedTemporaryFile(prefix="geeros-soak-", suffix=".log", delete=False)
    server = subprocess.Popen(
        [sys.executable, "-m", "geeros", "serve", "--port", str(port), "--log-level", "info"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=log, text=True,
    )  # fmt: skip
    browser = None
    profile = tempfile.mkdtemp(prefix="geeros-soak-chromium-")
    try:
        assert server.stdout is not None
        line = server.stdout.readline()  # "Cockpit: http://..." once listening
        if not line.startswith("Cockpit"):
            print(f"the server did not start: {line!r}", file=sys.stderr)
            return 1
        if args.browser:
            browser = start_browser(f"http://127.0.0.1:{port}/", profile)
            time.sleep(3.0)  # the page loaded and connected
        result = asyncio.run(soak(port, args.clients, args.duration, args.flood))
    finally:
        if browser is not None:
            stop_process_group(browser)
        shutil.rmtree(profile, ignore_errors=True)
        server.send_signal(signal.SIGINT)
        try:
            server.wait(15)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()
    server_log = Path(log.name).read_text(encoding="utf-8", errors="replace")
    Path(log.name).unlink()
    # The browser's page is a /twin client besides the soak's own two.
    result["browser_connected"] = args.browser and server_log.count("/twin 127.0.0.1 connected") > 2
    result["tracebacks_in_log"] = server_log.count("Traceback")
    if args.json:
        print(json.dumps(result))
    else:
        print(f"clients: {result['clients']}, window: {result['duration_s']} s"
              + (", cockpit in headless Chromium" if args.browser else ""))  # fmt: skip
        print(f"missed deadlines: {result['missed']} / {result['ticks']} ticks "
              f"= {result['missed_percent']} %")  # fmt: skip
        print(f"messages per client: {result['min_rate_hz']}-{result['max_rate_hz']} Hz, "
              f"largest gap {result['max_gap_ms']} ms")  # fmt: skip
        if "flood" in result:
            print(f"flood: {result['flood']}, largest gap meanwhile "
                  f"{result['flood_max_gap_ms']} ms")  # fmt: skip
        if args.browser:
            print(f"browser connected: {result['browser_connected']}")
    limit = 0.5 if args.browser else 1.0
    ok = (result["missed_percent"] < limit and result["min_rate_hz"] >= 9.0
          and result["tracebacks_in_log"] == 0
          and (not args.browser or result["browser_connected"])
          and result.get("flood_max_gap_ms", 0.0) <= 1e3 * MAX_GAP_S)  # fmt: skip
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
