"""Every lab program through real WebSocket clients (``/ws`` as MyViz speaks it, ``/twin``).

Real time: each program starts with its 5 s start-up wait, so each test lasts 10-15 s.
The formats, keys and periods are those of :data:`geeros.robot_programs.PROGRAMS`
(``shared/reference/lab-programs.md``); ``tests/test_programs.py`` checks the same
programs in process against the model.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import logging
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from websockets.asyncio.client import connect

from geeros.labs import frequency_response, measured_bode_point
from geeros.params import preset
from geeros.robot_programs import PROGRAMS
from tests.test_server_live import cockpit, run, serving

pytestmark = pytest.mark.filterwarnings("ignore::geeros.params.RigidBodyWarning")


class Dashboard:
    """A MyViz-like client: sends its variables as strings plus ``_crc`` every period,
    records every message received with its arrival time."""

    def __init__(self, ws: Any, period_s: float = 0.1) -> None:
        self.ws = ws
        self.period_s = period_s
        self.values: dict[str, Any] = {}
        self.sending = True
        self.received: list[tuple[float, dict[str, str]]] = []
        self.tasks = [asyncio.create_task(self._read()), asyncio.create_task(self._send())]

    async def _read(self) -> None:
        async for text in self.ws:
            self.received.append((time.monotonic(), json.loads(text)))

    async def _send(self) -> None:
        while True:
            if self.sending:
                await self.ws.send(json.dumps({**self.values, "_crc": 0}))
            await asyncio.sleep(self.period_s)

    def close(self) -> None:
        for task in self.tasks:
            task.cancel()

    def rows(self, since: float = 0.0) -> list[dict[str, str]]:
        return [m for t, m in self.received if t >= since]

    async def wait_control(self, timeout: float = 12.0) -> None:
        """Until the program's start-up wait is over (Temps restarts near 0)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            temps = [float(m["Temps"]) for _, m in self.received[-40:]]
            if len(temps) > 2 and any(b < a for a, b in itertools.pairwise(temps)):
                return
            await asyncio.sleep(0.05)
        raise AssertionError("the program's start-up wait did not end")


def check_format(program: str, rows: list[dict[str, str]]) -> None:
    info = PROGRAMS[program]
    assert rows
    for row in rows:
        assert list(row) == [k.key for k in info.sent]
        for spec in info.sent:
            assert re.fullmatch(rf"-?\d+\.\d{{{spec.decimals}}}", row[spec.key]), (spec, row)


def check_period(program: str, dash: Dashboard, t_from: float, t_to: float) -> None:
    # The program's timer: messages every send period, and Temps advancing by as much.
    period = PROGRAMS[program].send_period_s
    times = [t for t, _ in dash.received if t_from <= t <= t_to]
    gaps = np.diff(times)
    assert np.median(gaps) == pytest.approx(period, rel=0.15), gaps
    temps = [float(m["Temps"]) for t, m in dash.received if t_from <= t <= t_to]
    steps = np.diff(temps)
    steps = steps[steps > 0]  # across the end of the wait Temps restarts
    assert np.median(steps) == pytest.approx(period, abs=0.006)


def test_tension_through_ws_keys_period_bode_point_timeout_and_logs(
    tmp_path: Path, caplog: Any
) -> None:
    f = 1.0

    async def scenario() -> None:
        async with serving(tmp_path, program="tension") as server:
            async with connect(server.robot_url) as ws:
                dash = Dashboard(ws)
                # MyViz's first messages: null for variables no widget has set yet.
                dash.values = {"typeSignal": None, "offset": None, "amplitude": None,
                               "frequence": None, "moteurint": None, "vref": "10"}  # fmt: skip
                await asyncio.sleep(0.5)
                dash.values = {"typeSignal": "1", "offset": "0", "amplitude": "3",
                               "frequence": f"{f}", "moteurint": "0", "vref": "10"}  # fmt: skip
                t0 = time.monotonic()
                await dash.wait_control()
                await asyncio.sleep(1.0 + 4.0 / f)  # settling, then 4 periods
                t1 = time.monotonic()
                rows = dash.rows()
                check_format("tension", rows)
                check_period("tension", dash, t0, t1)
                # One Bode point from the strings received.
                measured = measured_bode_point(rows, f, skip_s=1.0)
                theory = frequency_response(preset(), [f])[0]
                assert measured.gain == pytest.approx(theory.gain, rel=0.02)
                assert measured.phase_deg == pytest.approx(theory.phase_deg, abs=3.0)
                # Timeout: 2 s without a message, the motor at 0 V; Consigne still shown.
                dash.sending = False
                await asyncio.sleep(2.6)
                last = dash.rows()[-5:]
                assert all(abs(float(r["omegaDroit"])) < 0.2 for r in last), last
                assert any(abs(float(r["Consigne"])) > 0.5 for r in dash.rows()[-30:])
                dash.close()

    with caplog.at_level(logging.WARNING, logger="geeros.server"):
        run(scenario())
    logged = [r.getMessage() for r in caplog.records]
    # vref is Geeros.py's key: one line for the connection, not one per message (~100).
    assert sum("'vref'" in m for m in logged) == 1, logged
    assert not any("_crc" in m for m in logged)


