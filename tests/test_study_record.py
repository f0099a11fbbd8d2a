"""Studies' ``[record]``: the chosen robots' signals, bit-identical to ``geeros simulate
--from-study``, written with their chunk and resumed after ``kill -9`` with nothing lost or
duplicated, loaded as pandas or xarray, drawn in the report; bad tables refused (exit 2,
nothing written), an absurd record refused by the memory estimate before the run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from geeros.cli import main
from geeros.sim.engine import simulate
from geeros.sim.result import Record
from geeros.study import load_signals
from geeros.study.runner import check_record_memory, rerun_config, run_study
from geeros.study.spec import StudyError, load_study, parse_study

MC = """
[study]
name = "mcrec"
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
[monte_carlo.push]
force_N = { dist = "uniform", low = 0.0, high = 3.0 }
"""
SIGNALS = ["theta", "V_RD", "x_m", "gyro"]
RECORD = """
[record]
signals = ["theta", "V_RD", "x_m", "gyro"]
robots = [1, 6]
stride = 4
every = 5
"""
#: The robots RECORD keeps of MC's 8: listed, and every 4th.
RECORDED = [0, 1, 4, 6]


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


def _parts(out: Path) -> list[dict]:
    try:
        return json.loads((out / "manifest.json").read_text())["parts"]
    except (OSError, ValueError):
        return []


def run(tmp_path: Path, text: str, name: str = "out", **kw) -> Path:
    spec = parse_study(text, where=tmp_path)
    out = tmp_path / name
    run_study(spec, out, progress=False, **{"workers": 1, "report": False, **kw})
    return out


def test_recorded_signals_equal_the_robot_run_alone_from_the_study_bit_for_bit(tmp_path):
    out = run(tmp_path, MC + RECORD, report=True)
    df = load_signals(out)
    assert sorted(df["robot"].unique().tolist()) == RECORDED
    assert list(df.columns) == ["robot", "t", "x_m", "theta", "gyro", "V_RD"]  # engine order
    assert df.attrs["units"] == {"robot": "1", "t": "s", "x_m": "m", "theta": "rad",
                                 "gyro": "rad/s", "V_RD": "V"}  # fmt: skip
    for k in RECORDED:
        config, _ = rerun_config(out, k)
        alone = simulate(config)  # every signal, every tick
        mine = df[df["robot"] == k]
        assert np.array_equal(mine["t"].to_numpy(), alone.t[::5])
        for s in SIGNALS:
            assert np.array_equal(mine[s].to_numpy(), alone[s][::5, 0]), (k, s)
        # The same robot asked with the same Record: the same samples.
        again = simulate(config.with_overrides(record=Record(tuple(SIGNALS), every=5)))
        for s in SIGNALS:
            assert np.array_equal(mine[s].to_numpy(), again[s][:, 0]), (k, s)
    # The command line's own file (result.parquet), tolerance 0.
    for k in (4, 6):
        rep = tmp_path / f"r{k}"
        assert main(["simulate", "--from-study", str(out), "--robot", str(k), "--out",
                     str(rep), "--no-animation", "--format", "json"]) == 0  # fmt: skip
        cli = pq.read_table(rep / "result.parquet").to_pandas()
        mine = df[df["robot"] == k].reset_index(drop=True)
        for s in ["t", *SIGNALS]:
            assert np.array_equal(mine[s].to_numpy(), cli[s].to_numpy()[::5]), (k, s)
    # The recorded robots really differ (the test is not comparing one robot to itself).
    assert len({float(df[df["robot"] == k]["theta"].iloc[3]) for k in RECORDED}) == 4
    # The report draws them, in both languages, and links the file.
    for page, fig in (("report.html", "signals.png"), ("report.fr.html", "signals.fr.png")):
        text = (out / "report" / page).read_text(encoding="utf-8")
        assert f'src="{fig}"' in text and "signals.parquet" in text
        assert (out / "report" / fig).stat().st_size > 10_000
    assert "Signaux enregistrés" in (out / "report" / "report.fr.html").read_text("utf-8")


def test_run_configs_the_path_after_a_refused_batch_records_the_wanted_robots(tmp_path):
    # run_configs, the fallback when the engine refuses a batch: the wanted robots' rows
    # carry their samples, equal to their runs alone; the others carry none.
    from geeros.study.chunk import base_config, robot_config, run_configs

    spec = parse_study(MC + RECORD, where=tmp_path)
    base = base_config(spec)
    configs = [robot_config(spec, base, {"params.M": m, "params.R_m": 3.0,
                                         "initial.theta_deg": th, "push.force_N": 1.0}, k)
               for k, m, th in ((4, 0.9, 5.0), (5, 1.1, -3.0), (6, 1.0, 8.0))]  # fmt: skip
    assert spec.record is not None
    rows = run_configs([*configs, None], spec.record, [True, False, True, True])
    assert "signals" not in rows[1] and rows[3]["status"] == "invalid"
    assert "signals" not in rows[3]
    for c, row in ((configs[0], rows[0]), (configs[2], rows[2])):
        alone = simulate(c)
        assert np.array_equal(row["signals"]["t"], alone.t[::5])
        for s in SIGNALS:
            assert np.array_equal(row["signals"][s], alone[s][::5, 0]), s
    assert not np.array_equal(rows[0]["signals"]["theta"], rows[2]["signals"]["theta"])


def test_without_record_a_study_keeps_no_signal_and_the_loader_says_so(tmp_path):
    out = run(tmp_path, MC, report=True)
    assert not (out / "signals.parquet").exists() and not (out / "signals").exists()
    assert not (out / "report" / "signals.png").exists()
    assert "signals.parquet" not in (out / "report" / "report.html").read_text("utf-8")
    with pytest.raises(StudyError, match=r"recorded no signal \(add a \[record\] table\)"):
        load_signals(out)


def test_the_loader_selects_robots_and_signals_and_gives_xarray_the_same_numbers(tmp_path):
    out = run(tmp_path, MC + RECORD)
    full = load_signals(out)
    some = load_signals(out, robots=[6, 0], signals=["theta"])
    assert list(some.columns) == ["robot", "t", "theta"]
    assert sorted(some["robot"].unique().tolist()) == [0, 6]
    ref = full[full["robot"].isin([0, 6])][["robot", "t", "theta"]].reset_index(drop=True)
    pd.testing.assert_frame_equal(some.reset_index(drop=True), ref)
    ds = load_signals(out, format="xarray")
    assert ds["theta"].dims == ("time", "robot") and ds["theta"].attrs["units"] == "rad"
    assert ds["robot"].values.tolist() == RECORDED and ds.attrs["every"] == 5
    for k in RECORDED:
        one = full[full["robot"] == k]
        assert np.array_equal(ds["V_RD"].sel(robot=k).values, one["V_RD"].to_numpy())
        assert np.array_equal(ds["time"].values, one["t"].to_numpy())
    # ... and the same rows as the merged file read by pandas itself.
    merged = pd.read_parquet(out / "signals.parquet")
    pd.testing.assert_frame_equal(merged, full, check_like=False)
    with pytest.raises(StudyError, match=r"robots \[2\]: not recorded"):
        load_signals(out, robots=[2])
    with pytest.raises(StudyError, match=r"signals \['omega'\]: the study recorded"):
        load_signals(out, signals=["omega"])
    with pytest.raises(StudyError, match="format = 'csv'"):
        load_signals(out, format="csv")


def test_a_killed_study_with_a_record_resumes_with_no_sample_lost_or_duplicated(tmp_path):
    text = (MC + RECORD).replace("robots = 8", "robots = 240").replace("chunk = 3", "chunk = 4")
    text = text.replace("robots = [1, 6]", "robots = [1, 6, 233]").replace(
        "stride = 4", "stride = 7"
    )
    path = write(tmp_path, text)
    out = tmp_path / "out"
    args = ["study", str(path), "--out", str(out), "--workers", "2", "--no-report",
            "--no-progress"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "geeros", *args], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    deadline = time.monotonic() + 60
    while len(_parts(out)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    done = _parts(out)
    assert 3 <= len(done) < 60, "the study must be stopped midway"
    # Each listed chunk lists its signals part, which is whole (written before the entry).
    for p in done:
        wanted = [k for k in range(p["start"], p["stop"]) if k % 7 == 0 or k in (1, 6, 233)]
        if wanted:
            part = pq.read_table(out / p["signals"]).to_pandas()
            assert sorted(set(part["robot"])) == wanted
            assert len(part) == len(wanted) * 31  # 1.5 s at 10 ms, every 5th tick
        else:
            assert "signals" not in p
    # The loader reads a stopped study's completed chunks.
    partial = load_signals(out)
    assert set(partial["robot"]) <= {k for p in done for k in range(p["start"], p["stop"])}
    again = subprocess.run([sys.executable, "-m", "geeros", *args], capture_output=True,
                           timeout=180)  # fmt: skip
    assert again.returncode == 0, again.stderr
    got = load_signals(out)
    expected = sorted({*range(0, 240, 7), 1, 6, 233})
    assert sorted(got["robot"].unique().tolist()) == expected
    assert not got.duplicated(["robot", "t"]).any() and len(got) == len(expected) * 31
    # Identical to an uninterrupted run with another chunk size, in one process.
    ref = run(tmp_path, text, name="ref", chunk=16)
    pd.testing.assert_frame_equal(load_signals(ref), got)


def _bad(text: str) -> str:
    return MC + textwrap.dedent(text)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (_bad('[record]\nsignals = ["theta"]\nfirst = 2\nrobot = [1]\n'),
         "record.robot: unknown key; allowed: signals, robots, first, sample, stride, every"),
        (_bad('[record]\nsignals = ["theta", "tilt"]\nfirst = 2\n'),
         "record.signals[1]: unknown signal 'tilt'; known: x_m, y_m, psi, theta_m, theta,"),
        (_bad('[record]\nsignals = ["i_RD"]\nfirst = 2\n'),
         "record.signals[0]: 'i_RD' is a state of the inductance variant only"),
        (_bad("[record]\nfirst = 2\n"), "record: missing key 'signals'"),
        (_bad("[record]\nsignals = []\nfirst = 2\n"), "record.signals: must be a non-empty list"),
        (_bad('[record]\nsignals = ["theta"]\nrobots = [0, 8]\n'),
         "record.robots[1]: robot 8 out of range: the study's robots are 0 .. 7"),
        (_bad('[record]\nsignals = ["theta"]\nrobots = [-1]\n'), "record.robots[0]"),
        (_bad('[record]\nsignals = ["theta"]\nfirst = 9\n'),
         "record.first: = 9: the study has 8 robots"),
        (_bad('[record]\nsignals = ["theta"]\nsample = 0\n'), "record.sample"),
        (_bad('[record]\nsignals = ["theta"]\nfirst = 2\nevery = 0\n'), "record.every"),
        (_bad('[record]\nsignals = ["theta"]\nstride = 0\n'), "record.stride"),
        (_bad('[record]\nsignals = ["theta"]\n'), "record: which robots?"),
    ],
)  # fmt: skip
def test_bad_record_tables_are_refused_with_the_line_and_nothing_written(tmp_path, capsys, text,
                                                                          message):  # fmt: skip
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    # The line of the offending key (the [record] header for a table-wide problem).
    lines = path.read_text().splitlines()
    line = int(err.split("study.toml:", 1)[1].split(":", 1)[0])
    key = message.split(":")[0].split(".")[-1].split("[")[0]
    assert lines[line - 1].lstrip("[").startswith(key), (line, lines[line - 1])
    assert not out.exists()


def test_an_absurd_record_is_refused_by_the_memory_estimate_before_the_run(tmp_path, capsys):
    # 1,000 robots x 360,001 samples (an hour at 10 ms) x 8 states x 8 bytes: about 21 GiB.
    text = MC.replace("duration = 1.5", "duration = 3600").replace("robots = 8", "robots = 5000")
    signals = json.dumps([*("x_m y_m psi theta_m theta v_m omega xi").split()])
    absurd = text + f"[record]\nsignals = {signals}\nfirst = 1000\n"
    path = write(tmp_path, absurd)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "record: 1000 recorded robots: this run needs about" in err, err
    assert "over the limit of 2,048 MiB" in err
    assert not out.exists()
    # Every 100th tick of 10 robots fits (3,601 samples): accepted by the same estimate.
    parse_study(text + f"[record]\nsignals = {signals}\nfirst = 10\nevery = 100\n")
    # One chunk's batch is checked too (its robots' own cost grows with the chunk): 512
    # robots under a 1 MiB limit are refused before anything is written, 3 are not.
    spec = parse_study(MC + RECORD)
    small = replace(spec, base=replace(spec.base, config=spec.base.config.with_overrides(
        max_memory=2**20)))  # fmt: skip
    check_record_memory(small, 3)
    with pytest.raises(StudyError, match=r"\[record\] with chunks of 512 robots \(4 recorded\)"):
        run_study(small, tmp_path / "chunked", chunk=512, workers=1, progress=False)
    assert not (tmp_path / "chunked").exists()


def test_a_random_sample_is_the_study_seeds_and_a_region_records_by_stride(tmp_path):
    a = parse_study(MC + '[record]\nsignals = ["theta"]\nsample = 3\n')
    b = parse_study(MC.replace("seed = 3", "seed = 4") + '[record]\nsignals = ["theta"]\n'
                    "sample = 3\n")  # fmt: skip
    assert a.record is not None and b.record is not None
    assert len(a.record.ids) == 3 and set(a.record.ids) <= set(range(8))
    assert a.record.ids == parse_study(MC + '[record]\nsignals = ["theta"]\nsample = 3\n'
                                       ).record.ids  # fmt: skip
    assert a.record.ids != b.record.ids  # seeds 3 and 4 draw different samples
    region = """
    [study]
    name = "roa"
    [base]
    scenario = "balance"
    duration = 0.5
    [region]
    x = "initial.theta_deg"
    y = "initial.omega_degps"
    x_range = [-60, 60]
    y_range = [-200, 200]
    points = [3, 3]
    refine = 1
    [record]
    signals = ["theta"]
    stride = 5
    """
    path = write(tmp_path, region, "roa.toml")
    out = tmp_path / "roa"
    run_study(load_study(path), out, chunk=4, workers=1, progress=False, report=False)
    n = pq.read_metadata(out / "robots.parquet").num_rows
    assert n > 9, "the refinement round ran"
    assert sorted(load_signals(out)["robot"].unique().tolist()) == list(range(0, n, 5))
