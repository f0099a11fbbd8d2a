#!/usr/bin/env python3
"""Soak test of the live twin: N robot-protocol clients for D seconds, missed deadlines.

Starts ``python -m geeros serve`` on a free port (a separate process, as deployed),
connects ``--clients`` WebSocket clients to ``/ws`` that each read every message and
answer with a set-point, as MyViz does at 10 Hz, plus one ``/twin`` cockpit client that
reads the twin's own ``missed`` and ``ticks`` counters. Prints the missed deadlines over
the soak window, the ticks, the percentage, and the messages each client received.

    .venv/bin/python benchmarks/soak_twin.py [--clients 20] [--duration 60] [--json]

Exit code 0 when missed < 1 % of ticks and every client was served at >= 9 Hz, else 1.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from websockets.asyncio.client import connect

REPO = Path(__file__).resolve().parents[1]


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


async def soak(port: int, clients: int, duration: float) -> dict[str, Any]:
    base = f"ws://127.0.0.1:{port}"
    counts = [0] * clients
    stop = asyncio.Event()

    async def client(k: int) -> None:
        async with connect(f"{base}/ws") as ws:
            async for _ in ws:
                counts[k] += 1
                if stop.is_set():
                    return
                await ws.send(json.dumps({"vref": 5, "xiref": 10 if k % 2 else -10}))

    tasks = [asyncio.create_task(client(k)) for k in range(clients)]
    await asyncio.sleep(1.0)  # everyone connected
    before = await latest_state(f"{base}/twin")
    c0 = list(counts)
    t0 = time.monotonic()
    await asyncio.sleep(duration)
    after = await latest_state(f"{base}/twin")
    elapsed = time.monotonic() - t0
    received = [c - b for c, b in zip(counts, c0, strict=True)]
    stop.set()
    await asyncio.wait(tasks, timeout=2.0)
    for task in tasks:
        task.cancel()
    missed = after["missed"] - before["missed"]
    ticks = after["ticks"] - before["ticks"]
    return {
        "clients": clients,
        "duration_s": round(elapsed, 2),
        "ticks": ticks,
        "missed": missed,
        "missed_percent": round(100.0 * missed / max(ticks, 1), 3),
        "min_rate_hz": round(min(received) / elapsed, 2),
        "max_rate_hz": round(max(received) / elapsed, 2),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--duration", type=float, default=60.0, help="soak window, s")
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    args = parser.parse_args(argv)

    port = free_port()
    env = dict(os.environ, GEEROS_LANG="en")
    server = subprocess.Popen(
        [sys.executable, "-m", "geeros", "serve", "--port", str(port), "--log-level", "info"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert server.stdout is not None
        line = server.stdout.readline()  # "Cockpit: http://..." once listening
        if not line.startswith("Cockpit"):
            print(f"the server did not start: {line!r}", file=sys.stderr)
            return 1
        result = asyncio.run(soak(port, args.clients, args.duration))
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
    if args.json:
        print(json.dumps(result))
    else:
        print(f"clients: {result['clients']}, window: {result['duration_s']} s")
        print(f"missed deadlines: {result['missed']} / {result['ticks']} ticks "
              f"= {result['missed_percent']} %")  # fmt: skip
        print(f"messages per client: {result['min_rate_hz']}-{result['max_rate_hz']} Hz")
    ok = result["missed_percent"] < 1.0 and result["min_rate_hz"] >= 9.0
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
