"""The compiled per-tick step driver (``geeros.sim.fast.Stepper``) against the Python step code.

The :class:`~geeros.sim.engine.Simulation` steps the Python code (the reference); the
stepper runs the same ticks through ``geeros_fast_step`` (the phase functions the batch
driver runs, in lockstep blocks). Driven side by side through starts, pushes, a payload put
on while running, multiplier changes, set-point commands with the 2 s timeout, sense then
step, external voltages and a fall to the ground, every signal and the state agree with
tolerance 0 at every tick (see ``tests/test_sim_fast.py`` for why bit for bit).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from geeros.errors import GeerosInputError, UnsupportedConfigError
from geeros.sim import fast
from geeros.sim.disturbances import Payload, Push
from geeros.sim.engine import SimConfig, Simulation
from geeros.sim.references import CommandTimeout
from geeros.sim.sensors import SensorConfig

TILT = [0.0, 0.0, 0.0, 0.0, math.radians(4.0), 0.0, 0.0, 0.0]
PROGRAM_EVENTS = ("start", "fall", "diverged")


def assert_tick(ref: dict, out: dict, k: int, row: int = 0) -> None:
    """Every signal the stepper gives equals the engine's (tolerance 0)."""
    for name, values in out.items():
        if name in ref:
            np.testing.assert_array_equal(values[row] if values.ndim == 2 else values,
                                          np.asarray(ref[name], float),
                                          err_msg=f"tick {k}: {name}")  # fmt: skip


def program_events(sim: Simulation) -> list:
    return [e for e in sim.events if e.name in PROGRAM_EVENTS and e.detail != "placed by hand"]


