"""Studies: batch independence, re-run of one robot, chunking and schedulers bit-identical,
resume after SIGKILL, divergence as a status, bad input refused with nothing written.

Small studies (a few to a few dozen robots, 0.5-1.5 s each) keep the file fast.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from geeros.cli import main
from geeros.errors import GeerosInputError
from geeros.sim.engine import simulate
from geeros.study.chunk import (
    METRICS,
    base_config,
    chunk_batches,
    metric_rows,
    robot_config,
    run_chunk,
    run_configs,
)
from geeros.study.plan import _refined, round_inputs
from geeros.study.runner import rerun_config, run_study
from geeros.study.spec import StudyError, load_study, parse_study

MC = """
[study]
name = "mc"
seed = 3
chunk = 3
[base]
scenario = "push"
duration = 1.5
[monte_carlo]
robots = 8
[monte_carlo.params]
M = { dist = "normal", rel_std = 0.1 }
R_m = { dist = "lognormal", sigma = 0.2 }
[monte_carlo.initial]
theta_deg = { dist = "uniform", low = -15, high = 15 }
[monte_carlo.program]
Kp2 = { dist = "uniform", rel = 0.2 }
[monte_carlo.push]
force_N = { dist = "uniform", low = 0.0, high = 3.0 }
"""


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


def columns(path: Path) -> dict[str, list]:
    return pq.read_table(path).to_pydict()


def assert_same_rows(a: dict[str, list], b: dict[str, list]) -> None:
    """Equal column by column, bit for bit (NaN equal to NaN)."""
    assert list(a) == list(b)
    for k in a:
        va, vb = np.asarray(a[k]), np.asarray(b[k])
        if va.dtype.kind == "f":
            assert np.array_equal(va, vb, equal_nan=True), k
        else:
            assert va.tolist() == vb.tolist(), k


def test_a_robot_does_not_depend_on_its_batch(tmp_path):
    # Robots differing in parameters, tilt, multiplier and push force share one batch of
    # the compiled loop; each must equal its run alone (noise stream = child K of the seed).
    spec = parse_study(MC, where=tmp_path)
    base = base_config(spec)
    rng = np.random.default_rng(0)
    configs = []
    for k in (5, 0, 11, 2):
        inputs = {"params.M": 1.0 + 0.1 * rng.standard_normal(), "params.R_m": 3.0,
                  "initial.theta_deg": float(rng.uniform(-10, 10)), "program.Kp2": 1.1,
                  "push.force_N": float(rng.uniform(0, 3))}  # fmt: skip
        configs.append(robot_config(spec, base, inputs, k))
    batch = run_configs(configs)
    for c, row in zip(configs, batch, strict=True):
        alone = metric_rows(simulate(c))[0]
        for m in METRICS:
            assert np.array_equal(row[m], alone[m], equal_nan=True), m
    # The four really are different robots.
    assert len({row["max_tilt_deg"] for row in batch}) == 4


def test_the_column_wise_batches_equal_one_config_per_robot(tmp_path):
    # run_chunk builds its batches from the input columns (chunk_batches); the per-robot
    # path (robot_config, then _merge in run_configs) is the definition. Both must give the
    # same rows bit for bit, refused robots included: a NaN draw, a tilt past 90 deg, a
    # mass below its range, and a push time that splits the chunk into two batches.
    text = MC.replace(
        "[monte_carlo.push]\n",
        '[monte_carlo.push]\nt = { dist = "uniform", low = 0.2, high = 0.4 }\n',
    )
    spec = parse_study(text, where=tmp_path)
    base = base_config(spec)
    inputs = round_inputs(spec, 0, {})
    n = len(next(iter(inputs.values())))
    robots = np.arange(n)
    inputs = {k: np.array(v, float) for k, v in inputs.items()}
    inputs["push.t"][: n // 2] = 0.3  # two structural groups
    inputs["params.M"][1] = float("nan")
    inputs["initial.theta_deg"][2] = 95.0
    inputs["params.M"][3] = -1.0
    batches, invalid = chunk_batches(spec, base, robots, inputs)
    assert invalid.tolist()[1:4] == [True, True, True]
    assert len(batches) >= 2
    got = run_chunk(spec, robots, inputs)
    configs = []
    for j in range(n):
        try:
            configs.append(robot_config(spec, base, {k: v[j] for k, v in inputs.items()}, j))
        except GeerosInputError:
            configs.append(None)
    want = run_configs(configs)
    assert got["status"].tolist() == [r["status"] for r in want]
    assert got["status"].tolist()[1:4] == ["invalid"] * 3
    for m in METRICS:
        assert np.array_equal(got[m], np.array([r[m] for r in want]), equal_nan=True), m


def test_lqr_is_designed_on_the_base_robot_not_the_first_of_a_batch(tmp_path):
    spec = parse_study(MC.replace('scenario = "push"', 'scenario = "push"\n').replace(
        "[monte_carlo]", "[monte_carlo]"), where=tmp_path)  # fmt: skip
    lqr = write(tmp_path, """
        [scenario]
        name = "lqr-base"
        duration = 1.0
        [controller]
        name = "lqr"
        [initial]
        theta_deg = 5
    """, "lqr.toml")  # fmt: skip
    spec = parse_study(f"""
