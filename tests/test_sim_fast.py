"""The compiled closed loop (``geeros.sim.fast``) reproduces the Python engine exactly.

The Python step code of :mod:`geeros.sim.engine` is the reference. The C loop writes every
expression in the NumPy code's order of operations, compiled without fused multiply-add
(``-ffp-contract=off``), with the same quantiser semantics (floor, round half to even,
trunc), the same generated plant kernels and the same random numbers; so the comparison
is bit for bit (tolerance 0), not within a tolerance: a single ulp of difference would flip
an encoder count or a PWM step somewhere in these runs and show up as a large difference.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from geeros.control.controllers import StateFeedbackController, StockController
from geeros.errors import GeerosInputError, UnsupportedConfigError
from geeros.params import preset
from geeros.sim import fast
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.disturbances import Payload, Push
from geeros.sim.engine import SimConfig, Simulation, simulate
from geeros.sim.references import Profile
from geeros.sim.result import SimResult
from geeros.sim.scenario import load_scenario
from geeros.sim.sensors import SensorConfig

SCENARIOS = sorted(p.stem for p in (Path(__file__).parents[1] / "scenarios").glob("*.toml"))
TILT = [0.0, 0.0, 0.0, 0.0, math.radians(5.0), 0.0, 0.0, 0.0]


def batch_params() -> list:
    """Three robots with different bodies (heavier, taller, the document's)."""
    p = preset("document")
    return [p.with_overrides({"M": 1.2}), p, p.with_overrides({"a": 0.12, "R": 0.033})]


def assert_same(config: SimConfig) -> tuple[SimResult, SimResult]:
    """Both paths on ``config``: identical signals (bit for bit), events, status, metrics."""
    ref = simulate(config, fast=False)
    out = simulate(config, fast=True)
    assert list(out.signals) == list(ref.signals)
    assert out.units == ref.units
    np.testing.assert_array_equal(out.t, ref.t)
    for name, values in ref.signals.items():
        # Tolerance 0: see the module docstring.
        np.testing.assert_array_equal(out.signals[name], values, err_msg=name, strict=True)
    assert out.events == ref.events
    assert out.status.tolist() == ref.status.tolist()
    for m_out, m_ref in zip(out.metrics(), ref.metrics(), strict=True):
        assert m_out.keys() == m_ref.keys()
        for key, value in m_ref.items():
            assert m_out[key] == value or (value != value and m_out[key] != m_out[key]), key
    assert out.meta == ref.meta
    return ref, out


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("ideal", [False, True])
def test_shipped_scenarios(name, ideal):
    config = load_scenario(name).to_config()
    if ideal:
        config = config.with_overrides(sensors=SensorConfig(ideal=True))
    ref, _ = assert_same(config)
    # The runs are not trivial: the robot moves and the program runs.
    assert np.ptp(ref.signals["theta"]) > 1e-3
    assert ref.signals["running"].any()


@pytest.mark.parametrize("variant", ["rigid", "inductance"])
def test_the_seeds_equations_too(variant):
    # Both sets of equations run through the compiled loop (a kernel table indexed by
    # equations and variant); a turning run so that the two really differ.
    x0 = np.zeros(10 if variant == "inductance" else 8)
    x0[4] = math.radians(5.0)
    base = SimConfig(x0=x0, duration=4.0, seed=2, variant=variant,
                     yaw_rate=Profile((0.0, 1.0, 1.0), (0.0, 0.0, math.radians(90.0))),
                     speed=Profile((0.0, 1.0, 1.0), (0.0, 0.0, 0.3)))  # fmt: skip
    seed, _ = assert_same(base.with_overrides(equations="seed"))
    exact, _ = assert_same(base)
    assert seed.meta["equations"] == "seed" and exact.meta["equations"] == "exact"
    assert np.max(np.abs(seed.signals["theta"] - exact.signals["theta"])) > 1e-6


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenarios_batch_jitter_delay(name):
    # Three robots with different parameters, per-robot jitter of the wake-up time (it
    # changes dt2 and splits the period) and a computation delay.
    config = (
        load_scenario(name)
        .to_config()
        .with_overrides(params=batch_params(), jitter=0.003, delay=0.002, seed=11)
    )
    ref, _ = assert_same(config)
    assert np.ptp(ref.signals["dt2"]) > 1e-4  # the jitter is really there
    # Different bodies give different trajectories (the batch is not one robot thrice).
    assert np.max(np.abs(ref.signals["theta"][:, 0] - ref.signals["theta"][:, 2])) > 1e-4


def test_scenarios_have_their_events():
    # The comparison covers fall, push and payload events (they occur in these scenarios).
    names = {ev.name for s in ("fall", "push", "payload")
             for ev in simulate(load_scenario(s).to_config(), fast=True).events}  # fmt: skip
    assert {"start", "fall", "push", "payload"} <= names
    assert simulate(load_scenario("fall").to_config(), fast=True).status.tolist() == ["fell"]


@pytest.mark.parametrize("controller", ["lqr", "place"])
def test_designed_controllers(controller):
    assert_same(SimConfig(duration=3.0, x0=TILT, controller=controller, params=batch_params(),
                          speed=Profile.constant(0.1), yaw_rate=Profile.constant(0.3)))  # fmt: skip


def test_controller_objects_with_multipliers():
    # Per-robot stock gains cannot be given (StockController's constructor resets it for one
    # robot); per-robot multipliers and per-robot state-feedback gains can.
    gains = {"Kpvx": -12.0, "Kixi": 3.0}
    config = SimConfig(duration=3.0, x0=TILT, n=3, controller=StockController(gains),
                       multipliers={"Kp2": np.array([1.0, 0.8, 1.2]), "Kixi2": 0.5},
                       speed=Profile((0.0, 1.0, 1.0), (0.0, 0.0, -0.2)),
                       yaw_rate=Profile((0.0, 1.5, 2.5), (0.0, 0.0, 0.5)))  # fmt: skip
    assert_same(config)
    sf = StateFeedbackController(
        [[-30.0, -18.0, -2.5, -8.0], [-28.0, -16.0, -2.2, -7.0]], [0.1, 2.0]
    )
    assert_same(SimConfig(duration=2.0, x0=TILT, n=2, controller=sf, multipliers={"Ki2": 0.9},
                          speed=Profile.constant(0.15)))  # fmt: skip


@pytest.mark.parametrize(
    "sensors",
    [
        SensorConfig(speed_window=False),
        SensorConfig(encoder_quantisation=False, quantisation=False, lowpass=False),
        SensorConfig(accel_contamination=False, encoder_relative=False, h_imu=0.05),
        SensorConfig(gyro_bias=False, accel_noise_density=0.0, window=4),
        # The sensors' timing and the driver's rounding, each switched off or varied.
        SensorConfig(imu_timing=False),
        SensorConfig(astar_phase=False, imu_register_hz=333.0),
        SensorConfig(imu_timing=False, astar_phase=False, accel_rounding=False, accel_offset=False),
        SensorConfig(lowpass=False, accel_contamination=False),
    ],
)
def test_sensor_options(sensors):
    assert_same(SimConfig(duration=2.0, x0=TILT, sensors=sensors, params=batch_params(),
                          seed=3, speed=Profile.constant(0.2)))  # fmt: skip


@pytest.mark.parametrize(
    "actuators",
    [
        ActuatorConfig(pwm=False),
        ActuatorConfig.ideal(),
        ActuatorConfig(discharge=0.3, limit=True, v_limit=4.0),
        ActuatorConfig(discharge=0.2, battery_read_s=0.37),
        ActuatorConfig(discharge=0.2, battery_read_s=None),
    ],
)
def test_actuator_options(actuators):
    assert_same(SimConfig(duration=2.0, x0=TILT, actuators=actuators, speed=Profile.constant(0.3)))


def test_inductance_variant_and_divergence():
    # A 1 uH motor makes RK4 at 1 ms unstable: robot 1 diverges and is frozen.
    x0 = [*TILT, 0.0, 0.0]
    params = [preset(), preset().with_overrides({"L": 1e-6})]
    ref, _ = assert_same(SimConfig(duration=1.0, variant="inductance", x0=x0, params=params))
    assert ref.status.tolist() == ["ok", "diverged"]


def test_lift_start_and_command_start():
    # Lifted from -10 deg with a push past vertical (2 rad/s carries the body to +4 deg;
    # 1.2 rad/s stops short of it, at -6 deg): Geeros.py's level rule (signe_ax = -1 at
    # power-on) starts when ax = 9.81 thetames > 0, not at the first tick.
    x0 = [0.0, 0.0, 0.0, 0.0, math.radians(-10.0), 0.0, 2.0, 0.0]
    ref, _ = assert_same(SimConfig(duration=2.0, x0=x0, start="lift"))
    starts = [ev.t for ev in ref.events if ev.name == "start"]
    assert len(starts) == 1 and starts[0] > 0.0
    # Leaning forward at power-on: starts at the first tick; a batch where one robot leans
    # back (never starts, falls, lies) and one is pushed over (falls, lies, stays down).
    x0 = np.array([TILT, TILT, TILT])
    x0[1, 4] = -x0[1, 4]
    ref, _ = assert_same(SimConfig(duration=3.0, x0=x0, start="lift",
                                   pushes=[Push(1.0, np.array([0.0, 0.0, 8.0]), 0.1)]))  # fmt: skip
    assert ref.status.tolist() == ["ok", "fell", "fell"]
    starts = [(ev.t, ev.robot) for ev in ref.events if ev.name == "start"]
    assert starts[:2] == [(0.0, 0), (0.0, 2)]
    # A later start is the level rule on the ground after a fall read at -1 g, stopped by
    # the fall test in the same tick (docs/program.md): never a volt.
    falls = {(ev.t, ev.robot) for ev in ref.events if ev.name == "fall"}
    assert all(s in falls for s in starts[2:])
    assert np.all(ref.signals["V_RD"][:, 1:][ref.signals["running"][:, 1:] == 0] == 0.0)
    # start="command" never starts without the twin's command: the robot falls over.
    ref, _ = assert_same(SimConfig(duration=2.0, x0=TILT, start="command"))
    assert not ref.signals["running"].any() and ref.status.tolist() == ["fell"]


def test_pushes_and_payloads_in_detail():
    pushes = [
        Push(0.505, np.array([1.0, 2.0]), 0.123, height_m=0.05, lateral_offset_m=0.03),
        Push(0.6, 1.0, 0.05, direction="back"),
        Push(1.5, 0.5, 0.2),
    ]
    payloads = [Payload(1.0, 0.05, 0.1, 0.01), Payload(1.0, np.array([0.02, 0.03]), 0.05),
                Payload(0.3, 0.01, 0.08, -0.02)]  # fmt: skip
    config = SimConfig(duration=2.5, x0=TILT, n=2, pushes=pushes, payloads=payloads,
                       jitter=0.002, robot_ids=[4, 1])  # fmt: skip
    ref, _ = assert_same(config)
    assert sum(ev.name == "payload" for ev in ref.events) == 6
    assert sum(ev.name == "push" for ev in ref.events) == 6


def test_event_buffer_regrows(monkeypatch):
    # Room for one event only: the loop counts the others and runs again with room.
    monkeypatch.setattr(fast, "_initial_capacity", lambda n: 1)
    _ref, out = assert_same(load_scenario("fall").to_config().with_overrides(params=batch_params()))
    assert len(out.events) > 2


def test_auto_uses_the_fast_path(monkeypatch):
    calls = []
    real = fast.run
    monkeypatch.setattr(fast, "run", lambda sim, **kw: calls.append(sim) or real(sim, **kw))
    simulate(SimConfig(duration=0.2))
    assert len(calls) == 1
    simulate(SimConfig(duration=0.2, fast=False))
    simulate(SimConfig(duration=0.2, estimator="kalman"))  # not ported: Python
    assert len(calls) == 1


class _Zero:
    name = "zero"

    def reset(self, n):
        self.n = n

    def step(self, meas, ref, dt):
        return np.zeros((self.n, 2))


class _MyStock(StockController):
    pass


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ({"controller": _Zero()}, "controller _Zero is custom Python code"),
        ({"controller": _MyStock()}, "controller _MyStock is custom Python code"),
        ({"estimator": "kalman"}, "estimator kalman is not ported"),
        ({"solver": "adaptive"}, "solver 'adaptive' is not ported"),
        ({"backend": "numpy"}, "backend 'numpy'"),
        ({"speed": lambda t: 0.1}, "speed is not a Profile"),
    ],
)
def test_supports_refuses_what_is_not_ported(changes, reason):
    config = SimConfig(duration=0.1).with_overrides(**changes)
    why = fast.supports(config)
    assert not why and why.reason.startswith(reason)
    with pytest.raises(GeerosInputError, match="fast=True"):
        simulate(config, fast=True)
    with pytest.raises(UnsupportedConfigError, match="cannot run"):
        fast.run(Simulation(config))


