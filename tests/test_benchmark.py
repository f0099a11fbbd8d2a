"""The closed-loop benchmark runs, in a reduced form, and both paths agree.

No assertion on wall-clock times (machine-dependent); the ratio is printed by
``python benchmarks/bench_closed_loop.py``.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_closed_loop.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_closed_loop", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_closed_loop"] = module
    spec.loader.exec_module(module)
    return module


def test_reduced_benchmark_agrees(bench):
    r = bench.run(duration=2.0, repeat=1)
    assert math.isfinite(r.ratio) and r.ratio > 0
    assert r.diff_quantised.shape == (8,) and r.diff_smooth.shape == (8,)
    # Quantisers on: within a few encoder counts; off: integrator precision.
    assert np.all(r.diff_quantised <= bench.TOLERANCE_QUANTISED), r.diff_quantised
    assert np.all(r.diff_smooth <= bench.TOLERANCE_SMOOTH), r.diff_smooth
    # The baseline really is another integrator (RK45 vs RK4): not bit-identical.
    assert np.max(r.diff_smooth) > 0.0
    assert r.agree


def test_baseline_follows_the_robot(bench):
    # The python-control loop balances the robot from 5 deg, like simulate does. Noise,
    # the gyro bias and the accelerometer offset off: with them the robot settles about a
    # tilt estimate that is off by their share (a degree for a few deg/s of bias).
    config = bench.scenario(2.0)
    config = config.with_overrides(sensors=config.sensors.with_switches(noise=False))
    states = bench.run_python_control(config)
    assert states.shape == (201, 8)
    assert abs(states[0, 4] - math.radians(5.0)) < 1e-15
    # The stock loop's slow poles (-1.09 +- 1.04j) bring the tilt back within half a
    # degree in 2 s (it reaches -2 deg on the way); an open loop would have fallen.
    assert abs(states[-1, 4]) < math.radians(0.5)


def test_main_prints_ratio(bench, capsys):
    assert bench.main(["--duration", "0.5", "--repeat", "1", "--batch", "3"]) == 0
    out = capsys.readouterr().out
    assert "ratio:" in out and "agree within tolerance: yes" in out
    assert "batch of 3 robots" in out


def test_program_figures_print_the_readmes_figures(capsys):
    # benchmarks/program_figures.py measures the README's figures about the simulated
    # program; the README quotes these lines (the yaw mismatch is 45 * 0.14 / 0.17 = 37.06).
    path = BENCH.with_name("program_figures.py")
    spec = importlib.util.spec_from_file_location("program_figures", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main([]) == 0
    out = capsys.readouterr().out
    assert "the robot turns at 37.1 deg/s, the program reads 45.0 deg/s" in out
    assert "Geeros.py (no clip, +-V_batt): largest recovered tilt 39.7 deg" in out
    assert "least damped balance pair -1.43 +- 9.14j" in out
    assert "excursion 1.8 cm" in out
