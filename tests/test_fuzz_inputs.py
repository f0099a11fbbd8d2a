"""Regression tests of issue 10 (parts 1 and 3): each fault found by fuzzing main, at its
root, through the command line run in-process (``geeros.cli.main``), plus the work limits
and the output directories' ownership.

Every bad input must give exit code 2, no traceback, and a message naming the input (the
file, the option or the key).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import geeros
from geeros.cli import main
from geeros.errors import GeerosInputError, RigidBodyWarning
from geeros.fileio import MARKER_NAME, NON_FINITE_KEY, json_text
from geeros.sim import limits

pytestmark = pytest.mark.filterwarnings("ignore::geeros.errors.RigidBodyWarning")

SCENARIO = '[scenario]\nname = "fz"\nduration = 0.2\n'


def cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run the CLI in-process; the exit code, stdout and stderr."""
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        rc = int(exc.code) if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    return rc, out, err


def refused(argv: list[str], capsys: pytest.CaptureFixture[str], *words: str) -> str:
    rc, _, err = cli(argv, capsys)
    assert rc == 2, (argv, rc, err)
    assert "Traceback" not in err, err
    for w in words:
        assert w in err, (argv, w, err)
    return err


def strict_json(text: str) -> Any:
    def no_constant(c: str) -> Any:
        raise ValueError(f"not JSON: {c}")

    return json.loads(text, parse_constant=no_constant)


