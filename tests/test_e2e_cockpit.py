"""End-to-end test of the browser cockpit against the real twin server.

Starts ``geeros serve`` on a free port, runs ``web/e2e/cockpit.e2e.mjs`` (Node,
playwright-core, Debian's headless Chromium) against it and checks that the script
passed and saved a screenshot. The script drives the robot with the ArrowUp key,
pushes it and checks it recovers, then switches to each lab program from the page and
drives it with the program's own controls (see the script's header for the thresholds).

Needs: ``node``, ``/usr/bin/chromium``, ``web/node_modules`` (``npm ci`` in ``web/``)
and the built cockpit in ``src/geeros/server/static/`` (``npm run build``);
``scripts/install.sh --test`` provides all of them. A missing one fails the test:
it is never skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
WEB = REPO / "web"
SCRIPT = WEB / "e2e" / "cockpit.e2e.mjs"
STATIC_INDEX = REPO / "src" / "geeros" / "server" / "static" / "index.html"
CHROMIUM = Path("/usr/bin/chromium")

SERVER_START_TIMEOUT_S = 90.0  # first start may compile the C kernels
E2E_TIMEOUT_S = 150.0  # the script has its own hard timeout of 120 s
MIN_SCREENSHOT_BYTES = 20_000  # a blank 1440x900 PNG is a few kB; the cockpit is far more


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _log_tail(path: Path, n: int = 40) -> str:
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return "(no server log)"
    return "\n".join(lines[-n:])


def _wait_for_http(url: str, proc: subprocess.Popen[bytes], log: Path) -> None:
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    last_error = ""
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(
                f"geeros serve exited with code {proc.returncode} before answering {url}:\n"
                f"{_log_tail(log)}"
            )
        try:
            with urllib.request.urlopen(url, timeout=2) as response:
                if response.status == 200:
                    return
                last_error = f"HTTP {response.status}"
        except (urllib.error.URLError, OSError) as exc:
            last_error = str(exc)
        time.sleep(0.25)
    pytest.fail(
        f"geeros serve did not answer {url} within {SERVER_START_TIMEOUT_S} s "
        f"(last error: {last_error}):\n{_log_tail(log)}"
    )


def _check_prerequisites() -> str:
    node = shutil.which("node")
    missing = []
    if node is None:
        missing.append("node (Node.js 20+) is not on PATH")
    if not CHROMIUM.exists():
        missing.append(f"{CHROMIUM} is missing (apt-get install chromium)")
    if not (WEB / "node_modules" / "playwright-core").is_dir():
        missing.append("web/node_modules is not installed (cd web && npm ci)")
    if not STATIC_INDEX.is_file():
        missing.append(f"the cockpit is not built: {STATIC_INDEX} (cd web && npm run build)")
    if missing:
        pytest.fail("end-to-end cockpit test cannot run: " + "; ".join(missing))
    assert node is not None
    return node


@pytest.mark.e2e
@pytest.mark.slow
def test_cockpit_drives_and_recovers_in_chromium(tmp_path: Path) -> None:
    node = _check_prerequisites()
    port = _free_port()
    url = f"http://127.0.0.1:{port}/"
    screenshot = tmp_path / "cockpit.png"
    log = tmp_path / "server.log"

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(REPO / "src"), env.get("PYTHONPATH", "")) if p
    )
    with log.open("wb") as log_file:
        server = subprocess.Popen(
            [sys.executable, "-m", "geeros", "serve", "--port", str(port)],
            cwd=REPO,
            env=env,
            stdout=log_file,
            stderr=subprocess.STDOUT,
        )
        try:
            _wait_for_http(url, server, log)
            try:
                result = subprocess.run(
                    [node, str(SCRIPT), "--url", url, "--screenshot", str(screenshot)],
                    cwd=REPO,
                    capture_output=True,
                    text=True,
                    timeout=E2E_TIMEOUT_S,
                )
            except subprocess.TimeoutExpired as exc:
                pytest.fail(f"the e2e script did not finish within {E2E_TIMEOUT_S} s: {exc}")
        finally:
            server.terminate()
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait(timeout=10)

    detail = (
        f"exit code {result.returncode}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}\n"
        f"server log:\n{_log_tail(log)}"
    )
    assert result.returncode == 0, f"cockpit e2e failed: {detail}"

    summary_lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    assert summary_lines, f"the e2e script printed no JSON summary: {detail}"
    summary = json.loads(summary_lines[-1])
    assert summary["ok"] is True, detail
    assert summary["fallen"] is False, detail
    assert set(summary["programs"]) == {"tension", "vitesse", "boules", "angle"}, detail

    assert screenshot.is_file(), f"no screenshot at {screenshot}: {detail}"
    data = screenshot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "the screenshot is not a PNG"
    assert len(data) > MIN_SCREENSHOT_BYTES, f"the screenshot is only {len(data)} bytes"
