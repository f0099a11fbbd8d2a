"""The figures of ``docs/labs.md``: theory from the model (:mod:`geeros.labs`) and the twin's
lab programs measured from their ``/ws`` messages (in process, faster than real time).

``python benchmarks/lab_figures.py [--preset document]`` prints:

* the stand's motor: time constant and steady speed per volt;
* Bode points of the measured wheel speed (``tension``, a 3 V sine): model, twin, and the
  bare first-order motor (what the count window and the hold add);
* the speed-PID step (``vitesse``, 5 rad/s, Kp 0.25, Ki 5, Kd 0): overshoot, peak time and
  2 % settling time of the closed-loop model and of the twin, and the closed-loop poles;
* the heading step (``angle``, 30 deg): time to 90 %, overshoot, settling time, final
  ``Angle`` and the body's true heading;
* the ball casters (``boules``, 20 cm/s): time to 90 % of the speed.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

from geeros.labs import (
    frequency_response,
    measured_bode_point,
    motor_figures,
    run_program,
    speed_pid_closed_loop,
)
from geeros.params import preset
from geeros.server.twin import Twin, TwinSettings, make_core

WAIT = 500


def _col(rows: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) for r in rows])


def _after_wait(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    t = _col(rows, "Temps")
    return rows[int(np.argmax(np.diff(t) < 0)) + 1 :]


def _step_figures(t: np.ndarray, y: np.ndarray, target: float) -> tuple[float, float, float]:
    """Overshoot (%), peak time (s), 2 % settling time (s)."""
    k = int(np.argmax(y))
    outside = np.flatnonzero(np.abs(y - target) > 0.02 * abs(target))
    settle = t[outside[-1] + 1] if outside.size and outside[-1] + 1 < len(t) else t[0]
    return 100 * (y[k] - target) / target, float(t[k]), float(settle)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--preset", default="document")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    p = preset(args.preset)
    settings = TwinSettings(preset=args.preset)

    fig = motor_figures(p)
    print(f"motor on the stand: tau = {fig.tau_s * 1000:.1f} ms, "
          f"K = {fig.K_radps_per_V:.3f} rad/s per V")  # fmt: skip

    print("Bode (omegaDroit / Consigne): f Hz | model gain, phase | twin gain, phase | "
          "first-order gain, phase")  # fmt: skip
    for f in (0.2, 0.5, 1.0, 2.0, 5.0):
        tw = Twin(make_core, TwinSettings(**{**settings.__dict__, "program": "tension"}))
        sine = {"typeSignal": 1, "offset": 0, "amplitude": 3, "frequence": f, "moteurint": 0}
        rows = run_program(tw, WAIT + 100 + round(max(4 / f, 2.0) / 0.01), sine)
        h = measured_bode_point(rows, f, skip_s=1.0)
        th = frequency_response(p, [f])[0]
        first = fig.K_radps_per_V / complex(1, 2 * math.pi * f * fig.tau_s)
        print(f"  {f:4.1f} | {th.gain:.3f}, {th.phase_deg:6.1f} | {h.gain:.3f}, "
              f"{h.phase_deg:6.1f} | {abs(first):.3f}, "
              f"{math.degrees(math.atan2(first.imag, first.real)):6.1f}")  # fmt: skip

    import control

    cl = speed_pid_closed_loop(p, 0.25, 5.0)
    n = 300
    tm, ym = control.forced_response(cl, T=np.arange(n) * 0.01, U=np.full(n, 5.0))
    poles = control.poles(cl)
    dominant = sorted(poles, key=lambda z: -abs(z))[:2]
    s_dom = [complex(np.log(z) / 0.01) for z in dominant]
    tw = Twin(make_core, TwinSettings(**{**settings.__dict__, "program": "vitesse"}))
    msg = {"typeSignal": 0, "offset": 5, "amplitude": 0, "frequence": 0, "moteurint": 0,
           "Kp": 0.25, "Ki": 5, "Kd": 0}  # fmt: skip
    rows = _after_wait(run_program(tw, WAIT + n, msg))
    w = _col(rows, "omegaDroit")
    tt = np.arange(len(w)) * 0.02
    print("speed-PID step 5 rad/s (Kp 0.25, Ki 5): overshoot %, peak s, settling (2 %) s")
    print("  model: {:.0f} %, {:.2f} s, {:.2f} s".format(*_step_figures(tm, ym, 5.0)))
    print("  twin:  {:.0f} %, {:.2f} s, {:.2f} s".format(*_step_figures(tt, w, 5.0)))
    print("  dominant closed-loop poles (continuous equivalent): "
          + ", ".join(f"{s.real:.1f}{s.imag:+.1f}j" for s in s_dom))  # fmt: skip

    tw = Twin(make_core, TwinSettings(**{**settings.__dict__, "program": "angle"}))
    run_program(tw, WAIT + 1, None)
    tw.submit("start").result()
    run_program(tw, 100, {"_crc": 0})
    rows = run_program(tw, 800, {"psiref": 30, "vref": 0, "_crc": 0})
    ang = _col(rows, "Angle")
    t = np.arange(len(ang)) * 0.1
    t90 = t[int(np.argmax(ang >= 27))]
    over, _, settle = _step_figures(t, ang, 30.0)
    print(f"heading step 30 deg: 90 % at {t90:.1f} s, overshoot {over:.0f} %, settling (2 %) "
          f"{settle:.1f} s, final Angle {ang[-1]:.2f} deg, true heading "
          f"{-math.degrees(tw.frame.tick['psi']):.2f} deg to the right "
          f"(30 x 0.14 / W = {30 * 0.14 / p.W:.2f})")  # fmt: skip

    tw = Twin(make_core, TwinSettings(**{**settings.__dict__, "program": "boules"}))
    rows = _after_wait(run_program(tw, WAIT + 300, {"vref": 20, "xiref": 0, "_crc": 0}))
    v = _col(rows, "Vitesse longitudinale")
    t = np.arange(len(v)) * 0.1
    print(f"ball casters 20 cm/s: 90 % at {t[int(np.argmax(v >= 0.18))]:.1f} s, "
          f"final {v[-1]:.2f} m/s")  # fmt: skip


if __name__ == "__main__":
    main()
