"""The lab programs on the twin, in process (faster than real time), against
``shared/reference/lab-programs.md`` and the model's theory (:mod:`geeros.labs`).

The same messages go to ``/ws`` (``Frame.ws``); ``tests/test_programs_live.py`` checks
them through a real WebSocket client.
"""

from __future__ import annotations

import math
import re
import warnings
from typing import Any

import numpy as np
import pytest

from geeros.labs import (
    frequency_response,
    measured_bode_point,
    motor_figures,
    run_program,
    speed_pid_closed_loop,
)
from geeros.params import preset
from geeros.robot_programs import PROGRAMS, foreign_keys, unknown_keys
from geeros.server.programs.base import VALUE_LIMIT
from geeros.server.protocol import RobotMessageError
from geeros.server.twin import Twin, TwinError, TwinSettings, make_core
from geeros.sim.stand import Stand, simulate_stand

WAIT_TICKS = 500  # the 5 s start-up wait, 10 ms ticks


@pytest.fixture(autouse=True)
def _quiet() -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the document preset's RigidBodyWarning
        yield


def twin(program: str, tmp_path: Any) -> Twin:
    return Twin(make_core, TwinSettings(program=program), record_dir=tmp_path)


def column(rows: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) for r in rows])


# ------------------------------------------------------------------ keys and formats


@pytest.mark.parametrize("program", list(PROGRAMS))
def test_each_program_sends_exactly_its_keys_with_its_decimals(program: str, tmp_path) -> None:
    tw = twin(program, tmp_path)
    rows = run_program(tw, 600)
    info = PROGRAMS[program]
    assert tw.robot_every == round(info.send_period_s / 0.01)
    for row in rows:
        assert list(row) == [k.key for k in info.sent]
        for spec in info.sent:
            # "%.Nf": an optional minus, digits, a point and exactly N decimals.
            assert re.fullmatch(rf"-?\d+\.\d{{{spec.decimals}}}", row[spec.key]), (spec, row)


def test_key_classification_follows_the_programs_tables() -> None:
    # A balancing key to the voltage program is another program's; _crc is silent.
    assert foreign_keys("tension", ["vref", "offset", "_crc", "zz"]) == ["vref"]
    assert foreign_keys("boules", ["Kd2ref", "Kp"]) == ["Kp"]
    assert unknown_keys(["_crc", "zz", "Kp"]) == ["zz"]


# ------------------------------------------------------------------ start-up and timeout


def test_start_up_wait_temps_climbs_to_5_s_then_restarts_at_0_02(tmp_path) -> None:
    # lab-programs.md 2.1: Temps is the time since launch during the 5 s wait, then the
    # first control step reads 0.02 s; commands received during the wait are stored.
    tw = twin("tension", tmp_path)
    tw.submit("ws", message={"offset": 2, "moteurint": 0}).result()
    rows = run_program(tw, 520, keepalive={"_crc": 0})
    temps = column(rows, "Temps")
    k = int(np.argmax(np.diff(temps) < 0)) + 1
    assert temps[k - 1] == pytest.approx(4.98) and temps[k] == pytest.approx(0.02)
    assert column(rows, "Consigne")[:k].max() == 0.0  # no control before the wait ends
    assert column(rows, "Consigne")[k] == 2.0


def test_timeout_zeroes_the_motors_keeps_the_generator_and_any_json_restarts_it(
    tmp_path,
) -> None:
    tw = twin("tension", tmp_path)
    tw.submit("ws", message={"offset": 3, "moteurint": 2}).result()
    run_program(tw, WAIT_TICKS + 100, keepalive={"_crc": 0})  # a message with no program key
    assert tw.frame.tick["V_RD"] > 2.9 and tw.frame.tick["V_RG"] > 2.9
    rows = run_program(tw, 250)  # 2.5 s of silence: 0 V after 2 s, Consigne still shown
    assert tw.frame.tick["V_RD"] == 0.0 and tw.frame.tick["V_RG"] == 0.0
    assert rows[-1]["Consigne"] == "3.00"
    tw.submit("ws", message={"anything": None}).result()  # valid JSON: timeout restarts
    run_program(tw, 1)
    assert tw.frame.tick["V_RD"] > 2.9