def test_supports_accepts_the_common_configuration():
    assert fast.supports(load_scenario("default").to_config())
    assert fast.supports(SimConfig(controller="lqr", start="lift", variant="inductance"))


def test_bad_fast_option():
    with pytest.raises(GeerosInputError, match="fast"):
        simulate(SimConfig(duration=0.1), fast="yes")


def test_invalid_config_errors_as_in_python():
    with pytest.raises(GeerosInputError, match="whole multiple"):
        simulate(SimConfig(duration=0.1, control_dt=0.0105), fast=True)


def test_profile_samples_equal_the_scalar_call():
    p = Profile.from_segments([{"t": 0.3, "value": 10.0}, {"t": 0.5, "ramp_to": -7.0,
                               "duration": 0.37}, {"t": [1.0, 1.1, 1.1, 1.4],
                               "value": [1.0, 2.0, 3.0, -1.0]}], scale=0.013)  # fmt: skip
    t = np.arange(200) * 0.01
    np.testing.assert_array_equal(fast.profile_samples(p, t), [p(float(tk)) for tk in t])
    np.testing.assert_array_equal(fast.profile_samples(Profile(), t), np.zeros(200))


def test_compiled_batch_reports_progress_per_block_and_the_same_result(monkeypatch):
    # A long batch shows progress: the compiled loop reports the fraction of robots done
    # about every 1 % (every 2 of 250 robots), as each block of GEEROS_BLOCK = 8 robots
    # finishes (each crosses a multiple of 2): on one thread 31 full blocks and the last 2
    # robots; on two, reports of blocks finishing together merge, still increasing to
    # exactly 1. Reporting does not change the result.
    cfg = SimConfig(duration=0.5, seed=3)
    seen: list[float] = []
    monkeypatch.setenv("GEEROS_THREADS", "1")
    with_progress = simulate(cfg, n=250, progress=seen.append, fast=True)
    assert len(seen) == 32 and seen[0] == pytest.approx(8 / 250) and seen[-1] == 1.0
    assert all(b > a for a, b in itertools.pairwise(seen))
    monkeypatch.setenv("GEEROS_THREADS", "2")
    seen = []
    simulate(cfg, n=250, progress=seen.append, fast=True)
    assert 16 <= len(seen) <= 32 and seen[-1] == 1.0
    assert all(b > a for a, b in itertools.pairwise(seen))
    plain = simulate(cfg, n=250, fast=True)
    for k in plain.signals:
        assert np.array_equal(with_progress.signals[k], plain.signals[k]), k