# --- extreme but allowed values reaching NumPy (design, linearize) ---------------------------


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["design", "stock", "--set", "R_m=1e-300"], ("R_m", "[0.001, 100]")),
        (["design", "lqr", "--set", "R_m=1e-300"], ("R_m", "[0.001, 100]")),
        (["design", "stock", "--set", "g=0"], ("g = 0",)),
        (["design", "stock", "--set", "K=0"], ("not controllable", "K_t")),
        (["design", "stock", "--set", "J_theta=0"], ("J_theta",)),
        (["design", "stock", "--dt", "5e-324"], ("dt", "0.0001")),
        (["design", "lqr", "--dt", "nan"], ("dt",)),
        (["design", "place", "--poles-b", "-1e300,-2,-3,-4"], ("balance", "|s| <=")),
        (["design", "place", "--poles-b", "-1e6,-1.1e6,-1.2e6,-1.3e6"], ("balance", "|s| <=")),
        (["design", "place", "--poles-b", "-3e3,-3.1e3,-3.2e3,-3.3e3"],
         ("numerically unreliable", "-3000")),
        (["design", "place", "--poles-y", "-1e7,-2e7"], ("yaw",)),
        (["design", "lqr", "--r", "V_x=x"], ("--r",)),
        (["linearize", "--set", "M=1e-300"], ("M",)),
        (["model", "eval", "--set", "W=1" + "0" * 400], ("W",)),
    ],
)  # fmt: skip
def test_extreme_values_are_refused_by_name(
    argv: list[str], words: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    refused(argv, capsys, *words)


def test_values_at_the_range_edges_work(capsys: pytest.CaptureFixture[str]) -> None:
    # Inside the stated ranges, the design and its loop analysis must work (or refuse
    # with a message), never reach NumPy with infinities.
    from geeros.params import PARAMETER_SPECS

    # The low edges: where 1/R_m, 1/J, 1/M... are largest (the high edges are ordinary).
    for name, spec in PARAMETER_SPECS.items():
        if name in ("J_W", "J_Wd") or spec.low == 0.0:
            continue  # J_W is tied to m R^2; a zero is the lossless model's, tested elsewhere
        for value in (spec.low,):
            rc, out, err = cli(["design", "stock", "--format", "json", "--set",
                                f"{name}={value!r}"], capsys)  # fmt: skip
            assert "Traceback" not in err
            assert rc in (0, 2), (name, value, err)
            if rc == 0:
                strict_json(out)
            else:
                assert "error" in err


def test_placement_poles_are_where_asked_or_refused() -> None:
    # The issue's -1e6 poles gave closed-loop poles of +1.28e9 "with a generic warning".
    d = geeros.design.place(geeros.preset(), [-1e3, -1.1e3, -1.2e3, -1.3e3])
    got = np.sort(d.poles_continuous[:4].real)
    np.testing.assert_allclose(got, [-1.3e3, -1.2e3, -1.1e3, -1e3], rtol=1e-3)


# --- JSON output ---------------------------------------------------------------------------


def test_model_eval_json_is_strict_with_non_finite(capsys: pytest.CaptureFixture[str]) -> None:
    # omega = 1e300: the derivative overflows to inf; JSON has no Infinity.
    rc, out, err = cli(["model", "eval", "--format", "json", "--state", "omega=1e300"], capsys)
    assert rc == 0, err
    data = strict_json(out)
    assert data["states"]["omega"] == 1e300
    nulls = data[NON_FINITE_KEY]
    assert nulls and all(data["derivative"][p.split(".", 1)[1]] is None for p in nulls)


def test_json_text_never_writes_nan() -> None:
    text = json_text({"x": [math.nan, -math.inf, np.float64(2.0)], "y": np.array([1.0])})
    assert strict_json(text) == {"x": [None, None, 2.0], "y": [1.0],
                                 NON_FINITE_KEY: ["x[0]", "x[1]"]}  # fmt: skip


# --- malformed files -----------------------------------------------------------------------

BAD_TEXT: dict[str, bytes] = {
    "nonutf8": b"\xff\xfe\x00garbage\x80",
    "nested": b"x = " + b"[" * 1000 + b"]" * 1000 + b"\n",
    "bigint": b"x = " + b"9" * 400 + b"\n",
    "hugeint": b"x = " + b"9" * 5000 + b"\n",
}


def _bad_paths(tmp_path: Path) -> dict[str, str]:
    paths = {}
    for k, data in BAD_TEXT.items():
        p = tmp_path / f"{k}.toml"
        p.write_bytes(data)
        paths[k] = str(p)
    paths["directory"] = str(tmp_path)
    paths["devzero"] = "/dev/zero"
    return paths


@pytest.mark.parametrize("kind", [*BAD_TEXT, "directory", "devzero"])
@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "{f}", "--no-animation"],
        ["design", "stock", "--params", "{f}"],
        ["simulate", "balance", "--params", "{f}"],
        ["study", "{f}", "--no-progress"],
        ["identify", "{f}"],
    ],
)
def test_malformed_file_names_the_file(kind: str, command: list[str], tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    f = _bad_paths(tmp_path)[kind]
    argv = [a.replace("{f}", f) for a in command] + ["--out", str(tmp_path / "out")]
    if command[0] == "design":
        argv = argv[:-2]
    refused(argv, capsys, f)
    assert not (tmp_path / "out").exists()


def test_file_errors_say_what_and_where(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "p.toml"
    p.write_bytes(b'preset = "document"\nW = 0.1\n\xff\n')
    assert "p.toml:3" in refused(["design", "stock", "--params", str(p)], capsys, "UTF-8")
    p.write_text("x = " + "[" * 1000 + "]" * 1000)
    refused(["design", "stock", "--params", str(p)], capsys, "nested 1000 deep")
    p.write_text("params = 5\n")
    refused(["design", "stock", "--params", str(p)], capsys, "params must be a table")
    p.write_text('preset = "document"\nW = ' + "9" * 400 + "\n")
    refused(["design", "stock", "--params", str(p)], capsys, "W", "400 digits")  # fmt: skip
    s = tmp_path / "s.toml"
    s.write_text(SCENARIO + '[params]\npreset = "document"\nW = ' + "1" * 400 + "\n")
    refused(["simulate", str(s)], capsys, "s.toml:6", "params", "W", "400 digits")


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path: Path) -> None:
    from geeros.fileio import MAX_INPUT_BYTES, read_input_text

    big = tmp_path / "big.toml"
    with big.open("wb") as fh:
        fh.truncate(MAX_INPUT_BYTES + 1)  # sparse: no disk used
    with pytest.raises(GeerosInputError, match="too large"):
        read_input_text(big, "scenario file")


# --- output paths --------------------------------------------------------------------------


def test_bad_out_paths(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    regular = tmp_path / "file.txt"
    regular.write_text("mine")
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    cases = {
        str(regular / "sub"): "is a file",
        str(dangling): "symbolic link",
        str(dangling / "sub"): "dangling",
        str(tmp_path / ("x" * 300)): "too long",
        str(regular): "not a directory",
    }
    for out, word in cases.items():
        for argv in (["simulate", "balance", "--no-animation", "--duration", "0.1"],
                     ["study", "x.toml"]):  # fmt: skip
            if argv[0] == "study":
                study = tmp_path / "st.toml"
                study.write_text(_STUDY)
                argv = ["study", str(study), "--no-progress"]
            refused([*argv, "--out", out], capsys, word)
    assert regular.read_text() == "mine"


_STUDY = """[study]
name = "st"
[base]
scenario = "balance"
duration = 0.2
[monte_carlo]
robots = 2
[monte_carlo.params]
M = { dist = "normal", rel_std = 0.05 }
"""


# --- work limits ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        ("[sensors]\nwindow = 1000000000\n", "sensors.window"),
        ("[model]\nphysics_dt = 1e-9\n", "model.physics_dt"),
        ("[model]\nphysics_dt = 5e-324\n", "model.physics_dt"),
        ("[limits]\nmax_memory_mb = 1e-6\n", "--max-memory"),
        ("[limits]\nmax_memory_mb = -1\n", "limits.max_memory_mb"),
        ("".join(f"[[disturbance.push]]\nt = {i * 1e-3}\nforce_N = 1\nduration_s = 0.01\n"
                 for i in range(limits.MAX_DISTURBANCES + 1)), "pushes"),
    ],
)  # fmt: skip
def test_scenario_work_limits(extra: str, word: str, tmp_path: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    s = tmp_path / "s.toml"
    s.write_text(SCENARIO + extra)
    refused(["simulate", str(s), "--out", str(tmp_path / "o")], capsys, word)
    assert not (tmp_path / "o").exists()


def test_duration_cap_applies_to_the_option(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for d in ("36000", "1e9", "inf", "nan", "0"):
        refused(["simulate", "balance", "--duration", d, "--out", str(tmp_path / "o")], capsys,
                "--duration")  # fmt: skip
    with pytest.raises(GeerosInputError, match="duration"):
        geeros.simulate(geeros.SimConfig(duration=limits.MAX_DURATION_S * 1.001))


def test_memory_limit_and_the_option_that_lifts_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = geeros.SimConfig(duration=10.0)
    need = limits.memory_estimate(cfg, n=10**5)
    assert need > limits.DEFAULT_MAX_MEMORY
    with pytest.raises(GeerosInputError, match="max_memory") as info:
        geeros.simulate(cfg, n=10**5)
    assert f"{need / 2**20:,.0f} MiB" in str(info.value)
    # On the CLI: a limit below the run's need refuses it; --max-memory lifts it.
    s = tmp_path / "s.toml"
    s.write_text(SCENARIO)
    small = limits.memory_estimate(geeros.sim.scenario.load_scenario(s).config) / 2**20
    refused(["simulate", str(s), "--no-animation", "--out", str(tmp_path / "a"),
             "--max-memory", f"{small / 2:.6f}"], capsys, "--max-memory")  # fmt: skip
    rc, _, err = cli(["simulate", str(s), "--no-animation", "--out", str(tmp_path / "b"),
                      "--max-memory", f"{small * 2:.6f}"], capsys)  # fmt: skip
    assert rc == 0, err


def test_memory_estimate_counts_what_the_engine_records() -> None:
    # The estimate's signals term is exactly the result's arrays: recorded robots x kept
    # samples x recorded signals, whatever SimConfig.record keeps; the Python engine also
    # holds its noise buffer.
    from geeros.sim.result import Record

    records = (Record(), Record(signals=("theta", "V_RD"), robots=(1,), every=7),
               Record(signals=()))  # fmt: skip
    for variant in ("rigid", "inductance"):
        for record, fast in [(r, "auto") for r in records] + [(Record(), False)]:
            cfg = geeros.SimConfig(duration=0.5, n=3, variant=variant, record=record, fast=fast)
            res = geeros.simulate(cfg)
            compiled = fast != False  # noqa: E712 (fast is "auto" or False)
            recorded = sum(a.nbytes for a in res.signals.values())
            kept, samples = limits.recorded_shape(cfg, compiled=compiled)
            assert recorded == 8 * kept * samples * limits.recorded_signals(cfg, compiled)
            ticks = round(cfg.duration / cfg.control_dt) + 1
            noise = 0 if compiled else 3 * min(ticks, limits.NOISE_BLOCK) * limits.NOISE_CHANNELS
            extra = 8 * (noise + ticks * (len(cfg.pushes) + 2))
            extra += 3 * (limits.PER_ROBOT_BYTES + 8 * 19)
            assert limits.memory_estimate(cfg) == recorded + extra


def test_memory_estimate_lets_a_study_sized_batch_run_without_signals() -> None:
    # 200,000 robots x 10 s: refused when every signal is kept, accepted with none kept.
    cfg = geeros.SimConfig(duration=10.0, n=1)
    assert limits.memory_estimate(cfg, 200_000) > limits.DEFAULT_MAX_MEMORY
    from geeros.sim.result import Record

    bare = geeros.SimConfig(duration=10.0, n=1, record=Record(signals=()))
    assert limits.memory_estimate(bare, 200_000) < limits.DEFAULT_MAX_MEMORY


# --- output directories (part 3): each claim of the last session, checked ------------------


def _run(out: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str]:
    rc, _, err = cli(["simulate", "balance", "--no-animation", "--duration", "0.1",
                      "--report-lang", "en", "--out", str(out), *extra], capsys)  # fmt: skip
    return rc, err


def test_a_json_string_mentioning_the_marker_is_not_ownership(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The old check was a substring match on summary.json: this directory was wiped.
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"note": "geeros_report geeros_output"}))
    (out / MARKER_NAME).write_text(json.dumps({"geeros_output": "report", "version": 1}))
    (out / "thesis.tex").write_text("my work")
    rc, err = _run(out, capsys)
    assert rc == 2 and "not wholly a previous report" in err
    assert (out / "thesis.tex").read_text() == "my work"


