"""``geeros simulate``: the report on disk, the summary, exit codes, nothing half-written."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from geeros.cli import main
from geeros.cli.simulate_cmd import Progress
from geeros.i18n import set_language
from geeros.sim.engine import simulate
from geeros.sim.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def english():
    # `--lang fr` sets the process-wide language; keep each test independent of the others.
    set_language("en")
    yield
    set_language(None)


def run_cli(args: list[str]) -> int:
    """Exit code whether it comes back as a return value or as argparse's SystemExit."""
    try:
        return main(args)
    except SystemExit as exc:
        return int(exc.code or 0)


def test_readme_first_command(tmp_path, monkeypatch, capsys):
    # The README's command, from a fresh directory: report with animation in out/default.
    monkeypatch.chdir(tmp_path)
    assert (
        run_cli(["simulate", str(REPO / "scenarios" / "default.toml"), "--out", "out/default"]) == 0
    )
    out = capsys.readouterr().out
    report = tmp_path / "out" / "default" / "report.html"
    assert f"Report: {Path('out/default/report.html')}" in out or str(report) in out
    assert "stayed up" in out
    for name in (
        "report.html",
        "report.fr.html",
        "report.md",
        "animation.gif",
        "summary.json",
        "result.csv",
        "result.parquet",
        "tilt.png",
        "path.fr.png",
    ):
        assert (tmp_path / "out" / "default" / name).is_file(), name
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["default"]


def test_summary_matches_a_rerun(tmp_path, capsys):
    out = tmp_path / "bal"
    args = [
        "simulate",
        "balance",
        "--out",
        str(out),
        "--duration",
        "2",
        "--no-animation",
        "--format",
        "json",
    ]
    assert run_cli(args) == 0
    printed = json.loads(capsys.readouterr().out)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    # Same scenario, same seed: the engine is deterministic, so the metrics are equal.
    expected = simulate(load_scenario("balance").to_config(duration=2.0)).metrics()
    for got in (summary["metrics"], printed["metrics"]):
        for key, want in expected[0].items():
            if isinstance(want, float) and math.isnan(want):
                assert got[0][key] is None
            else:
                assert got[0][key] == want, key
    assert printed["report"] == str(out / "report.html")
    assert not (out / "animation.gif").exists()


def test_csv_first_column_is_time(tmp_path):
    out = tmp_path / "bal"
    assert (
        run_cli(["simulate", "balance", "--out", str(out), "--duration", "1", "--no-animation"])
        == 0
    )
    header = (out / "result.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[0] == "t (s)"
    table = np.loadtxt(out / "result.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 0], np.arange(101) * 0.01, atol=1e-12)
    res = simulate(load_scenario("balance").to_config(duration=1.0))
    k = [c.split(" (")[0] for c in header].index("theta")
    # Written with 10 significant digits.
    np.testing.assert_allclose(table[:, k], res["theta"][:, 0], rtol=1e-9, atol=1e-15)


def test_fall_is_a_result(tmp_path, capsys):
    out = tmp_path / "fall"
    assert run_cli(["simulate", "fall", "--out", str(out), "--no-animation"]) == 0
    text = capsys.readouterr().out
    assert "FELL at t = " in text
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["metrics"][0]["fell"] is True
    assert summary["metrics"][0]["fall_time_s"] > 2.0  # the push is at 2 s


def test_french_summary_and_report(tmp_path, capsys):
    out = tmp_path / "fr"
    args = [
        "simulate",
        "balance",
        "--out",
        str(out),
        "--duration",
        "1",
        "--no-animation",
        "--lang",
        "fr",
        "--report-lang",
        "fr",
    ]
    assert run_cli(args) == 0
    text = capsys.readouterr().out
    assert "resté debout" in text and "Rapport :" in text
    page = (out / "report.fr.html").read_text(encoding="utf-8")
    assert "Rapport de simulation" in page and "Résumé" in page and "Événements" in page
    assert not (out / "report.html").exists()


def test_controller_option(tmp_path, capsys):
    out = tmp_path / "lqr"
    args = [
        "simulate",
        "balance",
        "--controller",
        "lqr",
        "--out",
        str(out),
        "--duration",
        "2",
        "--no-animation",
        "--ideal-sensors",
        "--format",
        "json",
    ]
    assert run_cli(args) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["meta"]["controller"] == "lqr" and summary["meta"]["ideal_sensors"] is True


MALFORMED = """
[scenario]
name = "broken"
duration = 2.0
[sensors]
noize = true
"""


@pytest.mark.parametrize(
    "extra, files",
    [
        ([], {"bad.toml": MALFORMED}),
        ([], {"bad.toml": "[scenario\nname = 1"}),  # TOML syntax error
        (["--duration", "-1"], {}),
        (["--set", "W=-1"], {}),
        (["--set", "nonsense"], {}),
        (["--seed", "-3"], {}),
        (["--controller", "pid"], {}),
        (["--report-lang", "de"], {}),
    ],
)
def test_bad_input_exit_2_and_nothing_written(tmp_path, capsys, extra, files):
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    scenario = str(tmp_path / "bad.toml") if files else "balance"
    out = tmp_path / "report"
    assert run_cli(["simulate", scenario, "--out", str(out), "--no-animation", *extra]) == 2
    err = capsys.readouterr().err
    assert "error" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(files)


def test_malformed_scenario_names_the_key(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text(MALFORMED, encoding="utf-8")
    assert run_cli(["simulate", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "r")]) == 2
    assert "sensors.noize" in capsys.readouterr().err


def test_missing_scenario_and_foreign_out_dir(tmp_path, capsys):
    assert run_cli(["simulate", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "r")]) == 2
    assert "not found" in capsys.readouterr().err
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious", encoding="utf-8")
    assert run_cli(["simulate", "balance", "--out", str(mine), "--duration", "0.5"]) == 2
    assert (mine / "thesis.tex").read_text(encoding="utf-8") == "precious"
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]


def test_internal_failure_exit_1(tmp_path, monkeypatch, capsys):
    import geeros.sim.engine as engine

    def broken(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(engine, "simulate", broken)
    assert run_cli(["simulate", "balance", "--out", str(tmp_path / "r")]) == 1
    assert "internal error: solver exploded" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_progress_line():
    stream = io.StringIO()
    slow = Progress(stream, after_s=0.0, width=10)
    slow(0.5)
    slow(1.0)
    slow.close()
    text = stream.getvalue()
    assert "[#####     ]  50.0 %" in text and "[##########] 100.0 %" in text and text.endswith("\n")
    quiet = io.StringIO()
    fast = Progress(quiet, after_s=3600.0)
    fast(1.0)
    fast.close()
    assert quiet.getvalue() == ""
