#!/usr/bin/env python3
"""A client that floods the twin: valid and invalid messages as fast as it can.

Its own process (so that it loads the machine as a hostile client would, not the
server's event loop), used by ``benchmarks/soak_twin.py --flood`` and
``tests/test_server_hardening.py``. Sends on ``/ws`` (the robot's protocol) or ``/twin``
(the cockpit channel) for the given time without reading anything back, then prints one
JSON line: the messages sent and the seconds it took.

    .venv/bin/python benchmarks/flood_client.py ws://127.0.0.1:9090/ws 20
    .venv/bin/python benchmarks/flood_client.py ws://127.0.0.1:9090/twin 20
"""

from __future__ import annotations

import argparse
import contextlib
import json
import socket
import threading
import time

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

#: Valid drive messages and the kinds of invalid ones of issue 10, for each channel.
ROBOT_MESSAGES = [
    *(json.dumps({"vref": 10, "xiref": k}) for k in range(5)),
    '{"vref": 2', "vref=20", '{"vref": "fast"}', '{"vref": NaN}', "[20, 30]",
    '{"nonsense": 1}', '{"vref": true}', "", '{"vref": ' + "9" * 400 + "}",
]  # fmt: skip
TWIN_MESSAGES = [
    json.dumps({"v": 1, "type": "push", "direction": "forward", "force": 0.01, "duration": 1}),
    json.dumps({"v": 1, "type": "drive", "vref": 5, "xiref": 0}),
    '{"v": 1, "type": "fly"}', "not json", '{"v": 1, "type": "replay", "path": "\\u0000"}',
    '{"v": 1, "type": "gains", "Kp2": ' + "9" * 400 + "}",
]  # fmt: skip


def flood(url: str, seconds: float) -> dict[str, float]:
    """Send for ``seconds``; the count sent and the time taken."""
    messages = TWIN_MESSAGES if url.rstrip("/").endswith("/twin") else ROBOT_MESSAGES
    sent = 0
    with connect(url, close_timeout=1.0, max_size=None) as ws:
        t0 = time.monotonic()
        t_end = t0 + seconds
        # A send blocks while the server does not read (it stops reading a flooding
        # connection): at the end, cut the connection rather than wait for it.
        cut = threading.Timer(seconds + 0.2, lambda: ws.socket.shutdown(socket.SHUT_RDWR))
        cut.start()
        with contextlib.suppress(OSError, ConnectionClosed):
            while time.monotonic() < t_end:
                ws.send(messages[sent % len(messages)])
                sent += 1
        elapsed = time.monotonic() - t0
        cut.cancel()
    return {"sent": sent, "seconds": round(elapsed, 3), "rate_per_s": round(sent / elapsed)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("url")
    parser.add_argument("seconds", type=float)
    args = parser.parse_args()
    print(json.dumps(flood(args.url, args.seconds)), flush=True)


if __name__ == "__main__":
    main()
