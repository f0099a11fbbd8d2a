"""Streaming results: metrics reduced as the run goes, only the asked-for signals kept.

The compiled engine reduces each robot's metrics in C (``geeros.robot.FAST_METRICS``);
:meth:`SimResult.metrics` must give exactly what :meth:`SimResult.signal_metrics`
computes from the full signals (the definitions of ``geeros.sim.result``), for runs that
start late, fall, are pushed and carry payloads. A :class:`Record` keeps chosen signals,
chosen robots, every n-th tick: the same numbers as the slices of a full run.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from geeros.errors import GeerosInputError
from geeros.params import preset
from geeros.sim import fast
from geeros.sim.disturbances import Payload, Push
from geeros.sim.engine import SimConfig, simulate
from geeros.sim.result import Record
from geeros.sim.scenario import load_scenario
from geeros.sim.sensors import SensorConfig

TILT = [0.0, 0.0, 0.0, 0.0, math.radians(5.0), 0.0, 0.0, 0.0]


def same_rows(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra.keys() == rb.keys()
        for key, value in rb.items():
            # exact, NaN equal to NaN (the streamed sums run in the same order)
            assert ra[key] == value or (value != value and ra[key] != ra[key]), key


def configs() -> list[SimConfig]:
    x0 = np.array([TILT, TILT, TILT])
    x0[1, 4] = -0.3  # leans back: a late start or a fall
    params = [preset(), preset().with_overrides({"M": 1.3}), preset()]
    return [
        load_scenario("default").to_config().with_overrides(n=2, duration=3.0),
        load_scenario("fall").to_config(),
        SimConfig(duration=3.0, x0=x0, start="lift", params=params, jitter=0.001,
                  pushes=[Push(1.0, np.array([0.0, 2.0, 9.0]), 0.1)],
                  payloads=[Payload(1.5, np.array([0.1, 0.2, 0.05]), 0.15, 0.01)]),
        SimConfig(duration=2.0, x0=TILT, sensors=SensorConfig(ideal=True), controller="lqr"),
    ]  # fmt: skip


@pytest.mark.parametrize("index", range(4))
@pytest.mark.parametrize("compiled", [True, False])
def test_streamed_metrics_equal_the_signal_metrics(index, compiled):
    res = simulate(configs()[index], fast=compiled)
    assert res.streamed is not None
    same_rows(res.metrics(), res.signal_metrics())
    # and the same on both paths
    other = simulate(configs()[index], fast=not compiled)
    same_rows(other.metrics(), res.metrics())


def test_a_study_records_no_signal_but_keeps_its_metrics():
    config = configs()[2]
    full = simulate(config, fast=True)
    bare = simulate(config.with_overrides(record=Record(signals=())), fast=True)
    assert bare.signals == {} and bare.t.size == 0
    same_rows(bare.metrics(), full.signal_metrics())
    assert bare.events == full.events and bare.status.tolist() == full.status.tolist()
    with pytest.raises(GeerosInputError, match="v_limit"):
        bare.metrics(v_limit=3.0)


@pytest.mark.parametrize("compiled", [True, False])
def test_record_keeps_chosen_signals_robots_and_ticks(compiled):
    config = configs()[2]
    full = simulate(config, fast=compiled)
    rec = Record(signals=("theta", "V_RD", "running"), robots=(2, 0), every=7)
    part = simulate(config.with_overrides(record=rec), fast=compiled)
    assert list(part.signals) == ["theta", "V_RD", "running"]
    np.testing.assert_array_equal(part.t, full.t[::7])
    np.testing.assert_array_equal(part.recorded, [0, 2])
    for name, values in part.signals.items():
        np.testing.assert_array_equal(values, full.signals[name][::7][:, [0, 2]])
    same_rows(part.metrics(), full.metrics())
    one = part.robot(2)
    np.testing.assert_array_equal(one.signals["theta"][:, 0], full.signals["theta"][::7, 2])
    with pytest.raises(IndexError, match="not recorded"):
        part.robot(1)
    df = part.to_pandas()
    assert sorted(set(df["robot"])) == [0, 2]


@pytest.mark.parametrize(
    ("record", "match"),
    [({"signals": ("tilt",)}, "unknown signal"), ({"every": 0}, "record.every"),
     ({"signals": "theta"}, "sequence"), ({"robots": (-1,)}, "record.robots")],
)  # fmt: skip
def test_bad_record_is_refused(record, match):
    with pytest.raises(GeerosInputError, match=match):
        SimConfig(record=record)


def test_record_robot_out_of_range():
    with pytest.raises(GeerosInputError, match="out of range"):
        simulate(SimConfig(duration=0.1, n=2, record=Record(robots=(5,))))


def test_supports_fails_closed_on_an_unknown_field():
    # A new SimConfig option the compiled engine does not know is refused, not ignored;
    # likewise a new sensor option.
    @dataclasses.dataclass(frozen=True)
    class Extended(SimConfig):
        wind_mps: float = 0.0

    why = fast.supports(Extended())
    assert not why and "wind_mps" in why.reason

    @dataclasses.dataclass(frozen=True)
    class NewSensors(SensorConfig):
        magnetometer: bool = False

    why = fast.supports(SimConfig(sensors=NewSensors()))
    assert not why and "magnetometer" in why.reason
    assert fast.supports(SimConfig())


def test_every_simconfig_field_has_a_check():
    # The table is complete for today's configuration (a new field must be added to it).
    assert {f.name for f in dataclasses.fields(SimConfig)} == set(fast.FIELD_CHECKS)


def test_no_import_circle_between_engine_and_fast():
    source = Path(fast.__file__).read_text()
    imported = {n.module for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)}
    assert "geeros.sim.engine" not in imported
    code = "import sys, geeros.sim.fast; print('geeros.sim.engine' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.strip() == "False"


def test_a_diverging_robot_is_reported_and_the_others_go_on():
    # The inductance variant with L = 1e-6 H is far too stiff for RK4 at 1 ms: non-finite.
    x0 = [0.0] * 4 + [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]
    params = [preset(), preset().with_overrides({"L": 1e-6})]
    res = simulate(SimConfig(duration=1.0, variant="inductance", x0=x0, params=params,
                             record=Record(signals=())))  # fmt: skip
    assert res.status.tolist() == ["ok", "diverged"]
    rows = res.metrics()
    assert math.isfinite(rows[0]["max_tilt_deg"]) and math.isfinite(rows[1]["final_x_m"])