@pytest.mark.parametrize(
    ("program", "command", "key", "expected"),
    [
        ("vitesse", {"typeSignal": "0", "offset": "5", "amplitude": "0", "frequence": "0",
                     "Kp": "0.25", "Ki": "5", "Kd": "0", "moteurint": "2"},
         "omegaGauche", 5.0),
        ("boules", {"vref": "20", "xiref": "0", "servoref": "45", "Kp2ref": "1",
                    "Ki2ref": "1", "Kd2ref": "1", "Kpxi2ref": "1", "Kixi2ref": "1",
                    "Kdxi2ref": "1"}, "Vitesse longitudinale", 0.20),
        ("angle", {"vref": "0", "psiref": "20", "Kp": "2", "Ki": "0", "Kd": "0",
                   "ximax": "100", "Kpv": "0", "Kiv": "2", "Kdv": "0"}, "Angle", 20.0),
    ],
)  # fmt: skip
def test_each_program_through_ws(program: str, command: dict[str, str], key: str,
                                 expected: float, tmp_path: Path) -> None:  # fmt: skip
    async def scenario() -> None:
        async with serving(tmp_path, program=program) as server:
            async with cockpit(server) as c, connect(server.robot_url) as ws:
                period = PROGRAMS[program].dashboard_period_s
                dash = Dashboard(ws, period)
                dash.values = command
                t0 = time.monotonic()
                await dash.wait_control()
                if program == "angle":  # balancing: lift it (the cockpit's start)
                    await c.ok({"type": "start"})
                await asyncio.sleep(3.5)
                t1 = time.monotonic()
                check_format(program, dash.rows())
                check_period(program, dash, t0, t1)
                tail = [float(r[key]) for r in dash.rows()[-5:]]
                tol = 0.1 * abs(expected)
                assert all(abs(v - expected) < tol for v in tail), (key, tail)
                # The cockpit shows the program and its keys.
                assert c.hello is not None and c.hello["program"] == program
                assert c.last["program"] == program and key in c.last["values"]
                # Timeout: 2 s without a message zeroes the set-points.
                dash.sending = False
                await asyncio.sleep(2.6)
                last = dash.rows()[-1]
                zeroed = {"vitesse": "commandeGauche", "boules": "Consigne vitesse longitudinale",
                          "angle": "consigne_psi"}[program]  # fmt: skip
                if program == "vitesse":  # held at 0 rad/s: the voltage near 0 again
                    assert abs(float(last["omegaGauche"])) < 0.5, last
                else:
                    assert float(last[zeroed]) == 0.0, last
                dash.close()

    run(scenario())


def test_cockpit_switches_program_and_drives_it_with_the_programs_keys(tmp_path: Path) -> None:
    async def scenario() -> None:
        async with serving(tmp_path) as server, cockpit(server) as c:
            await c.wait_for(lambda s: True, 5.0)  # the hello comes first
            assert c.hello is not None and c.hello["program"] == "geeros"
            assert c.hello["geometry"] == {"W": preset().W, "R": preset().R}
            assert c.hello["yaw_sign"] == -1
            reply = await c.ok({"type": "program", "name": "tension"})
            assert reply["detail"]["program"] == "tension"
            await asyncio.sleep(0.3)
            assert c.hello["program"] == "tension"  # a new hello after the switch
            bad = await c.send({"type": "ws", "values": {"dance": 1}})
            assert bad["type"] == "error" and "dance" in bad["message"]
            await c.ok({"type": "ws", "values": {"offset": 2, "moteurint": 0}})
            assert await c.wait_for(lambda s: s["values"].get("Consigne") == 2.0, 8.0)
            unknown = await c.send({"type": "program", "name": "dance"})
            assert unknown["type"] == "error" and "tension" in unknown["message"]

    run(scenario())