def test_a_previous_report_is_replaced_but_not_with_a_stray_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rep"
    assert _run(out, capsys)[0] == 0
    marker = json.loads((out / MARKER_NAME).read_text())
    assert set(marker) == {"geeros_output", "version", "files"}
    assert sorted(marker["files"]) == sorted(p.name for p in out.iterdir() if p.name != MARKER_NAME)
    assert _run(out, capsys)[0] == 0  # wholly ours: replaced
    (out / "notes.txt").write_text("added by the user")
    rc, err = _run(out, capsys)
    assert rc == 2 and "not wholly a previous report" in err
    assert (out / "notes.txt").exists()


@pytest.mark.parametrize("name", ["../escape", "/tmp/abs", ".hidden", "a/b", "x" * 65, ""])
def test_a_scenario_name_is_one_plain_path_component(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    s = tmp_path / "s.toml"
    s.write_text(f"[scenario]\nname = {json.dumps(name)}\nduration = 0.1\n")
    refused(["simulate", str(s), "--no-animation"], capsys, "scenario.name")
    assert list(tmp_path.iterdir()) == [s]


def test_stale_temporary_directories_are_cleaned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rep"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    stale = tmp_path / f".rep.tmp-{dead}-abc123"
    stale.mkdir()
    (stale / "half.png").write_bytes(b"")
    alive = tmp_path / f".rep.tmp-{os.getpid()}-live"
    alive.mkdir()
    assert _run(out, capsys)[0] == 0
    assert not stale.exists()  # a killed run's leftovers
    assert alive.exists()  # a running one's (this process) are kept


# --- a few true subprocess runs: the installed entry point, exit codes, no traceback --------


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "stock", "--set", "R_m=1e-300"],
        ["simulate", "/dev/zero"],
        ["model", "eval", "--format", "json", "--state", "omega=1e300"],
    ],
)
def test_subprocess_exit_codes(argv: list[str]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RigidBodyWarning)
        env = {**os.environ, "GEEROS_LANG": "en"}
        r = subprocess.run([sys.executable, "-m", "geeros", *argv], capture_output=True,
                           text=True, timeout=120, env=env)  # fmt: skip
    assert "Traceback" not in r.stderr
    if "json" in argv:
        assert r.returncode == 0
        strict_json(r.stdout)
    else:
        assert r.returncode == 2 and "error" in r.stderr


def test_errata_paths_are_refused_before_the_derivation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # These waited for the SymPy derivation (tens of seconds) before failing with a trace.
    pytest.importorskip("sympy")
    regular = tmp_path / "f"
    regular.write_text("mine")
    refused(["model", "errata", "--write", str(regular / "x")], capsys, "is a file")
    refused(["model", "errata", "--check", "/dev/zero"], capsys, "/dev/zero")
    refused(["model", "errata", "--check", str(tmp_path)], capsys, "directory")
    assert regular.read_text() == "mine"
