"""One test per rule of Geeros.py v3.1 (CalculVitesse, CommandeMoteurs, setup), as the
simulated program reproduces it. docs/program.md lists the rules; each test cites the
program's own lines (paraphrased) that it checks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from geeros.control.controllers import STOCK_GAINS, StockController
from geeros.control.estimators import ComplementaryFilter
from geeros.control.program import ControlProgram, ProgramConstants
from geeros.errors import GeerosInputError
from geeros.i18n import set_language
from geeros.params import preset
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.disturbances import Push
from geeros.sim.engine import SimConfig, Simulation, simulate
from geeros.sim.references import Profile
from geeros.sim.sensors import SensorConfig

QUIET = SensorConfig().with_switches(noise=False)  # no noise, bias or offset
DT = 0.01


def tilt(deg: float, omega_degps: float = 0.0) -> list[float]:
    return [0.0, 0.0, 0.0, 0.0, math.radians(deg), 0.0, math.radians(omega_degps), 0.0]


def program(start: str = "lift") -> ControlProgram:
    return ControlProgram(StockController(), ComplementaryFilter(1.0), 1, start=start)


def tick(prog: ControlProgram, thetames: float, vx: float = 0.0, gyro: float = 0.0,
         vxref: float = 0.0):  # fmt: skip
    a = lambda v: np.array([float(v)])  # noqa: E731
    return prog.tick(0.0, a(thetames), a(gyro), a(0), a(0), a(vx), a(0), a(0), a(0), a(vxref),
                     a(0), DT)  # fmt: skip


# --- start: "if (ax * signe_ax) < 0: startedGeeros = True", ax = -accel['y'] * 9.81 -------


def test_power_on_signe_ax_is_minus_one_a_robot_leaning_forward_starts_at_once():
    # setup(): signe_ax = -1 "so that the gyropode starts by itself when it is on its front".
    res = simulate(SimConfig(x0=tilt(5.0), start="lift", sensors=QUIET, duration=5.0))
    starts = [ev.t for ev in res.events if ev.name == "start"]
    assert starts == [0.0]
    assert res.status.tolist() == ["ok"]
    assert res.metrics()[0]["max_tilt_deg"] < 8.0


def test_power_on_leaning_back_never_starts():
    # ax * signe_ax = (-9.81 sin 5 deg) * (-1) > 0: the program keeps waiting; the robot
    # falls on its back and lies there, motors at 0 V.
    res = simulate(SimConfig(x0=tilt(-5.0), start="lift", sensors=QUIET, duration=3.0))
    assert not res.signals["running"].any()
    assert res.status.tolist() == ["fell"]
    assert np.all(res.signals["V_RD"] == 0.0)


def test_lifted_back_through_vertical_after_a_forward_fall_starts_and_balances():
    # After a fall on its face thetames > 0 gave signe_ax = 1: the program starts as soon as
    # ax < 0, i.e. when the robot is lifted back past vertical (a level, not a sign change
    # between two ticks: the first tick with thetames < 0 starts it).
    # (The Python step code: the test sets its program's signe_ax, which the compiled
    # driver keeps in C.)
    sim = Simulation(SimConfig(x0=tilt(0.3, math.degrees(-0.5)), start="lift", sensors=QUIET,
                               duration=3.0), compiled=False)  # fmt: skip
    sim.program.signe_ax[:] = 1.0
    recs = [sim.step() for _ in range(300)]
    first = next(k for k, r in enumerate(recs) if r["running"][0])
    assert recs[first]["thetames"][0] < 0.0
    assert all(r["thetames"][0] >= 0.0 for r in recs[:first])
    assert first * DT < 0.1
    assert max(abs(r["theta"][0]) for r in recs) < math.radians(5.0)
    assert sim.status.tolist() == ["ok"]


def test_level_rule_is_strict_and_uses_the_sign_at_the_fall():
    prog = program()
    assert not tick(prog, 0.0).started[0]  # ax * signe_ax = 0 is not < 0
    out = tick(prog, 0.001)  # leaning forward at power-on
    assert out.started[0] and out.en[0] == 1.0
    # Fall on its back: "if thetames > 0: signe_ax = 1 else: signe_ax = -1".
    out = tick(prog, -1.0)
    assert out.fell[0] and prog.signe_ax[0] == -1.0
    assert not tick(prog, -0.5).started[0]
    assert tick(prog, 0.002).started[0]


# --- fall: "if abs(thetames) < 1.: en = 1. else: en = 0.; startedGeeros = False" ---------


@pytest.mark.parametrize(("reading", "falls"), [(0.999, False), (1.0, True), (-1.0, True)])
def test_fall_test_at_one_g(reading, falls):
    prog = program()
    tick(prog, 0.01)  # started
    out = tick(prog, reading, vx=0.1)
    assert bool(out.fell[0]) == falls
    assert (out.V_cmd[0] == 0.0).all() == falls  # commandeDroit = (...) * en
    if falls:
        assert prog.signe_ax[0] == (1.0 if reading > 0 else -1.0)


# --- resets: "I_vx = 0.; I_omega = 0.; I_xidot = 0.; thetaest = 0.", "x1 = 0.; x2 = 0." ------


def test_integrators_and_estimate_reset_at_each_start():
    prog = program()
    ctrl = prog.controller
    tick(prog, 0.01)
    for _ in range(50):
        tick(prog, 0.05, vx=0.2, gyro=0.1)
    assert ctrl.I_v[0] != 0.0 and prog.estimator.theta[0] != 0.0
    tick(prog, 1.2)  # falls forward
    # While waiting, thetaest stays 0 and nothing is integrated (the waiting loop).
    for _ in range(20):
        out = tick(prog, 0.9, vx=0.3, gyro=0.2, vxref=0.3)
        assert out.theta_est[0] == 0.0 and (out.V_cmd == 0.0).all()
    out = tick(prog, -0.02, vx=0.1, gyro=0.3)  # lifted back past vertical: starts
    assert out.started[0]
    tau = 1.0
    # thetaest from 0 with this tick's readings; I_vx from 0 with one increment.
    assert out.theta_est[0] == (tau * DT * 0.3 + DT * -0.02 + tau * 0.0) / (DT + tau)
    assert ctrl.I_v[0] == STOCK_GAINS["Kivx"] * 1.0 * DT * (0.0 - 0.1)


def test_received_setpoints_are_zeroed_at_start():
    sim = Simulation(SimConfig(start="command", sensors=QUIET, duration=2.0))
    sim.set_references(0.3, 0.2)
    sim.step()
    sim.start()
    rec = sim.step()
    assert rec["running"][0] == 1.0
    assert rec["vxref"][0] == 0.3  # what was received ...
    later = sim.step()
    assert later["vxref"][0] == 0.0 and later["xiref"][0] == 0.0  # ... is forgotten (x1 = 0)
    sim.set_references(0.1, 0.0)
    assert sim.step()["vxref"][0] == 0.1


# --- en: "vxmes = (omegaDroit + omegaGauche)*R/2 * en", "commandeDroit = (...) * en" ------


def test_nothing_winds_up_while_stopped_and_speeds_read_zero():
    prog = program(start="command")
    for _ in range(500):
        out = tick(prog, 0.05, vx=0.3, gyro=0.1, vxref=0.2)
        assert out.vx[0] == 0.0 and out.xi[0] == 0.0 and (out.V_cmd == 0.0).all()
    assert prog.controller.I_v[0] == 0.0 and prog.controller.I_xi[0] == 0.0
    # In the engine: a robot rolling at 0.3 m/s, control never started, reports 0 m/s.
    x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0]
    res = simulate(SimConfig(x0=x0, start="command", sensors=QUIET, duration=0.3))
    assert np.all(res.signals["vx_meas"] == 0.0) and res.signals["v_m"][-1, 0] != 0.0


def test_start_while_running_is_refused():
    sim = Simulation(SimConfig(x0=tilt(2.0), duration=2.0))
    sim.step()
    with pytest.raises(GeerosInputError, match="already running"):
        sim.start()
    set_language("fr")
    try:
        with pytest.raises(GeerosInputError, match="tourne déjà"):
            sim.start()
    finally:
        set_language("en")
    # Nothing was latched: after the fall the motors never get a volt again and the robot
    # stays down. (A violent fall, motors at full power, can read -1 g while falling
    # forward: signe_ax = -1, and Geeros.py's level rule then starts it on the ground, at
    # the impact, only for its fall test to stop it in the same tick, with signe_ax = +1.
    # en is 0 throughout.)
    sim.push(8.0, 0.1)
    recs = [sim.step() for _ in range(300)]
    assert sim.status.tolist() == ["fell"]
    fall = next(k for k, r in enumerate(recs) if not r["running"][0])
    assert all(r["running"][0] == 0.0 and r["V_RD"][0] == 0.0 for r in recs[fall:])
    starts = [e.t for e in sim.events if e.name == "start"]
    falls = [e.t for e in sim.events if e.name == "fall"]
    assert all(t in falls for t in starts[1:])  # every later start fell in its own tick


# --- a fallen robot lies on the ground -------------------------------------------------------


@pytest.mark.parametrize(("direction", "side"), [("forward", 1.0), ("back", -1.0)])
def test_fallen_robot_lies_at_rest_and_reads_gravity(direction, side):
    # (The Python step code: the test sets its program's signe_ax.)
    sim = Simulation(SimConfig(x0=tilt(0.0), start="lift", duration=5.0, seed=2), compiled=False)
    sim.program.signe_ax[:] = -side  # started at once, whichever the side
    sim.push(8.0, 0.15, direction=direction)
    recs = [sim.step() for _ in range(400)]
    assert sim.status.tolist() == ["fell"]
    last = recs[-1]
    assert last["theta"][0] == side * math.pi / 2
    assert last["v_m"][0] == last["omega"][0] == last["xi"][0] == 0.0
    # Gravity alone: +1 g on its face, -1 g on its back (plus the offset), gyro its bias.
    offset = sim.sensors._offset[0]
    assert abs(last["thetames"][0] - (side + offset)) < 0.002
    assert abs(last["gyro"][0] - sim.sensors._bias[0]) < 2e-3
    assert last["V_RD"][0] == last["V_RG"][0] == 0.0 and last["running"][0] == 0.0
    assert last["vx_meas"][0] == 0.0
    # The lift rule does not fire on the ground: it stays down, at 0 V, to the end.
    assert all(r["running"][0] == 0.0 for r in recs[-200:])


def test_twin_start_lifts_a_lying_robot_and_it_balances():
    sim = Simulation(SimConfig(start="command", duration=10.0))
    sim.start()
    sim.push(8.0, 0.15)
    for _ in range(300):
        sim.step()
    assert sim.status.tolist() == ["fell"] and sim.x[0, 4] == math.pi / 2
    sim.start()
    recs = [sim.step() for _ in range(300)]
    assert sim.status.tolist() == ["ok"]
    assert max(abs(r["theta"][0]) for r in recs) < math.radians(5.0)


# --- the voltage path: "tension_int_droit = int(400 * tensionDroit / tensionAlim)", +-400 ----


def test_no_six_volt_clip_only_the_pwm_saturation():
    # umax = 6 is defined but never applied: a hard recovery drives up to +-V_batt. Held
    # still at 36 deg and released, the program recovers (measured limit 39.7 deg) ...
    res = simulate(SimConfig(x0=tilt(36.0), sensors=QUIET, duration=3.0))
    assert res.status.tolist() == ["ok"]
    peak = np.max(np.abs(res.signals["V_RD"]))
    assert 6.0 < peak <= 7.4 and np.max(np.abs(res.signals["pwm_RD"])) == 400
    # ... where the lab programs' 6 V clip, 19 % less authority, lets it fall (32.6 deg).
    clipped = simulate(SimConfig(x0=tilt(36.0), sensors=QUIET, duration=3.0,
                                 actuators=ActuatorConfig(limit=True)))  # fmt: skip
    assert np.max(np.abs(clipped.signals["V_RD"])) <= 6.0
    assert clipped.status.tolist() == ["fell"]
    # A 2.6 N push for 0.1 s at the body's height: recovered without the clip, not with it.
    push = (Push(1.0, 2.6, 0.1),)
    assert simulate(SimConfig(sensors=QUIET, duration=4.0, pushes=push)).status[0] == "ok"
    clip = ActuatorConfig(limit=True)
    assert (
        simulate(SimConfig(sensors=QUIET, duration=4.0, pushes=push, actuators=clip)).status[0]
        == "fell"
    )


# --- the program's constants: "R = 0.045", "W = 0.14", "3.141592", "/ 1632" -------------------


def test_yaw_rate_with_the_programs_track_width():
    # ximes = -(omegaDroit - omegaGauche) R / W with W = 0.14 whatever the robot: on the
    # document's robot (W = 0.17) a 45 deg/s command turns it at 45 * 0.14 / 0.17 = 37.06.
    cfg = SimConfig(sensors=QUIET, duration=8.0, yaw_rate=Profile.constant(math.radians(45)))
    res = simulate(cfg)
    true = np.degrees(res.signals["xi"][400:, 0]).mean()
    meas = np.degrees(res.signals["xi_meas"][400:, 0]).mean()
    assert true == pytest.approx(45.0 * 0.14 / 0.17, abs=0.3)
    assert meas == pytest.approx(45.0, abs=0.3)
    # A program written with the robot's own track turns it at the command.
    same = simulate(cfg.with_overrides(program_constants=ProgramConstants(W=0.17)))
    assert np.degrees(same.signals["xi"][400:, 0]).mean() == pytest.approx(45.0, abs=0.3)


def test_program_constants_are_validated():
    with pytest.raises(GeerosInputError, match=r"program\.W"):
        ProgramConstants(W=-0.1)


# --- immediate: held still, then released -------------------------------------------------


def test_immediate_start_uses_a_static_reading_of_the_initial_pose():
    # Not the first reading of a body already falling: the accelerometer of the body held
    # still at 5 deg reads sin(5 deg) = 0.087 g (rounded to 0.001 g), and the estimate
    # starts there.
    res = simulate(SimConfig(x0=tilt(5.0), sensors=QUIET, duration=0.05))
    static = round(math.sin(math.radians(5.0)), 3)
    assert res.signals["thetames"][0, 0] == static
    tau = 1.0
    expected = (tau * DT * res.signals["gyro"][0, 0] + DT * static + tau * static) / (DT + tau)
    assert res.signals["theta_est"][0, 0] == pytest.approx(expected, abs=1e-15)
    assert abs(res.signals["theta_est"][0, 0] - math.sin(math.radians(5.0))) < 0.002


def test_default_parameters_are_the_documents():
    assert preset().W == 0.17 and ProgramConstants().W == 0.14
    assert ProgramConstants().R == preset().R