WHOLE_PERIOD = SensorConfig(imu_timing=False, astar_phase=False)


@pytest.mark.parametrize("sensors", [SensorConfig(), WHOLE_PERIOD], ids=["substeps", "period"])
def test_lockstep_blocks_do_not_change_a_robot(monkeypatch, sensors):
    # The batch driver runs robots in lockstep blocks of GEEROS_BLOCK = 8 (the last one
    # padded with copies of its last robot). 19 different robots (bodies, tilts, one that
    # falls to the ground early and lies frozen beside running lanes), realistic sensors
    # with jitter (each lane splits its period at its own physics step) and a delay: in one
    # batch on 1 and 2 threads, reversed, and in other batch sizes (so in other blocks,
    # other lanes, other pads), every robot's signals, events and status are the same bit
    # for bit, and equal the Python engine's. With the IMU and A-Star timed the period is
    # integrated one physics step at a time (substeps); without, in one or two calls per
    # block, or step by step when the lanes' splits differ.
    n = 19
    rng = np.random.default_rng(7)
    p = preset("document")
    masses, heights = 1.0 + 0.2 * rng.random(n), 0.1 + 0.03 * rng.random(n)
    params = [p.with_overrides({"M": float(m), "a": float(a)})
              for m, a in zip(masses, heights, strict=True)]  # fmt: skip
    x0 = np.zeros((n, 8))
    x0[:, 4] = np.radians(rng.uniform(-8.0, 8.0, n))
    x0[5, 4] = math.radians(60.0)  # falls at once
    cfg = SimConfig(duration=0.6, params=params, x0=x0, jitter=0.002, delay=0.003, seed=5,
                    robot_ids=np.arange(n), sensors=sensors)  # fmt: skip

    def sub(idx: list[int]) -> SimConfig:
        return cfg.with_overrides(params=[params[i] for i in idx], x0=x0[idx],
                                  robot_ids=np.array(idx))  # fmt: skip

    monkeypatch.setenv("GEEROS_THREADS", "1")
    assert Simulation(cfg).sensors.needs_substeps == (sensors.imu_timing or sensors.astar_phase)
    one = simulate(cfg, fast=True)
    assert one.status[5] == "fell" and (one.status == "ok").sum() >= 10
    monkeypatch.setenv("GEEROS_THREADS", "2")
    two = simulate(cfg, fast=True)
    rev = list(range(n))[::-1]
    reversed_ = simulate(sub(rev), fast=True)
    parts = [(idx, simulate(sub(idx), fast=True)) for idx in ([5], [18, 2, 9], list(range(3, 12)))]
    oracle = simulate(cfg, fast=False)
    for name in one.signals:
        np.testing.assert_array_equal(two.signals[name], one.signals[name], err_msg=name)
        np.testing.assert_array_equal(reversed_.signals[name], one.signals[name][:, rev])
        for idx, res in parts:
            np.testing.assert_array_equal(res.signals[name], one.signals[name][:, idx])
        np.testing.assert_array_equal(oracle.signals[name], one.signals[name], err_msg=name)
    assert one.events == two.events == oracle.events
    assert one.status.tolist() == two.status.tolist() == oracle.status.tolist()
    assert reversed_.status.tolist() == one.status[rev].tolist()


def test_the_batch_driver_through_block_kernels():
    # The period integrated by the block kernels (coefficients per lane): the same numbers
    # as the Python engine, substeps or not, with jitter, payloads (coefficients recomputed
    # when a lane's stage changes), a partial last block, and the seed's inductance kernel.
    load = Payload(0.2, 0.3, 0.1, 0.01)
    for sensors in (SensorConfig(), WHOLE_PERIOD, SensorConfig(ideal=True)):
        assert_same(SimConfig(n=11, duration=0.5, params=batch_params() * 3 + batch_params()[:2],
                              x0=TILT, jitter=0.002, seed=6, sensors=sensors,
                              payloads=(load,)))  # fmt: skip
    assert_same(SimConfig(n=3, duration=0.3, variant="inductance", equations="seed",
                          x0=[*TILT, 0.0, 0.0]))  # fmt: skip