[study]
name = "lqr"
[base]
scenario = "{lqr}"
[monte_carlo]
robots = 2
[monte_carlo.params]
M = {{ dist = "uniform", low = 0.6, high = 1.4 }}
""")
    base = base_config(spec)
    a = robot_config(spec, base, {"params.M": 0.6}, 0)
    b = robot_config(spec, base, {"params.M": 1.4}, 1)
    ab, ba = run_configs([a, b]), run_configs([b, a])
    assert ab[0]["max_tilt_deg"] == ba[1]["max_tilt_deg"]
    assert ab[1]["max_tilt_deg"] == ba[0]["max_tilt_deg"]


def test_rerun_of_one_robot_gives_its_metrics_bit_for_bit(tmp_path):
    spec = parse_study(MC, where=tmp_path)
    out = tmp_path / "mc"
    run_study(spec, out, workers=1, progress=False, report=False)
    rows = columns(out / "robots.parquet")
    assert rows["robot"] == list(range(8))
    for k in (0, 6):
        config, _ = rerun_config(out, k)
        again = metric_rows(simulate(config))[0]
        for m in METRICS:
            assert np.array_equal(again[m], rows[m][k], equal_nan=True), (k, m)
        assert again["status"] == rows["status"][k]
    # The command line: the same numbers in its JSON summary.
    code = main(["simulate", "--from-study", str(out), "--robot", "6", "--out",
                 str(tmp_path / "r6"), "--no-animation", "--format", "json"])  # fmt: skip
    assert code == 0
    assert main(["simulate", "--from-study", str(out), "--robot", "99",
                 "--out", str(tmp_path / "r99")]) == 2  # fmt: skip
    assert not (tmp_path / "r99").exists()


def test_chunking_local_processes_and_dask_give_identical_rows(tmp_path):
    from distributed import LocalCluster

    spec = parse_study(MC, where=tmp_path)
    run_study(spec, tmp_path / "serial", chunk=3, workers=1, progress=False, report=False)
    run_study(spec, tmp_path / "local", chunk=5, workers=2, progress=False, report=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:  # fmt: skip
        run_study(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, chunk=2,
                  progress=False, report=False)  # fmt: skip
    ref = columns(tmp_path / "serial" / "robots.parquet")
    assert_same_rows(ref, columns(tmp_path / "local" / "robots.parquet"))
    assert_same_rows(ref, columns(tmp_path / "dask" / "robots.parquet"))
    parts = json.loads((tmp_path / "dask" / "manifest.json").read_text())["parts"]
    assert sorted(p["stop"] - p["start"] for p in parts) == [2, 2, 2, 2]


def test_a_diverging_robot_gets_its_status_and_the_study_goes_on(tmp_path):
    # R_m = 1e-3 ohm makes the motor's back-EMF damping so stiff that RK4 at 1 ms blows up
    # (non-finite state: status "diverged"); the others run normally.
    path = write(
        tmp_path,
        """
        [study]
        name = "div"
        [base]
        scenario = "balance"
        duration = 1.0
        [sweep.params]
        R_m = [0.001, 3.0]
        [sweep.initial]
        theta_deg = [0.0, 5.0]
    """,
    )
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    rows = columns(out / "robots.parquet")
    assert rows["status"] == ["diverged", "diverged", "ok", "ok"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == {"ok": 2, "fell": 0, "diverged": 2, "invalid": 0}
    assert (out / "report" / "report.html").exists() and (
        out / "report" / "report.fr.html"
    ).exists()


def test_refinement_subdivides_exactly_the_cells_whose_corners_disagree():
    # A 5 x 5 lattice on [0, 1]^2 (one refinement level: lattice step 2), up iff x < 0.3:
    # only the cells between x = 0.25 and 0.5 straddle the boundary; their 5 new points
    # per cell lie on x = 0.375 (centres, bottom and top midpoints) or on the edges.
    lin = np.linspace(0, 1, 5)
    X, Y = np.meshgrid(lin, lin, indexing="ij")
    earlier = {"x": X.ravel(), "y": Y.ravel(), "up": X.ravel() < 0.3}
    pts = _refined(earlier, ("x", "y"), (0.0, 1.0, 5), (0.0, 1.0, 5), 2, 1)
    xs = pts[:, 0] / 8
    assert set(np.round(xs, 6)) == {0.25, 0.375, 0.5}
    assert np.count_nonzero(np.isclose(xs, 0.375)) == 4 + 5  # 4 centres + 5 edge midpoints
    assert len(pts) == 4 * 5 - 3  # 4 cells x 5 points, 3 shared edge midpoints


def test_region_study_refines_near_the_boundary(tmp_path):
    path = write(
        tmp_path,
        """
        [study]
        name = "roa"
        [base]
        scenario = "balance"
        duration = 1.0
        [base.sensors]
        [region]
        x = "initial.theta_deg"
        y = "initial.omega_degps"
        x_range = [-60, 60]
        y_range = [-200, 200]
        points = [3, 3]
        refine = 1
    """.replace("        [base.sensors]\n", ""),
    )
    spec = load_study(path)
    out = tmp_path / "out"
    run_study(spec, out, chunk=2, workers=1, progress=False, report=True)
    rows = columns(out / "robots.parquet")
    assert rows["level"][:9] == [0.0] * 9
    refined = [i for i, lv in enumerate(rows["level"]) if lv == 1.0]
    assert refined, "the 3 x 3 grid has a boundary: tilted 60 deg the robot falls"
    assert (out / "report" / "report.html").exists() and (out / "report" / "region.png").exists()
    # Resumed in the middle of the refinement round: the same points, the same rows.
    manifest = json.loads((out / "manifest.json").read_text())
    last = [p for p in manifest["parts"] if p["round"] == 1][-1]
    manifest["parts"].remove(last)
    del manifest["complete"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    (out / "robots.parquet").unlink()
    assert run_study(spec, out, chunk=3, workers=1, progress=False, report=False).resumed_from
    assert_same_rows(rows, columns(out / "robots.parquet"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (MC.replace("robots = 8", "robots = 8\nrobot = 2"), "monte_carlo.robot: unknown key"),
        (MC.replace("rel_std = 0.1", "std = -0.1"), "params.M.std: = -0.1 must be > 0"),
        (MC.replace("low = -15, high = 15", "low = 15, high = -15"), "must be < high"),
        (
            "[study]\nname='z'\n[base]\nscenario='balance'\n[sweep.program]\nKp2 = []\n",
            "sweep.program.Kp2: a sweep of zero points",
        ),
        (
            "[study]\nname='z'\n[base]\nscenario='balance'\n[sweep.program]\n"
            "Kp2 = { start = 1, stop = 2, num = 0 }\n",
            "sweep.program.Kp2.num",
        ),
    ],
)
def test_bad_study_files_are_refused_with_nothing_written(tmp_path, capsys, text, message):
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert "study.toml:" in err  # the file and the line of the key
    assert not out.exists()


def test_an_unreachable_scheduler_is_refused_with_nothing_written(tmp_path, capsys):
    path = write(tmp_path, MC)
    out = tmp_path / "out"
    code = main(["study", str(path), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9",
                 "--no-progress"])  # fmt: skip
    assert code == 2
    assert "tcp://127.0.0.1:9" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(StudyError, match="holds no study"):
        (tmp_path / "other").mkdir()
        (tmp_path / "other" / "x.txt").write_text("mine")
        run_study(load_study(path), tmp_path / "other", workers=1, progress=False)


def _run_cli(args: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "geeros", *args], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)  # fmt: skip


def _parts(out: Path) -> list[dict]:
    try:
        return json.loads((out / "manifest.json").read_text())["parts"]
    except (OSError, ValueError):
        return []


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_killed_or_interrupted_study_resumes_with_no_robot_lost_or_duplicated(tmp_path, sig):
    path = write(
        tmp_path, MC.replace("robots = 8", "robots = 240").replace("chunk = 3", "chunk = 4")
    )
    out = tmp_path / "out"
    args = ["study", str(path), "--out", str(out), "--workers", "2", "--no-report",
            "--no-progress"]  # fmt: skip
    proc = _run_cli(args)
    deadline = time.monotonic() + 60
    while len(_parts(out)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)
    os.killpg(proc.pid, sig) if sig == signal.SIGKILL else proc.send_signal(sig)
    proc.wait(timeout=60)
    done = _parts(out)
    assert 3 <= len(done) < 60, "the study must be stopped midway"
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert b"run the same command again" in proc.stderr.read()
    else:
        assert proc.returncode == -signal.SIGKILL
    assert not (out / "robots.parquet").exists()
    again = _run_cli(args)
    assert again.wait(timeout=120) == 0, again.stderr.read()
    assert f"({sum(p['stop'] - p['start'] for p in done)} from a previous run)".encode() in (
        again.stdout.read()
    )
    rows = columns(out / "robots.parquet")
    assert rows["robot"] == list(range(240))
    # Identical to an uninterrupted run (chunk size changed too).
    ref = tmp_path / "ref"
    run_study(load_study(path), ref, chunk=16, workers=1, progress=False, report=False)
    assert_same_rows(columns(ref / "robots.parquet"), rows)


def test_a_robots_noise_stream_is_its_own_whatever_its_number():
    # NoiseSource gives robot K the stream keyed (seed, K) (geeros.sim.noise): robot K of a
    # study draws what robot K of one large batch draws, constants and ticks.
    from geeros.sim.sensors import NoiseSource

    whole = NoiseSource(7, 40)
    ids = np.array([39, 3, 17])
    src = NoiseSource(7, 3, ids)
    np.testing.assert_array_equal(src.bias, whole.bias[ids])
    for _ in range(3):
        np.testing.assert_array_equal(src.next(), whole.next()[ids])


def test_gains_and_payload_masses_batch_like_robots_alone_and_refused_inputs_are_invalid(tmp_path):
    from geeros.study.chunk import run_chunk

    spec = parse_study(
        textwrap.dedent("""
        [study]
        name = "gp"
        [base]
        scenario = "payload"
        duration = 1.0
        [sweep.gains]
        Kpvx = [-15.3, -12.0]
        [sweep.payload]
        mass_kg = [0.1, 0.4]
        """)
    )
    base = base_config(spec)
    cols = run_chunk(spec, np.arange(4), round_inputs(spec, 0, {}))
    for k in range(4):
        inputs = {n: cols[n][k] for n in spec.input_columns}
        alone = metric_rows(simulate(robot_config(spec, base, inputs, k)))[0]
        assert np.array_equal(cols["max_tilt_deg"][k], alone["max_tilt_deg"])
    assert len(set(cols["max_tilt_deg"].tolist())) == 4
    # A drawn mass below zero: the engine refuses it; that robot is "invalid", NaN metrics.
    mc = parse_study(MC)
    rows = run_chunk(mc, np.array([0, 1]), {"params.M": np.array([-0.2, 1.0]),
                                            "params.R_m": np.array([3.0, 3.0]),
                                            "initial.theta_deg": np.array([2.0, 2.0]),
                                            "program.Kp2": np.array([1.0, 1.0]),
                                            "push.force_N": np.array([1.0, 1.0])})  # fmt: skip
    assert rows["status"].tolist() == ["invalid", "ok"]
    assert np.isnan(rows["max_tilt_deg"][0]) and np.isfinite(rows["max_tilt_deg"][1])
