"""What theory predicts for the lab programs, from the model (``docs/labs.md``).

Computed with python-control from the stand's motor (:mod:`geeros.sim.stand`: the seed's
motor driving a wheel in the air, ``J domega/dt = b V - c omega``) and the programs' own
measurement, so that the twin's ``/ws`` figures can be checked against it
(``tests/test_programs.py``):

* :func:`motor_figures`: the time constant ``tau = J / c`` and the steady speed per volt
  ``K = b / c``;
* :func:`measured_speed_model`: the discrete transfer function from the voltage held over a
  period ``V[k]`` to the program's wheel speed ``omega[k]`` (the zero-order-hold
  discretisation of ``K / (s (tau s + 1))`` giving the wheel angle, then the 100 ms count
  window ``(theta[k] - theta[k-10]) / (10 dt)``, scaled by the program's ``pi``);
* :func:`frequency_response`: its gain and phase at frequencies (what a Bode point read
  from ``Consigne`` and ``omegaDroit`` gives);
* :func:`speed_pid_closed_loop`: AsservissementVitesse2.py's PI (``Kd = 0``, unsaturated)
  around it, from the speed set-point to the measured speed.

And the measured side, the same for the twin and a MyViz export of the robot:
:func:`run_program` (a twin stepped as a dashboard would keep it alive, its ``/ws``
messages) and :func:`measured_bode_point` (the gain and phase those messages give).

>>> from geeros.params import preset
>>> fig = motor_figures(preset())
>>> round(fig.tau_s * 1000, 1), round(fig.K_radps_per_V, 3)
(85.1, 2.762)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from geeros.params import ParameterSet
from geeros.robot import CONTROL_PERIOD_S, PROGRAM_PI, SPEED_WINDOW
from geeros.sim.stand import motor_coefficients


@dataclass(frozen=True)
class MotorFigures:
    """The stand's first-order motor: ``omega / V = K / (tau s + 1)``."""

    tau_s: float
    K_radps_per_V: float


def motor_figures(params: ParameterSet) -> MotorFigures:
    """Time constant (s) and steady speed per volt (rad/s per V) of a wheel in the air."""
    b, c, J = (float(v[0]) for v in motor_coefficients(params))
    return MotorFigures(J / c, b / c)


def measured_speed_model(params: ParameterSet, dt: float = CONTROL_PERIOD_S) -> Any:
    """``V[k] -> omega_meas[k]`` as a python-control discrete transfer function (period ``dt``)."""
    import control

    fig = motor_figures(params)
    angle = control.tf([fig.K_radps_per_V], [fig.tau_s, 1.0, 0.0])  # theta / V
    angle_d = control.c2d(angle, dt, method="zoh")
    n = SPEED_WINDOW
    # (1 - z^-n) / (n dt) = (z^n - 1) / (n dt z^n); the program's pi over the true one.
    window = control.tf(np.r_[1.0, np.zeros(n - 1), -1.0] * (PROGRAM_PI / math.pi) / (n * dt),
                        np.r_[1.0, np.zeros(n)], dt)  # fmt: skip
    return control.minreal(window * angle_d, verbose=False)


@dataclass(frozen=True)
class FrequencyPoint:
    """Gain (rad/s per V) and phase (deg) of the measured speed at one frequency (Hz)."""

    frequency_hz: float
    gain: float
    phase_deg: float


def frequency_response(params: ParameterSet, frequencies_hz: Any,
                       dt: float = CONTROL_PERIOD_S) -> list[FrequencyPoint]:  # fmt: skip
    """The Bode points of :func:`measured_speed_model` at ``frequencies_hz``."""
    sys = measured_speed_model(params, dt)
    out = []
    for f in np.atleast_1d(np.asarray(frequencies_hz, float)):
        h = complex(sys(np.exp(2j * math.pi * f * dt)))
        out.append(FrequencyPoint(float(f), abs(h), math.degrees(math.atan2(h.imag, h.real))))
    return out


def speed_pid_closed_loop(params: ParameterSet, Kp: float, Ki: float,
                          dt: float = CONTROL_PERIOD_S) -> Any:  # fmt: skip
    """Set-point -> measured speed under the program's PI, ``u = Kp e + I``, ``I += Ki dt e``.

    The integrator is updated after the command (``I(z) = Ki dt / (z - 1) E(z)``), as the
    program writes it; ``Kd = 0`` and no saturation (the anti-windup term is then 0).
    """
    import control

    C = control.tf([Kp, Ki * dt - Kp], [1.0, -1.0], dt)
    loop = C * measured_speed_model(params, dt)
    return control.feedback(loop, 1)


def run_program(twin: Any, ticks: int, keepalive: dict[str, Any] | None = None
                ) -> list[dict[str, str]]:  # fmt: skip
    """Step a twin ``ticks`` periods; the ``/ws`` messages it sent (one per send period).

    Parameters
    ----------
    twin : geeros.server.twin.Twin
        A twin whose loop is not running (stepped here with ``run_ticks``).
    ticks : int
        Control periods to run.
    keepalive : dict, optional
        A ``/ws`` message given every 100 ms, as MyViz resends its controls, so that the
        program's 2 s timeout never fires; ``None``: nothing sent.

    Returns
    -------
    list of dict
        The program's messages, keys to the strings it formats.
    """
    out = []
    for _ in range(ticks):
        k = twin.stats.ticks
        if keepalive is not None and k % 10 == 0:
            twin.submit("ws", message=keepalive).result()
        twin.run_ticks(1)
        if k % twin.robot_every == 0:
            out.append(dict(twin.frame.ws))
    return out


def _phasor(t: np.ndarray, y: np.ndarray, f: float) -> complex:
    # Least-squares phasor of y at f, with an offset.
    X = np.c_[np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)]
    a = np.linalg.lstsq(X, y, rcond=None)[0]
    return complex(a[0], a[1])


def measured_bode_point(rows: list[dict[str, Any]], f: float, skip_s: float = 1.0,
                        signal: str = "omegaDroit") -> FrequencyPoint:  # fmt: skip
    """The Bode point of ``signal`` against ``Consigne`` in CommandeEnTension2's messages.

    The messages before the program's control starts (``Temps`` restarts after the 5 s
    wait) and the first ``skip_s`` seconds of control (the transient) are left out; the
    rest is fitted with a sine at ``f`` plus an offset, by least squares.

    Parameters
    ----------
    rows : list of dict
        The ``/ws`` messages (``Temps``, ``Consigne``, ``signal``; strings or numbers).
    f : float
        The signal generator's frequency, Hz.
    skip_s : float
        Seconds of control left out at the start.
    signal : str
        The measured key (``omegaDroit`` or ``omegaGauche``).

    Returns
    -------
    FrequencyPoint
        Gain (rad/s per V) and phase (deg).
    """
    t, u, y = (np.array([float(r[k]) for r in rows]) for k in ("Temps", "Consigne", signal))
    resets = np.flatnonzero(np.diff(t) < 0)
    start = int(resets[0]) + 1 if resets.size else 0  # the first control step
    keep = np.arange(len(t)) >= start
    keep &= t > skip_s
    h = _phasor(t[keep], y[keep], f) / _phasor(t[keep], u[keep], f)
    return FrequencyPoint(float(f), abs(h), math.degrees(math.atan2(h.imag, h.real)))