def test_null_is_absent_and_a_refused_value_stops_the_reading_there(tmp_path) -> None:
    tw = twin("tension", tmp_path)
    tw.submit("ws", message={"typeSignal": None, "offset": "1.5", "amplitude": None}).result()
    core: Any = tw._core
    assert (core.type_signal, core.offset, core.amplitude) == (0, 1.5, 0.0)
    # int("1.0") raises in the program: keys read before it stay, the rest is lost.
    fut = tw.submit("ws", message={"typeSignal": "1.0", "offset": 2.5})
    with pytest.raises(RobotMessageError, match="typeSignal"):
        fut.result()
    assert core.offset == 1.5  # offset comes after typeSignal in the program's order
    fut = tw.submit("ws", message={"offset": -2, "amplitude": "abc"})
    with pytest.raises(RobotMessageError, match="amplitude"):
        fut.result()
    assert core.offset == -2.0
    with pytest.raises(RobotMessageError):
        tw.submit("ws", message={"offset": 10 * VALUE_LIMIT}).result()


def test_a_command_of_another_program_changes_nothing(tmp_path) -> None:
    tw = twin("geeros", tmp_path)
    before = tw.frame.gains
    tw.submit("ws", message={"typeSignal": 1, "Kp": 3, "_crc": 0}).result()
    assert tw.frame.gains == before and tw._timeout.vxref == 0.0


# ------------------------------------------------------------------ the twin's faults


def test_real_time_period_follows_control_dt(tmp_path) -> None:
    # A scenario with control_dt = 0.02 s must tick every 20 ms, not 10 ms.
    scenario = tmp_path / "slow.toml"
    scenario.write_text('[scenario]\nname = "slow"\nduration = 5.0\n[model]\ncontrol_dt = 0.02\n')
    tw = Twin(make_core, TwinSettings(scenario=str(scenario)), record_dir=tmp_path)
    assert tw.dt == pytest.approx(0.02)
    assert tw.robot_every == 5 and tw.state_every == 1  # 100 ms and 20 ms still


def test_an_attribute_error_inside_a_handler_is_not_an_unknown_command(tmp_path) -> None:
    tw = twin("geeros", tmp_path)

    def broken(**_: Any) -> None:
        raise AttributeError("'NoneType' object has no attribute 'x'")

    tw._do_broken = broken  # type: ignore[attr-defined]
    with pytest.raises(AttributeError, match="NoneType"):
        tw.submit("broken").result()
    with pytest.raises(TwinError, match="unknown twin command 'nothing'"):
        tw.submit("nothing").result()


def test_program_switch_through_the_twin(tmp_path) -> None:
    tw = twin("geeros", tmp_path)
    settings = tw.with_settings(program="boules")
    detail = tw.submit("swap", core=make_core(settings), settings=settings).result()
    assert detail["program"] == "boules" and tw.frame.program == "boules"
    assert list(tw.frame.ws) == [k.key for k in PROGRAMS["boules"].sent]
    with pytest.raises(TwinError, match="unknown program"):
        make_core(TwinSettings(program="dance"))


# ------------------------------------------------------------------ theory


def test_stand_stepper_equals_the_batch_stand() -> None:
    # Two implementations of the set-up (geeros.identify uses the batch one).
    p = preset()
    rng = np.random.default_rng(3)
    u = rng.uniform(-7, 7, size=(300, 2))
    batch = simulate_stand(p, u[:, 0], u[:, 1], v_batt=7.4)
    stand = Stand(p, v_batt=7.4)
    for k in range(300):
        meas, V = stand.step(u[k])
        np.testing.assert_allclose(meas, batch.omega_meas[k, 0], atol=1e-9)
        np.testing.assert_allclose(V, batch.V[k, 0], atol=1e-12)


def test_motor_time_constant_and_speed_per_volt_on_the_stand(tmp_path) -> None:
    # A 3 V step: the true speed reaches K V (1 - e^-1) after tau, K V at steady state.
    p = preset()
    fig = motor_figures(p)
    stand = Stand(p, v_batt=7.4)
    speeds = []
    for _ in range(200):
        stand.step((3.0, 0.0))
        speeds.append(stand.omega[0])
    V = stand.program.applied(np.array([3.0]), np.array([7.4]))[0]  # 3 V after the PWM
    assert speeds[-1] == pytest.approx(fig.K_radps_per_V * V, rel=1e-6)
    t = np.arange(1, 201) * 0.01
    assert np.interp(fig.K_radps_per_V * V * (1 - math.exp(-1)), speeds, t) == pytest.approx(
        fig.tau_s, abs=1e-3
    )


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0])
def test_tension_sine_matches_the_models_frequency_response(f: float, tmp_path) -> None:
    # docs/labs.md: a 3 V sine on the right motor; gain and phase of omegaDroit against
    # Consigne, from the /ws strings (2 decimals), over 4 periods after 1 s of settling
    # (tau = 85 ms, window 100 ms). Model: geeros.labs (zoh motor + count window).
    # Tolerances of the issue: 2 % and 3 deg (encoder counts, PWM and 2-decimal strings
    # stay far below: about 0.5 % and 0.1 deg).
    tw = twin("tension", tmp_path)
    sine = {"typeSignal": 1, "offset": 0, "amplitude": 3, "frequence": f, "moteurint": 0}
    rows = run_program(tw, WAIT_TICKS + 100 + round(4 / f / 0.01), keepalive=sine)
    measured = measured_bode_point(rows, f, skip_s=1.0)
    theory = frequency_response(preset(), [f])[0]
    assert measured.gain == pytest.approx(theory.gain, rel=0.02)
    assert measured.phase_deg == pytest.approx(theory.phase_deg, abs=3.0)


