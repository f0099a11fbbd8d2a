"""``geeros serve`` as a user runs it: a subprocess, its printed URLs, Ctrl-C, a busy port."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

from websockets.asyncio.client import connect

REPO = Path(__file__).resolve().parents[1]
START_TIMEOUT_S = 60.0  # the first start may compile the C kernels


def _env() -> dict[str, str]:
    env = dict(os.environ, GEEROS_LANG="en")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO / "src"), env.get("PYTHONPATH")) if p)
    return env


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_serve_prints_urls_serves_the_robot_protocol_and_stops_on_sigint(tmp_path: Path) -> None:
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "geeros", "serve", "--port", str(port),
         "--record-dir", str(tmp_path)],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        cockpit = proc.stdout.readline().strip()
        robot = proc.stdout.readline().strip()
        assert cockpit == f"Cockpit: http://127.0.0.1:{port}/", cockpit
        assert robot == f"Robot protocol: ws://127.0.0.1:{port}/ws", robot

        async def talk() -> dict[str, str]:
            async with connect(robot.split(": ", 1)[1]) as ws:
                await ws.send(json.dumps({"vref": 10}))
                for _ in range(5):
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 5.0))
                return msg

        msg = asyncio.run(talk())
        assert msg["Consigne vitesse longitudinale"] == "0.10"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    assert proc.returncode == 0, err
    assert "Twin stopped." in out
    assert "Traceback" not in err


def test_serve_on_a_busy_port_exits_2_with_a_clear_message(tmp_path: Path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = subprocess.run(
            [sys.executable, "-m", "geeros", "serve", "--port", str(port)],
            cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=START_TIMEOUT_S,
        )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert f"port {port}" in result.stderr and "in use" in result.stderr
    assert "Traceback" not in result.stderr


def test_serve_refuses_an_unknown_controller(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "geeros", "serve", "--controller", "pid9000"],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=START_TIMEOUT_S,
    )  # fmt: skip
    assert result.returncode == 2
    assert "pid9000" in result.stderr and "stock" in result.stderr


def test_serve_refuses_an_unknown_program_with_the_list_and_help_lists_them(
    tmp_path: Path,
) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "geeros", "serve", "--program", "dance"],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=START_TIMEOUT_S,
    )  # fmt: skip
    assert result.returncode == 2
    for name, maker in (("tension", "CommandeEnTension2.py"), ("angle", "AsservissementAngle.py")):
        assert name in result.stderr and maker in result.stderr
    helps = {}
    for lang in ("en", "fr"):
        env = dict(_env(), GEEROS_LANG=lang)
        helps[lang] = subprocess.run(
            [sys.executable, "-m", "geeros", "serve", "--help"],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=START_TIMEOUT_S,
        ).stdout  # fmt: skip
    # One line per program, in each language.
    for name in ("tension", "vitesse", "geeros", "boules", "angle"):
        assert sum(line.strip().startswith(name + " ") for line in helps["en"].splitlines()) == 1
    assert "wheels free" in helps["en"] and "roues libres" in helps["fr"]


def test_serve_refuses_a_scenario_with_a_lab_program(tmp_path: Path) -> None:
    scenario = REPO / "src" / "geeros" / "scenarios" / "balance.toml"
    result = subprocess.run(
        [sys.executable, "-m", "geeros", "serve", "--program", "vitesse", "--scenario",
         str(scenario)],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=START_TIMEOUT_S,
    )  # fmt: skip
    assert result.returncode == 2 and "--program vitesse" in result.stderr