CONFIGS = {
    "ideal": SimConfig(n=3, x0=TILT, sensors=SensorConfig(ideal=True), duration=6.0),
    "realistic": SimConfig(n=3, x0=TILT, jitter=0.002, delay=0.002, seed=8, duration=6.0),
    "period": SimConfig(n=3, x0=TILT, seed=2, duration=6.0,
                        sensors=SensorConfig(imu_timing=False, astar_phase=False)),
    "lqr": SimConfig(n=2, x0=TILT, controller="lqr", seed=4, duration=6.0),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_stepper_equals_the_python_step_code_tick_by_tick(name):
    cfg = CONFIGS[name]
    sim = Simulation(cfg)
    st = fast.Stepper(Simulation(cfg))
    commands: CommandTimeout | None = None
    T = cfg.control_dt
    for k in range(600):
        t = sim.t
        assert st.t == t
        if k == 30:  # a push from now on, on both
            sim.push(1.5, 0.2)
            st.push(Push(t, 1.5, 0.2, None, "forward", 0.0))
        if k == 60:  # a payload put on while running, with a forward offset
            sim.add_payload(0.3, 0.08, 0.01)
            st.add_payload(Payload(t, 0.3, 0.08, 0.01))
        if k == 80:  # the remote multipliers
            sim.set_gain_multipliers(Kp2=1.3, Kixi2=0.7)
            st.mult[...] = fast.gains_of(sim.program.controller)[1]
        if k == 100:  # set-point commands; they fall to 0 two seconds later
            sim.set_references(0.2, -0.4)
            commands = CommandTimeout(2.0)
            commands.command(t, 0.2, -0.4)
        refs = (None, None) if commands is None else commands.references(t)
        received = commands is not None
        u = np.array([[0.4, -0.3], [0.1, 0.2], [0.0, 0.5]])[: cfg.n] if 150 <= k < 160 else None
        if k % 7 == 0:  # the program's first half alone, then the tick
            sensed_ref = sim.sense()
            sensed = st.sense(*refs, received=received)
            assert_tick(sensed_ref, {n: v for n, v in sensed.items() if n in sensed_ref}, k)
        if k == 420:  # a shove that throws the robots to the ground
            sim.push(40.0, 0.15)
            st.push(Push(t, 40.0, 0.15, None, "forward", 0.0))
        if k == 470:  # all lie on the ground; a new command before they are lifted
            assert sim.frozen.all() and st.fallen.all() and not st.running.any()
            assert sim.fallen.tolist() == st.fallen.tolist()
            sim.set_references(0.1, 0.3)
            commands.command(t, 0.1, 0.3)
            refs = commands.references(t)
        if k == 480:  # lifted: upright at rest where they lie, started at the next tick
            sim.start()
            assert st.start().all()
            np.testing.assert_array_equal(st.x, sim.x)
        if k == 530:  # robot 0 put down by hand, tilted, its program restarted
            pose = np.zeros(sim.n_x)
            pose[4] = math.radians(-3.0)
            mask = np.arange(cfg.n) == 0
            sim.place(mask, pose)
            st.place(mask, pose)
            np.testing.assert_array_equal(st.x, sim.x)
        ref = sim.step(u)
        out = st.step(1, *refs, u=None if u is None else u[None], received=received)
        assert_tick(ref, {n: v[0] for n, v in out.items()}, k)
        if commands is not None and st.state["started"].any():
            commands.vxref = commands.xiref = 0.0  # Geeros.py zeroes x1, x2 at a start
        np.testing.assert_array_equal(st.x, sim.x, err_msg=f"tick {k}: x")
        assert st.state["frozen"].astype(bool).tolist() == sim.frozen.tolist()
        assert [("ok", "fell", "diverged")[s] for s in st.state["status"]] == sim.status.tolist()
        assert st.events == program_events(sim), k
        assert st.running.tolist() == sim.running.tolist()
        assert st.fallen.tolist() == sim.fallen.tolist()
    assert [e.t for e in st.events if e.name == "start"].count(480 * T) == cfg.n
    assert not sim.frozen.any() and sim.running.all()  # balancing again after the lift
    assert T == 0.01
    with pytest.raises(GeerosInputError, match="already running"):
        st.start()


def test_several_ticks_per_call_equal_single_ticks():
    # k ticks in one call (a block of robots advanced k periods) equal k calls of one.
    cfg = CONFIGS["realistic"]
    one, many = fast.Stepper(Simulation(cfg)), fast.Stepper(Simulation(cfg))
    singles = [one.step() for _ in range(40)]
    batch = many.step(40)
    for name, values in batch.items():
        np.testing.assert_array_equal(values, np.concatenate([s[name] for s in singles]))
    assert one.events == many.events and one.k == many.k == 40


def test_reset_starts_again_from_power_on():
    st = fast.Stepper(Simulation(CONFIGS["realistic"]))
    first = st.step(25)
    st.reset()
    np.testing.assert_array_equal(st.step(25)["theta"], first["theta"])


def test_stepper_refuses_what_the_compiled_engine_does_not_run():
    with pytest.raises(UnsupportedConfigError, match="kalman"):
        fast.Stepper(Simulation(SimConfig(estimator="kalman")))


def drive(sim: Simulation, script_ticks: int = 600) -> list[dict]:
    """The script of :func:`test_stepper_equals_the_python_step_code_tick_by_tick` through
    the Simulation API only; every tick's record and sensed tick, and the state."""
    ticks = []
    n = sim.n
    for k in range(script_ticks):
        if k == 30:
            sim.push(1.5, 0.2)
        if k == 60:
            sim.add_payload(0.3, 0.08, 0.01)
        if k == 80:
            sim.set_gain_multipliers(Kp2=1.3, Kixi2=0.7)
        if k == 100:
            sim.set_references(0.2, -0.4)
        if k == 420:
            sim.push(40.0, 0.15)
        if k == 470:
            sim.set_references(0.1, 0.3)
        if k == 480:
            sim.start()
        if k == 530:
            pose = np.zeros(sim.n_x)
            pose[4] = math.radians(-3.0)
            sim.place(np.arange(n) == 0, pose)
        sensed = sim.sense() if k % 7 == 0 else {}
        u = np.array([[0.4, -0.3], [0.1, 0.2], [0.0, 0.5]])[:n] if 150 <= k < 160 else None
        rec = sim.step(u)
        ticks.append({"sensed": sensed, "rec": rec, "x": sim.x.copy(),
                      "status": sim.status.tolist(), "frozen": sim.frozen.tolist(),
                      "running": sim.running.tolist(), "fallen": sim.fallen.tolist(),
                      "events": list(sim.events), "t": sim.t})  # fmt: skip
    return ticks


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_simulation_compiled_equals_the_python_step_code(name):
    # Simulation through the compiled step driver (the default when supported) against
    # Simulation on the Python step code (compiled=False), side by side through the same
    # commands: every record, sensed tick, state, status and event list, tolerance 0.
    cfg = CONFIGS[name]
    compiled, oracle = Simulation(cfg), Simulation(cfg, compiled=False)
    assert compiled.compiled and not oracle.compiled
    got, want = drive(compiled), drive(oracle)
    for k, (a, b) in enumerate(zip(got, want, strict=True)):
        for part in ("sensed", "rec"):
            assert list(a[part]) == list(b[part]), (k, part)
            for key, value in b[part].items():
                np.testing.assert_array_equal(a[part][key], value, err_msg=f"{k} {part} {key}")
        np.testing.assert_array_equal(a["x"], b["x"], err_msg=str(k))
        for key in ("status", "frozen", "running", "fallen", "events", "t"):
            assert a[key] == b[key], (k, key)
    assert {e.name for e in want[-1]["events"]} >= {"start", "fall", "push", "payload"}
    with pytest.raises(GeerosInputError, match="already running"):
        compiled.start()
    compiled.reset()
    oracle.reset()
    np.testing.assert_array_equal(compiled.step()["theta"], oracle.step()["theta"])


def test_compiled_simulation_is_refused_when_not_supported():
    assert not Simulation(SimConfig(estimator="kalman")).compiled
    assert not Simulation(SimConfig(fast=False)).compiled
    with pytest.raises(UnsupportedConfigError, match="kalman"):
        Simulation(SimConfig(estimator="kalman"), compiled=True)
