"""Closed-loop engine: integrator order, linear agreement, published poles, determinism, batch."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from geeros.control.program import stock_closed_loop
from geeros.errors import GeerosInputError
from geeros.model.numeric import GeerosModel
from geeros.params import preset
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.disturbances import Push
from geeros.sim.engine import SimConfig, Simulation, simulate
from geeros.sim.references import Profile
from geeros.sim.sensors import SensorConfig

X5 = [0, 0, 0, 0, math.radians(5.0), 0, 0, 0]


def test_rk4_is_fourth_order_by_step_halving():
    # Open loop from a tilted state with a constant input over 0.2 s: the error of RK4
    # with step h against a fine reference scales as h^4, so halving h divides it by 16.
    model = GeerosModel(preset(), backend="c")
    x0 = np.array([0, 0, 0, 0, 0.2, 0.1, 0.3, 0.5])
    u = np.array([1.0, 0.5])
    T = 0.2
    ref = model.step(x0, u, T / 3200, 3200)
    errs = [np.max(np.abs(model.step(x0, u, T / k, k) - ref)) for k in (10, 20, 40)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    # 4th order: 16 asymptotically; 13-19 allows for the pre-asymptotic terms at h = 20 ms.
    assert all(13.0 < r < 19.0 for r in ratios), ratios


def test_stock_closed_loop_poles_match_published_figures():
    # Seed / robot documentation: balance poles -9.21 +- 9.70j and -1.09 +- 1.04j with
    # ideal sensors (the brief's check: -9.2137 +- 9.7019j, -1.0921 +- 1.0361j).
    ev = np.linalg.eigvals(stock_closed_loop(preset("document")).A)
    for target in (-9.2137 + 9.7019j, -1.0921 + 1.0361j):
        for z in (target, target.conjugate()):
            assert np.min(np.abs(ev - z)) < 1e-3, (z, ev)
    # The yaw loop (Kixi = 2.14, Kpxi = 0) is stable: all six poles in the left half-plane.
    assert np.all(ev.real < 0)


def test_nonlinear_agrees_with_linear_closed_loop_for_small_tilt():
    # Ideal sensors, no actuator limits or quantisation: the nonlinear digital loop from a
    # 0.5 deg tilt against the discrete linear closed loop (same program, same ZOH).
    theta0 = math.radians(0.5)
    cfg = SimConfig(duration=4.0, x0=[0, 0, 0, 0, theta0, 0, 0, 0],
                    sensors=SensorConfig(ideal=True), actuators=ActuatorConfig.ideal())  # fmt: skip
    res = simulate(cfg)
    sys = stock_closed_loop(preset(), dt=0.01)
    z0 = np.zeros(7)
    z0[0] = theta0
    z0[4] = theta0  # the program starts its estimate at the first thetames
    # The estimate at tick 0 is (tau dt omega + dt theta + tau theta)/(dt + tau) = theta.
    lin = ct.forced_response(sys, T=res.t, U=np.zeros((2, len(res.t))), X0=z0)
    th_lin = lin.outputs[0]
    err = np.max(np.abs(res["theta"][:, 0] - th_lin))
    # Nonlinear terms are O(theta^2) relative: (0.0087 rad)^2 * theta0 ~ 7e-7 rad; allow
    # 1 % of theta0 (8.7e-5 rad), far below the response amplitude and far above rounding.
    assert err < 0.01 * theta0, err
    assert np.max(np.abs(th_lin)) > 0.5 * theta0  # the comparison is not of two zeros


def test_stock_with_realistic_sensors_balances_and_tracks_30_cm_s():
    cfg = SimConfig(
        duration=12.0,
        x0=X5,
        seed=7,
        speed=Profile.from_segments([{"t": 2.0, "value": 30.0}], scale=0.01),
    )
    res = simulate(cfg)
    assert res.status[0] == "ok"
    late = res.t >= 8.0  # 6 s after the step: the slow mode (1.09 rad/s) has decayed ~ e^-6
    v_err = res["v_m"][late, 0] - 0.3
    rms = float(np.sqrt(np.mean(v_err**2)))
    # Encoder quantisation (3.5 mm/s per count over the window) and the gyro bias keep a small
    # ripple; 2 cm/s RMS (7 % of the set-point) is the bound we hold the twin to.
    assert rms < 0.02, rms
    assert np.max(np.abs(res["theta"][late, 0])) < math.radians(3.0)


def test_fall_scenario_is_detected_with_time():
    cfg = SimConfig(duration=4.0, pushes=(Push(2.0, 6.0, 0.1),))
    res = simulate(cfg)
    m = res.metrics()[0]
    assert res.status[0] == "fell" and m["fell"]
    assert 2.0 <= m["fall_time_s"] < 3.0  # after the push, within a second
    falls = res.events_named("fall")
    assert falls and falls[0].t == m["fall_time_s"]
    after = res.t > m["fall_time_s"]
    assert np.all(res["V_RD"][after, 0] == 0.0)  # motors off after the program's stop


def test_same_seed_is_bit_identical_and_seed_changes_noise():
    cfg = SimConfig(duration=2.0, x0=X5, seed=11, jitter=0.002)
    a, b = simulate(cfg), simulate(cfg)
    for name in a.signals:
        assert np.array_equal(a[name], b[name]), name
    c = simulate(cfg.with_overrides(seed=12))
    assert not np.array_equal(a["thetames"], c["thetames"])


def test_batch_equals_single_runs_with_sensors_on():
    # Different parameters, initial tilts and multipliers per robot, sensors on, jitter on.
    base = preset("document")
    params = [base, base.with_overrides({"M": 1.0}), base.with_overrides({"W": 0.14})]
    x0 = np.zeros((3, 8))
    x0[:, 4] = np.radians([5.0, -3.0, 2.0])
    cfg = SimConfig(params=params, x0=x0, duration=3.0, seed=5, jitter=0.001, delay=0.002,
                    pushes=(Push(1.0, np.array([1.0, 0.5, 1.5]), 0.1),))  # fmt: skip
    batch = simulate(cfg)
    for i in range(3):
        single = simulate(
            cfg.with_overrides(
                params=[params[i]],
                x0=x0[i : i + 1],
                robot_ids=[i],
                pushes=(Push(1.0, [1.0, 0.5, 1.5][i], 0.1),),
            )
        )
        for name in batch.signals:
            # 1e-12: the tick's derivative may take the C or the NumPy kernel (same formulas,
            # rounding-level differences); here both runs are small batches (C path).
            np.testing.assert_allclose(batch[name][:, i], single[name][:, 0], rtol=0, atol=1e-12,
                                       err_msg=name)  # fmt: skip


def test_a_diverging_robot_is_frozen_and_the_batch_continues():
    base = preset()
    x0 = np.zeros((2, 8))
    x0[1, 4] = math.radians(40.0)  # falls: lies on the ground, frozen with status "fell"
    res = simulate(SimConfig(params=[base, base], x0=x0, duration=3.0))
    assert list(res.status) == ["ok", "fell"]
    assert np.all(np.isfinite(res["theta"]))
    k = np.flatnonzero(np.abs(res["theta"][:, 1]) >= math.pi / 2)[0]
    assert np.all(res["theta"][k:, 1] == res["theta"][k, 1])  # frozen on the ground


def test_inductance_variant_and_adaptive_solver_agree_with_rk4():
    cfg = SimConfig(duration=1.0, x0=X5, sensors=SensorConfig(ideal=True))
    rk = simulate(cfg)
    ad = simulate(cfg.with_overrides(solver="adaptive"))
    # RK4 at 1 ms (error ~ h^4 ~ 1e-12 per unit time) vs RK45 at rtol 1e-8: the digital loop
    # amplifies nothing at this level; 1e-6 rad is far below the 0.087 rad response.
    assert np.max(np.abs(rk["theta"] - ad["theta"])) < 1e-6
    ind = simulate(cfg.with_overrides(variant="inductance", x0=[*X5, 0.0, 0.0]))
    # L = 3 mH, R_m = 3 ohm: electrical time constant 1 ms, 10x shorter than the period;
    # the responses differ by little (5 % of the initial tilt).
    assert ind.status[0] == "ok"
    assert np.max(np.abs(ind["theta"] - rk["theta"])) < 0.05 * math.radians(5.0)


def test_computation_delay_splits_the_period():
    # With a delay the new command starts later: at the first tick the state after one
    # period differs from the no-delay run, and equals a hand-made split integration.
    cfg = SimConfig(duration=0.02, x0=X5, sensors=SensorConfig(ideal=True),
                    actuators=ActuatorConfig.ideal(), delay=0.003)  # fmt: skip
    sim = Simulation(cfg)
    rec = sim.step()
    u = np.array([[rec["V_RD"][0], rec["V_RG"][0]]])
    model = GeerosModel(preset())
    x = model.step(np.array([X5]), np.zeros((1, 2)), 0.001, 3)
    x = model.step(x, u, 0.001, 7)
    np.testing.assert_allclose(sim.x, x, rtol=0, atol=1e-15)


def test_stepwise_api_start_references_push_and_multipliers():
    sim = Simulation(SimConfig(start="command", duration=3600.0, command_timeout=2.0))
    rec = sim.step()
    assert not rec["running"][0] and rec["t"] == 0.0
    sim.start()
    rec = sim.step()
    assert rec["running"][0] == 1.0
    sim.set_references(0.2, 0.5)
    rec = sim.step()
    assert rec["vxref"][0] == 0.2 and rec["xiref"][0] == 0.5
    for _ in range(250):  # 2.5 s without a new command: set-points back to zero
        rec = sim.step()
    assert rec["vxref"][0] == 0.0
    sim.push(1.0, 0.1)
    sim.set_gain_multipliers(Kp2=1.2)
    with pytest.raises(GeerosInputError, match="Kp3"):
        sim.set_gain_multipliers(Kp3=1.0)
    rec = sim.step()
    assert any(e.name == "push" for e in sim.events)
    sim.reset()
    assert sim.t == 0.0 and not sim.running[0]


def test_bad_options_raise_input_errors():
    with pytest.raises(GeerosInputError, match="control_dt"):
        Simulation(SimConfig(control_dt=0.0105))
    with pytest.raises(GeerosInputError, match="delay"):
        Simulation(SimConfig(delay=0.02))
    with pytest.raises(GeerosInputError, match="controller"):
        Simulation(SimConfig(controller="pid"))
    with pytest.raises(GeerosInputError, match="x0"):
        Simulation(SimConfig(x0=[0.0, 1.0]))
    with pytest.raises(GeerosInputError, match=r"unknown SimConfig field.*durration") as err:
        SimConfig().with_overrides(durration=1.0)
    assert err.value.path == "durration"


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"variant": "rigidd"}, "variant"),
        ({"equations": "seeed"}, "equations"),
        ({"solver": "euler"}, "solver"),
        ({"estimator": "kalmann"}, "estimator"),
        ({"start": "now"}, "start"),
        ({"backend": "cuda"}, "backend"),
        ({"duration": float("nan")}, "duration"),
        ({"duration": True}, "duration"),
        ({"physics_dt": -0.001}, "physics_dt"),
        ({"jitter": -1.0}, "jitter"),
        ({"n": 0}, "n"),
        ({"n": 10**30}, "n"),
        ({"seed": 1.5}, "seed"),
        ({"command_timeout": 0.0}, "command_timeout"),
        ({"fast": "yes"}, "fast"),
    ],
)
def test_a_bad_field_fails_where_it_is_set(changes, key):
    # SimConfig validates at construction (not when a Simulation is built), naming the key.
    with pytest.raises(GeerosInputError, match=f"^{key}") as err:
        SimConfig(**changes)
    assert err.value.path == key
    with pytest.raises(GeerosInputError, match=f"^{key}"):
        SimConfig().with_overrides(**changes)


def test_sim_config_is_frozen():
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        SimConfig().duration = 1.0  # type: ignore[misc]


def test_finished_pushes_are_dropped_and_act_as_their_sum_meanwhile():
    # Issue 10: 30,000 pushes (the twin's clients can send that many) made every later
    # tick loop over all of them. A push is over once its interval has passed, and the
    # generalised forces are linear in the force (disturbances.Push.generalised_forces),
    # so 3,000 pushes of f at once act as one push of 3,000 f, and after they end
    # nothing of them is left to loop over.
    many = Simulation(SimConfig(duration=10.0))
    one = Simulation(SimConfig(duration=10.0))
    for _ in range(3000):
        many.push(1e-3, 0.05)
    one.push(3.0, 0.05)
    for _ in range(20):  # 0.2 s: the pushes end after 5 ticks
        a, b = many.step(), one.step()
    # Rounding of a 3,000-term sum against one product: ~1e-13 relative, bound 1e-9.
    np.testing.assert_allclose(a["theta"], b["theta"], rtol=1e-9, atol=1e-15)
    assert abs(b["theta"][0]) > 1e-4  # the 3 N push did tilt the body
    assert many._pushes == [] and sum(e.name == "push" for e in many.events) == 3000
    many.push(1e-3, 0.05)  # a later push is announced and acts as before
    many.step()
    assert len(many._pushes) == 1 and sum(e.name == "push" for e in many.events) == 3001
