"""geeros identify: logs of robots of known parameters, written as MyViz saves them, fitted.

The "robots" are the twin with perturbed parameters and every sensor effect on (noise,
uncalibrated offsets, encoder counts, the program's decimals, a send phase the fit does
not know). Each test states the figures it checks; they were measured when written
(see docs/identify.md, "What the tests measure").
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from geeros.cli import main
from geeros.errors import GeerosInputError
from geeros.identify.experiments import BalanceExperiment, StandExperiment, make_experiment
from geeros.identify.fit import fit, replay_rms
from geeros.identify.logs import LogError, format_myviz, read_generic, read_log, read_myviz
from geeros.identify.plan import plan_text
from geeros.identify.synth import balance_log, stand_log
from geeros.params import load_toml, preset
from geeros.sim.stand import StandProgram, motor_coefficients, signal_generator, simulate_stand

# The seed's eq. 56 inertias warn on every ParameterSet built from the document's preset.
pytestmark = pytest.mark.filterwarnings("ignore::geeros.errors.RigidBodyWarning")

#: The stand robot: motor constant and friction off the document's (K 0.01, d 0.0025);
#: R_m and the inertia as the document's, i.e. known (ohmmeter, datasheet).
STAND_TRUE = {"K": 0.0112, "d": 0.0031}
#: The balancing robot: body inertia and height off the document's (0.002, 0.1).
BODY_TRUE = {"J_theta": 0.0024, "a": 0.11}
GYRO_BIAS_DPS, ACCEL_OFFSET_G = 1.5, -0.02


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def stand_logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("stand")
    true = preset().with_overrides(STAND_TRUE)
    fitted = _write(d / "stand.csv", stand_log(true, duration=8.0))
    held = _write(
        d / "held.csv",
        stand_log(true, duration=6.0, amplitude=-3.0, frequency=0.7, phase=0.007, v_batt=7.9),
    )
    return fitted, held


@pytest.fixture(scope="module")
def stand_fit(stand_logs):
    return fit([make_experiment(read_log(stand_logs[0]))], ["K", "d"], preset(), bootstrap=10)


@pytest.fixture(scope="module")
def balance_logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("balance")
    true = preset().with_overrides(BODY_TRUE)
    kw = {"gyro_bias_dps": GYRO_BIAS_DPS, "accel_offset_g": ACCEL_OFFSET_G}
    a = _write(
        d / "b1.csv",
        balance_log(
            true, speed_steps=[(2.0, 20), (5.0, -20), (8.0, 0)], duration=12.0, seed=1, **kw
        ),
    )
    b = _write(
        d / "b2.csv",
        balance_log(
            true,
            speed_steps=[(1.0, -15), (4.0, 25), (7.0, 0)],
            duration=10.0,
            seed=5,
            phase=0.081,
            **kw,
        ),
    )
    held = _write(
        d / "held.csv",
        balance_log(
            true,
            speed_steps=[(1.0, -20), (3.0, 20), (5.0, 0)],
            duration=8.0,
            seed=13,
            phase=0.063,
            **kw,
        ),
    )
    return a, b, held


@pytest.fixture(scope="module")
def balance_fit(balance_logs):
    exps = [make_experiment(read_log(p)) for p in balance_logs[:2]]
    return fit(exps, ["J_theta", "a", "gyro_bias", "accel_offset"], preset(), bootstrap=8,
               simulate=20)  # fmt: skip


# -- the stand set-up ------------------------------------------------------------------


def test_stand_is_the_exact_solution_of_the_motor_ode():
    # Against SciPy's adaptive integration of J w' = n K_t (V - n K_b w)/R_m - d w with the
    # voltage held per period: the ZOH solution is exact (1e-9 relative).
    p = preset()
    u = signal_generator(np.arange(150) * 0.01, 0, 0.5, 3.0, 2.0)
    prog = StandProgram(quantise=False, pwm=False)
    res = simulate_stand(p, u, np.zeros(150), 7.4, prog)
    b, c, J = (float(v[0]) for v in motor_coefficients(p))
    w, out = 0.0, []
    for k in range(150):
        out.append(w)
        sol = solve_ivp(
            lambda _t, y, V=u[k]: [(b * V - c * y[0]) / J], (0, 0.01), [w], rtol=1e-12, atol=1e-12
        )
        w = float(sol.y[0, -1])
    np.testing.assert_allclose(res.omega_true[:, 0, 0], out, rtol=1e-9, atol=1e-9)


def test_stand_neglecting_the_inductance_costs_under_two_percent():
    # With L = 3 mH (tau_e = 1 ms against ~85 ms mechanical) the step response differs by
    # less than 2 % of its final value (measured: ~1.2 %).
    p = preset()
    b, c, J = (float(v[0]) for v in motor_coefficients(p))

    def rhs(_t, y, V=3.0):
        w, i = y
        return [(p.n * p.K_t * i - p.d * w) / J, (V - p.R_m * i - p.n * p.K_b * w) / p.L]

    t = np.arange(100) * 0.01
    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12)
    res = simulate_stand(
        p, np.full(100, 3.0), np.zeros(100), 7.4, StandProgram(quantise=False, pwm=False)
    )
    err = np.max(np.abs(res.omega_true[:, 0, 0] - sol.y[0])) / (b * 3.0 / c)
    assert err < 0.02


def test_stand_measures_as_the_program_does():
    # One count in the window is 2 (2 pi_p / 1632) / (10 dt) = 0.0770 rad/s; the quantised
    # measurement stays within one count of the unquantised window speed.
    prog = StandProgram()
    assert prog.resolution == pytest.approx(0.0770, abs=5e-5)
    u = np.full(200, 4.0)
    q = simulate_stand(preset(), u, u, 7.4, prog).omega_meas
    e = simulate_stand(preset(), u, u, 7.4, StandProgram(quantise=False)).omega_meas
    assert np.max(np.abs(q - e)) <= prog.resolution + 1e-12
    # The 6 V clip and the PWM: 9 V asks for 6 V, trunc(400 * 6 / 7.4) = 324 counts.
    assert StandProgram().applied(np.array([9.0]), np.array([7.4]))[0] == pytest.approx(
        324 / 400 * 7.4
    )


# -- the MyViz format ----------------------------------------------------------------------


def test_myviz_export_round_trip(tmp_path):
    text = format_myviz(
        "tension",
        np.array([0.013, 0.033]),
        {
            "u_set": np.array([4.0, 0.0]),
            "omega_RD": np.array([-0.001, 1.234]),
            "omega_RG": np.array([0.0, 1.0]),
            "V_batt": np.array([7.62, 7.62]),
        },
    )
    assert text.split("\n")[0] == "Temps,Consigne,omegaDroit,omegaGauche,TensionAlim"
    assert text.split("\n")[1] == "0.01,4.00,-0.00,0.00,7.62"  # the robot's "%.2f"
    assert not text.endswith("\n")
    # MyViz's first update: a line of empty fields, skipped.
    lines = text.split("\n")
    log = read_myviz(_write(tmp_path / "savefile.csv", "\n".join([lines[0], ",,,,", *lines[1:]])))
    assert log.program == "tension" and log.t.tolist() == [0.01, 0.03]
    assert log.signal("omega_RD").tolist() == [-0.0, 1.23]
    assert log.resolution["omega_RD"] == pytest.approx(0.01)


def test_program_is_told_by_the_keys(tmp_path, balance_logs):
    assert read_log(balance_logs[0]).program == "geeros"
    # Geeros.py's yaw keys are deg/s with the program's sign: model rad/s is -pi/180 x.
    log = read_log(balance_logs[0])
    assert log.resolution["xiref"] == pytest.approx(0.01 * math.pi / 180)


def test_generic_csv_with_a_column_map(tmp_path):
    path = _write(tmp_path / "g.csv", "time,wR,wL,V,U\n0,0,0,7.5,3\n0.02,0.5,0.4,7.5,3\n")
    log = read_generic(
        path,
        {"t": "time", "omega_RD": "wR", "omega_RG": "wL", "V_batt": "V", "u_set": "U"},
        "tension",
    )
    assert log.signal("omega_RG").tolist() == [0.0, 0.4]
    assert log.resolution["omega_RD"] == pytest.approx(0.1)  # from the decimals written


def test_twin_recording_is_replayed_as_the_twin_ran_it(tmp_path):
    # A recording of the twin (10 ms rows, every signal) with known offsets and no noise:
    # replayed on the same parameters, it comes back to within the sensors' steps that the
    # replay leaves out (encoder counts, IMU registers, PWM): measured 0.039 rad/s on the
    # wheels (half a count), 0.00056 g on the accelerometer (its 0.001 g rounding).
    from geeros.sim.engine import SimConfig, simulate
    from geeros.sim.references import Profile
    from geeros.sim.sensors import SensorConfig

    cfg = SimConfig(duration=10.0, speed=Profile((0.0, 6.0, 6.0), (0.0, 0.0, 0.2)),
                    sensors=SensorConfig(accel_noise=False, gyro_noise=False,
                                         gyro_bias_dps=2.0, accel_offset_g=0.015))  # fmt: skip
    res = simulate(cfg)
    path = res.to_csv(tmp_path / "full.csv")
    # The recording starts once the robot balances still (its integrators settled), at 4 s.
    lines = path.read_text().split("\n")
    kept = [lines[0]] + [r for r in lines[1:] if r and float(r.split(",")[0]) >= 4.0 - 1e-9]
    log = read_log(_write(tmp_path / "rec.csv", "\n".join(kept)))
    assert log.fmt == "twin" and log.program == "geeros"
    np.testing.assert_allclose(log.signal("thetames"), res.signals["thetames"][400:, 0], rtol=1e-8)
    e = make_experiment(log)
    assert isinstance(e, BalanceExperiment)
    rms = replay_rms([e], preset(), {"gyro_bias": math.radians(2.0), "accel_offset": 0.015})
    rms = rms["rec.csv"]
    assert rms["omega_RD"] < StandProgram().resolution and rms["thetames"] < 0.001
    assert replay_rms([e], preset(), {})["rec.csv"]["thetames"] > 10 * rms["thetames"]


# -- fitting the stand ---------------------------------------------------------------------


def test_stand_fit_recovers_K_and_d_within_their_intervals(stand_fit):
    # Measured: K within 0.11 % of the truth, its 95 % interval +-0.22 % (Jacobian) and
    # +-0.13 % (bootstrap, 10 draws); d within 2.1 %, intervals +-3.8 % and +-2.6 %.
    r = stand_fit
    for name, true in STAND_TRUE.items():
        lo, hi = r.ci95[name]
        blo, bhi = r.boot95[name]
        assert lo <= true <= hi, (name, r.values[name], (lo, hi))
        assert r.identifiable[name]
        # The bootstrap (10 draws here) gives an interval of the same order.
        assert 0.2 < (bhi - blo) / (hi - lo) < 5.0, (name, (lo, hi), (blo, bhi))
    assert (r.ci95["K"][1] - r.ci95["K"][0]) / 2 / STAND_TRUE["K"] < 0.03  # +-3 % at most
    assert (r.ci95["d"][1] - r.ci95["d"][0]) / 2 / STAND_TRUE["d"] < 0.15
    assert abs(r.values["K"] / STAND_TRUE["K"] - 1) < 0.02
    # The residual is the encoder's count: RMS below 1.2 counts (0.077 rad/s each).
    for rms_fit, rms_start in r.rms["stand.csv"].values():
        assert rms_fit < 1.2 * StandProgram().resolution < rms_start


def test_stand_fit_beats_the_preset_on_a_held_back_log(stand_fit, stand_logs):
    # Measured: RMS 0.54 rad/s with the document's preset, 0.032 with the fitted set, below
    # one encoder count (0.077): the square's edges at 0.7 Hz, which fall between the 20 ms
    # rows, are recomputed from the generator, and the rows' lag is found.
    held = [make_experiment(read_log(stand_logs[1]))]
    before = replay_rms(held, preset())["held.csv"]
    after = replay_rms(held, stand_fit.params)["held.csv"]
    for s in before:
        assert after[s] < 0.1 * before[s]
        assert after[s] < 0.6 * StandProgram().resolution


def test_stand_lag_is_chosen_again_on_the_estimate(tmp_path):
    # Sent 6.5 ms after a tick, a row is written at Temps 0.01 with the values of tick 0:
    # one period of lag. On the document's preset (K 11 % below the robot's) the replay
    # with no lag fits better, and a fit kept with it came out with K 13 % low and d 150 %
    # high (measured) outside their intervals; the lag chosen again on the estimate gives
    # them back within 0.2 % and 3 %, inside their intervals.
    path = _write(
        tmp_path / "late.csv", stand_log(preset().with_overrides(STAND_TRUE), phase=0.0065)
    )
    e = make_experiment(read_log(path))
    from geeros.identify.experiments import choose_lag

    assert choose_lag(e, preset(), {}).lag == 0  # the wrong one, on the starting values
    r = fit([e], ["K", "d"], preset())
    assert r.experiments[0].lag == 1
    for name, true in STAND_TRUE.items():
        lo, hi = r.ci95[name]
        assert lo <= true <= hi, (name, r.values[name], (lo, hi))
    assert abs(r.values["K"] / STAND_TRUE["K"] - 1) < 0.003
    assert abs(r.values["d"] / STAND_TRUE["d"] - 1) < 0.05


def test_speed_pid_logs_feed_the_stand_with_their_voltages(tmp_path):
    # AsservissementVitesse2.py logs its commands (after the 6 V clip): they are the
    # stand's input. A log of a robot driven by a staircase of commands, written with that
    # program's keys (lower-case tensionAlim), gives K back within its interval.
    true = preset().with_overrides(STAND_TRUE)
    n = 700
    u = np.repeat([1.5, 4.0, 2.5, -3.0, 0.5, 5.0, 0.0], 100)[:n]
    res = simulate_stand(true, u, 0.5 * u, 7.7, StandProgram())
    k = np.arange(1, n, 2)
    text = format_myviz("vitesse", k * 0.01, {
        "u_set": 10 * u[k], "omega_RD": res.omega_meas[k, 0, 0],
        "omega_RG": res.omega_meas[k, 0, 1], "V_RD_cmd": u[k], "V_RG_cmd": 0.5 * u[k],
        "V_batt": np.full(k.size, 7.7)})  # fmt: skip
    assert text.split("\n")[0] == (
        "Temps,Consigne,omegaDroit,omegaGauche,commandeDroit,commandeGauche,tensionAlim"
    )
    e = make_experiment(read_log(_write(tmp_path / "vitesse.csv", text)))
    assert isinstance(e, StandExperiment) and e.signals == ("omega_RD", "omega_RG")
    r = fit([e], ["K", "d"], preset())
    lo, hi = r.ci95["K"]
    assert lo <= STAND_TRUE["K"] <= hi and hi - lo < 0.02 * STAND_TRUE["K"]


def test_stand_cannot_tell_R_m_from_K_d_and_inertia(stand_logs):
    # Voltage in, speed out: a first-order system, two numbers (gain, time constant) for
    # four unknowns. Every one of them must be reported as not identifiable, with the
    # experiment that would reveal it.
    r = fit([make_experiment(read_log(stand_logs[0]))], ["K", "d", "R_m", "J_m"], preset())
    assert not any(r.identifiable.values())
    assert "ohmmeter" in r.why["R_m"]
    assert "ohmmètre" in r.why_i18n["fr"]["R_m"]  # the French report's reason
    s = r.singular_values
    assert s[1] > 100 * s[2]  # two determined directions, two not (measured: 580x)


def test_K_b_apart_from_d_needs_the_current(stand_logs):
    # With R_m and the inertia known the gain n K_t / R_m gives K_t, but the damping
    # n^2 K_t K_b / R_m + d mixes K_b and d: only the current would separate them.
    r = fit([make_experiment(read_log(stand_logs[0]))], ["K_t", "K_b", "d"], preset())
    assert r.identifiable["K_t"]
    assert not r.identifiable["K_b"] and not r.identifiable["d"]
    assert "current" in r.why["K_b"]


# -- fitting the balancing robot -----------------------------------------------------------


def test_balance_fit_recovers_the_body_and_the_offsets(balance_fit):
    # Measured (2 logs, 22 s, the 6 set-point change times fitted too; reported intervals
    # from 20 simulated refits, then the Jacobian's half-width; the Philox noise streams):
    # J_theta within 2.1 % (-19.7 % to +24.0 %; +-7.4 %), a within 0.3 % (-0.1 % to +2.2 %;
    # +-1.0 %), gyro bias within 1.6 % (-5.5 % to +2.5 %; +-4.0 %), accelerometer offset
    # within 0.2 % (-0.8 % to +0.9 %; +-0.9 %). Over 20 such
    # robots (benchmarks/identify_coverage.py) the reported intervals held the truth in
    # 100 % of cases, the Jacobian's in 50 % (J_theta) and 70 % (a): docs/identify.md.
    r = balance_fit
    truth = {**BODY_TRUE, "gyro_bias": math.radians(GYRO_BIAS_DPS), "accel_offset": ACCEL_OFFSET_G}
    for name, true in truth.items():
        lo, hi = r.ci95[name]
        assert lo <= true <= hi, (name, r.values[name], (lo, hi))
        assert r.identifiable[name], r.why.get(name)
    assert (r.ci95["a"][1] - r.ci95["a"][0]) / 2 / BODY_TRUE["a"] < 0.06
    assert (r.ci95["J_theta"][1] - r.ci95["J_theta"][0]) / 2 / BODY_TRUE["J_theta"] < 0.3


def test_balance_fit_beats_the_preset_on_a_held_back_log(balance_fit, balance_logs):
    # Measured RMS on the held-back log (document preset as the twin runs it, no offsets ->
    # fitted; the true robot replayed noise-free for reference): thetames 0.0200 -> 0.0014 g
    # (truth 0.0015), gyro 0.030 -> 0.016 rad/s (0.016), omegaDroit 0.173 -> 0.091 rad/s
    # (0.098), commandeDroit 0.066 -> 0.045 V (0.046). What remains is the loop's own
    # noise, which no replay can predict: the fitted twin is within 10 % of the truth's.
    held = [make_experiment(read_log(balance_logs[2]))]
    before = replay_rms(held, preset(), {})["held.csv"]
    after = replay_rms(held, balance_fit.params, balance_fit.sensors)["held.csv"]
    truth = {"gyro_bias": math.radians(GYRO_BIAS_DPS), "accel_offset": ACCEL_OFFSET_G}
    best = replay_rms(held, preset().with_overrides(BODY_TRUE), truth)["held.csv"]
    for s in before:
        assert after[s] < 0.8 * before[s], (s, before[s], after[s])
        assert after[s] < 1.1 * best[s], (s, best[s], after[s])


@pytest.mark.parametrize("seed, phases", [(1, (0.0813, 0.0913)), (17, (0.0876, 0.0059))])
def test_simulated_refits_cover_where_the_jacobian_did_not(tmp_path, seed, phases):
    # Two robots of benchmarks/identify_coverage.py (its seeds 1 and 17) whose J_theta
    # came out 7-10 % off (measured -9.9 %, +7.4 %), outside the Jacobian's interval
    # (+-5.1 %, +-5.6 %): the replay leaves out the loop's noise, the sensors' steps and the clocks'
    # phases, whose effect on the estimate the residuals of these logs do not show. Logs
    # made again by the twin on the estimate with all of them, refitted, show it: the
    # reported interval holds every parameter, and stays within +-35 % for J_theta.
    true = preset().with_overrides(BODY_TRUE)
    kw = {"gyro_bias_dps": GYRO_BIAS_DPS, "accel_offset_g": ACCEL_OFFSET_G}
    paths = []
    for j, steps in enumerate(([(2.0, 20), (5.0, -20), (8.0, 0)],
                               [(1.0, -15), (4.0, 25), (7.0, 0)])):  # fmt: skip
        text = balance_log(true, speed_steps=steps, duration=11.0, seed=100 * seed + j,
                           phase=phases[j], **kw)  # fmt: skip
        paths.append(_write(tmp_path / f"b{j}.csv", text))
    exps = [make_experiment(read_log(p)) for p in paths]
    r = fit(exps, ["J_theta", "a", "gyro_bias", "accel_offset"], preset(), simulate=20)
    assert r.sim_draws == 20
    lo, hi = r.ci95_jacobian["J_theta"]
    assert not lo <= BODY_TRUE["J_theta"] <= hi, (r.values["J_theta"], (lo, hi))
    truth = {**BODY_TRUE, "gyro_bias": math.radians(GYRO_BIAS_DPS), "accel_offset": ACCEL_OFFSET_G}
    for name, value in truth.items():
        lo, hi = r.ci95[name]
        assert lo <= value <= hi, (name, r.values[name], (lo, hi))
        jlo, jhi = r.ci95_jacobian[name]
        assert hi - lo >= 0.999 * (jhi - jlo)  # never narrower than the Jacobian's
    lo, hi = r.ci95["J_theta"]
    assert (hi - lo) / 2 / BODY_TRUE["J_theta"] < 0.35


# -- the command line ----------------------------------------------------------------------


def test_cli_writes_params_usable_everywhere(tmp_path, stand_logs, capsys):
    out = tmp_path / "id"
    code = main(
        [
            "identify",
            str(stand_logs[0]),
            "--check",
            str(stand_logs[1]),
            "--bootstrap",
            "4",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "held-back held.csv" in text
    for name in (
        "params.toml",
        "report.html",
        "report.fr.html",
        "report.md",
        "report.fr.md",
        "fit-0.png",
        "intervals.png",
        "correlation.fr.png",
        "summary.json",
    ):
        assert (out / name).is_file(), name
    fitted = load_toml(out / "params.toml")
    assert fitted.K_t == fitted.K_b and abs(fitted.K_t / STAND_TRUE["K"] - 1) < 0.03
    assert "stand.csv sha256:" in (out / "params.toml").read_text()
    assert "Rapport" in (out / "report.fr.html").read_text()
    # design, simulate and the twin read it
    assert main(["design", "stock", "--params", str(out / "params.toml")]) == 0
    sim_out = tmp_path / "sim"
    assert (
        main(
            [
                "simulate",
                "balance",
                "--params",
                str(out / "params.toml"),
                "--duration",
                "0.5",
                "--no-animation",
                "--report-lang",
                "en",
                "--out",
                str(sim_out),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "simulate",
                "balance",
                "--params",
                str(tmp_path / "none.toml"),
                "--out",
                str(tmp_path / "sim2"),
            ]
        )
        == 2
    )
    from geeros.server.twin import SimulationCore, TwinSettings

    core = SimulationCore(TwinSettings(preset=None, params_file=str(out / "params.toml")))
    assert core.sim.params_list[0].K_t == fitted.K_t
    assert core.settings.params_file == str(out / "params.toml")  # kept across switches
    assert main(["serve", "--params", str(tmp_path / "none.toml")]) == 2  # refused up front
    # a second run may replace its own previous report
    assert main(["identify", str(stand_logs[0]), "--bootstrap", "0", "--out", str(out)]) == 0


def test_plan_in_both_languages(capsys):
    assert main(["identify", "--plan", "K,J_theta,R_m"]) == 0
    en = capsys.readouterr().out
    assert "CommandeEnTension2.py" in en and "Geeros.py" in en and "ohmmeter" in en
    fr = plan_text(["K", "R_m"], lang="fr")
    assert "ohmmètre" in fr and "créneau" in fr


def _bad(tmp_path, text, capsys, *extra):
    path = _write(tmp_path / "bad.csv", text)
    out = tmp_path / "out"
    code = main(["identify", str(path), "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert "bad.csv" in err
    return err


def _stand_rows(n=200, u="3.00", head="Temps,Consigne,omegaDroit,omegaGauche,TensionAlim"):
    rows = [head] + [f"{0.02 * k:.2f},{u},{min(k * 0.2, 8):.2f},0.00,7.60" for k in range(n)]
    return rows


def test_bad_logs_are_refused_naming_file_row_and_column(tmp_path, capsys):
    rows = _stand_rows()
    # missing column for the experiment
    head = "Temps,Consigne,omegaDroit,TensionAlim"
    err = _bad(
        tmp_path,
        "\n".join([head] + [",".join([*r.split(",")[:3], "7.60"]) for r in rows[1:]]),
        capsys,
    )
    assert "row 1" in err and "'omegaGauche'" in err
    # non-numeric cell
    bad = list(rows)
    bad[5] = "0.08,3.00,abc,0.00,7.60"
    err = _bad(tmp_path, "\n".join(bad), capsys)
    assert "row 6" in err and "'omegaDroit'" in err and "'abc'" in err
    # time going backwards (the program's clock restarted)
    bad = list(rows)
    bad[50] = "0.10,3.00,1.00,0.00,7.60"
    err = _bad(tmp_path, "\n".join(bad), capsys)
    assert "row 51" in err and "'Temps'" in err and "backwards" in err
    # too short
    err = _bad(tmp_path, "\n".join(rows[:20]), capsys)
    assert "too short" in err
    # saturated throughout
    err = _bad(tmp_path, "\n".join(_stand_rows(u="7.00")), capsys)
    assert "saturated" in err and "'Consigne'" in err


def test_bad_balancing_logs(tmp_path, capsys, balance_logs, stand_logs):
    lines = balance_logs[0].read_text().split("\n")
    head = lines[0].split(",")
    j = head.index("thetames")
    body = [r.split(",") for r in lines[1:]]
    body[40][j] = "1.000"  # the robot is down
    err = _bad(tmp_path, "\n".join([lines[0], *(",".join(r) for r in body)]), capsys)
    assert "row 42" in err and "'thetames'" in err
    with pytest.raises(LogError, match="missing column"):
        BalanceExperiment(read_log(_write(tmp_path / "x.csv", "Temps,thetames\n0,0\n1,0\n")))
    with pytest.raises(LogError, match="stand experiment needs"):
        StandExperiment(read_log(balance_logs[0]))
    with pytest.raises(GeerosInputError, match="unknown parameter"):
        fit([make_experiment(read_log(stand_logs[0]))], ["nope"], preset())


def test_yaw_steps_barely_reveal_J_psi_and_never_W(tmp_path):
    # The motors' reflected inertia (J_W + n^2 J_m) W^2/(2 R^2) = 0.025 kg m^2 dwarfs
    # J_psi = 0.0006 in yaw: a factor 2 on J_psi changes the residuals by ~13 % of their
    # size (measured), and the encoders alone see J_psi and W only together.
    true = preset().with_overrides({"J_psi": 0.0006})
    log = _write(tmp_path / "yaw.csv",
                 balance_log(true, yaw_steps=[(1.0, 45), (4.0, -45), (7.0, 0)], duration=10.0,
                             seed=3, gyro_bias_dps=1.0, accel_offset_g=0.01))  # fmt: skip
    e = make_experiment(read_log(log), "yaw")
    r = fit([e], ["J_psi"], preset())
    assert not r.identifiable["J_psi"] and "barely depend" in r.why["J_psi"]
    r = fit([e], ["J_psi", "W"], preset())
    assert not r.identifiable["W"] and "J_psi" in r.why["W"] and "ruler" in r.why["W"]


def test_cli_on_balancing_logs_with_multipliers(tmp_path, capsys):
    # A robot balancing with Geeros.py's speed multiplier Kp2 = 0.8 (not in its log): told
    # with --multipliers, the replay runs the same loop. Default fit for a balancing log
    # without yaw steps: J_theta, a and the two offsets.
    true = preset().with_overrides(BODY_TRUE)
    log = _write(tmp_path / "kp.csv",
                 balance_log(true, speed_steps=[(1.0, 20), (4.0, -20), (7.0, 0)], duration=9.0,
                             seed=4, multipliers={"Kp2": 0.8}))  # fmt: skip
    out = tmp_path / "out"
    assert main(["identify", str(log), "--multipliers", "Kp2=0.8", "--bootstrap", "0",
                 "--report-lang", "fr", "--out", str(out)]) == 0  # fmt: skip
    text = capsys.readouterr().out
    for name in ("J_theta", "a", "gyro_bias", "accel_offset"):
        assert name in text
    fitted = load_toml(out / "params.toml")
    assert abs(fitted.a / BODY_TRUE["a"] - 1) < 0.1
    assert "gyro_bias_dps" in (out / "params.toml").read_text()
    assert (out / "report.fr.html").is_file() and not (out / "report.html").exists()
    e = make_experiment(read_log(log), multipliers={"Kp2": 0.8})
    wrong = make_experiment(read_log(log))
    sens = {"gyro_bias": math.radians(GYRO_BIAS_DPS), "accel_offset": ACCEL_OFFSET_G}
    right_rms = replay_rms([e], true, sens)["kp.csv"]["omega_RD"]
    assert right_rms < replay_rms([wrong], true, sens)["kp.csv"]["omega_RD"]
    assert main(["identify", str(log), "--multipliers", "Kp=1", "--out", str(out)]) == 2


def test_output_directory_of_someone_else_is_refused(tmp_path, stand_logs, capsys):
    # A directory with a user's file, or a simulation report, is never replaced.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    assert main(["identify", str(stand_logs[0]), "--bootstrap", "0", "--out", str(mine)]) == 2
    assert (mine / "notes.txt").read_text() == "mine" and len(list(mine.iterdir())) == 1
    sim = tmp_path / "sim"
    assert main(["simulate", "balance", "--duration", "0.3", "--no-animation",
                 "--report-lang", "en", "--out", str(sim)]) == 0  # fmt: skip
    assert main(["identify", str(stand_logs[0]), "--bootstrap", "0", "--out", str(sim)]) == 2
    assert "not empty" in capsys.readouterr().err