def test_speed_pid_step_matches_the_closed_loop_model(tmp_path) -> None:
    # A 5 rad/s set-point on the right wheel with the dashboard's gains (Kp 0.25, Ki 5,
    # Kd 0 from its first message, before the control starts: D stays 0).
    tw = twin("vitesse", tmp_path)
    msg = {"typeSignal": 0, "offset": 5, "amplitude": 0, "frequence": 0, "moteurint": 0,
           "Kp": 0.25, "Ki": 5, "Kd": 0}  # fmt: skip
    rows = run_program(tw, WAIT_TICKS + 200, keepalive=msg)
    temps = column(rows, "Temps")
    start = int(np.argmax(np.diff(temps) < 0)) + 1
    w = column(rows, "omegaDroit")[start:]
    import control

    n = len(w)
    # The model at the twin's 20 ms send instants: every other 10 ms step.
    _, y10 = control.forced_response(speed_pid_closed_loop(preset(), 0.25, 5.0),
                                     T=np.arange(2 * n) * 0.01, U=np.full(2 * n, 5.0))  # fmt: skip
    y = y10[::2]
    # Within 1.5 encoder counts (0.077 rad/s each: the floor of the counts, the PWM's
    # 1/400 steps) at every sample; the overshoot (31 %, docs/labs.md) is the model's.
    assert np.max(np.abs(w - y)) < 1.5 * 0.0770
    assert w.max() == pytest.approx(y.max(), abs=0.08) and y.max() > 5.8
    assert column(rows, "omegaGauche").max() == 0.0  # the unused wheel held at 0 rad/s


def test_heading_step_settles_to_the_set_point(tmp_path) -> None:
    # lab-programs.md 5: psimes (Angle) follows psiref; the body turns by psiref * W_prog / W
    # (the program's W = 0.14 m against the preset's 0.17 m), to the right (program sign).
    tw = twin("angle", tmp_path)
    run_program(tw, WAIT_TICKS + 1)
    tw.submit("start").result()
    rows = run_program(tw, 800, keepalive={"psiref": 30, "vref": 0, "_crc": 0})
    angle = column(rows, "Angle")
    assert np.all(np.abs(angle[-30:] - 30.0) < 0.5)  # the last 3 s within 0.5 deg
    assert rows[-1]["consigne_psi"] == "30.00"
    psi_true = math.degrees(tw.frame.tick["psi"])
    assert psi_true == pytest.approx(-30.0 * 0.14 / preset().W, abs=0.6)
    # The z gyro and the encoders' yaw rate agree in sign while turning.
    turning = np.abs(column(rows, "Vitesse de rotation")) > 5
    gyro = column(rows, "Vitesse de rotation gyro")[turning]
    assert turning.any() and np.all(
        np.sign(gyro) == np.sign(column(rows, "Vitesse de rotation")[turning])
    )


def test_casters_follow_the_speed_set_point_and_kd_multipliers_do_nothing(tmp_path) -> None:
    results = []
    for kd in (1.0, 2.0):
        tw = twin("boules", tmp_path)
        msg = {"vref": 20, "xiref": 30, "Kd2ref": kd, "Kdxi2ref": kd, "_crc": 0}
        rows = run_program(tw, WAIT_TICKS + 400, keepalive=msg)
        results.append(rows[-1])
        v = column(rows[-10:], "Vitesse longitudinale")
        assert np.all(np.abs(v - 0.20) < 0.02)  # the PI holds 0.2 m/s (counts: 0.0035 m/s)
        assert float(rows[-1]["Vitesse de rotation"]) == pytest.approx(30, abs=3)
        assert tw.frame.tick["v_m"] == pytest.approx(0.20, abs=0.02)
        assert tw.frame.tick["xi"] < 0  # program sign +30 deg/s = turning right
    assert results[0] == results[1]
