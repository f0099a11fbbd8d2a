"""The controller interface: what the simulation engine, the twin and users' code share.

A controller sees what the robot's program sees (measurements, set-points, the measured
step time ``dt2``) and returns the two motor voltage commands. All arrays carry the robot
index on their only axis, shape ``(N,)``, so one controller object drives a whole batch.

To plug in your own, write a class with ``name``, ``reset(n)`` and
``step(meas, ref, dt)`` (no base class to inherit: :class:`Controller` is a protocol) and
give it to :class:`~geeros.sim.engine.SimConfig` as ``controller=``. Here a proportional-
derivative law on the estimated tilt, with a speed term, balances the simulated robot:

>>> import numpy as np
>>> class TiltPD:
...     name = "tilt-pd"
...     def __init__(self, kp: float = 23.3, kd: float = 1.87, kv: float = 15.3) -> None:
...         self.kp, self.kd, self.kv = kp, kd, kv
...     def reset(self, n: int) -> None:
...         self.n = n
...     def step(self, meas: "Measurements", ref: "References", dt: float) -> np.ndarray:
...         V_x = self.kp * meas.theta_est + self.kd * meas.omega_est + self.kv * meas.vx
...         return np.column_stack([V_x, V_x])  # [V_RD, V_RG], V
>>> isinstance(TiltPD(), Controller)
True
>>> from geeros import SimConfig, simulate
>>> x0 = np.zeros(8); x0[4] = np.radians(5)
>>> res = simulate(SimConfig(controller=TiltPD(), x0=x0, duration=3.0, seed=1))
>>> str(res.status[0]), bool(np.abs(res["theta"][-1, 0]) < np.radians(1))
('ok', True)

The same object can drive :meth:`geeros.sim.engine.Simulation.step` from outside the
program (``sim.step(u=...)``), which is what :mod:`geeros.gym` does with a policy's
actions.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass(kw_only=True)
class Measurements:
    """What the robot's program has at a control tick, one value per robot (shape ``(N,)``).

    Built by keyword (the eleven fields are easy to swap by position); :meth:`zeros` gives
    a robot at rest with only the fields you name changed:

    >>> m = Measurements.zeros(2, theta_est=[0.01, -0.02])
    >>> m.theta_est.tolist(), m.vx.tolist()
    ([0.01, -0.02], [0.0, 0.0])

    Attributes
    ----------
    t : float
        Time of the tick (s).
    thetames : ndarray
        Accelerometer tilt measurement, ``-accel_y`` in g (about ``sin(theta)`` at rest).
    omega : ndarray
        Gyro tilt rate, ``-gyro_x`` (rad/s).
    omega_RD, omega_RG : ndarray
        Wheel speeds from the encoders' 10-period sliding window (rad/s, > 0 forward).
    vx : ndarray
        Longitudinal speed ``(omega_RD + omega_RG) R / 2`` (m/s).
    xi : ndarray
        Yaw rate ``(omega_RD - omega_RG) R / W`` (rad/s, > 0 to the left).
    theta_m, psi : ndarray
        Mean wheel angle and yaw from the encoder counts (rad), for full-state designs.
    theta_est : ndarray
        The estimator's tilt (rad).
    omega_est : ndarray
        The estimator's tilt rate (rad/s); the gyro for the complementary filter.
    """

    t: float
    thetames: np.ndarray
    omega: np.ndarray
    omega_RD: np.ndarray
    omega_RG: np.ndarray
    vx: np.ndarray
    xi: np.ndarray
    theta_m: np.ndarray
    psi: np.ndarray
    theta_est: np.ndarray
    omega_est: np.ndarray

    @classmethod
    def zeros(cls, n: int, t: float = 0.0, **values: Any) -> Measurements:
        """Measurements of ``n`` robots at rest, with some fields given.

        Parameters
        ----------
        n : int
            Number of robots.
        t : float
            Time of the tick, s.
        **values : array_like
            Fields to set (names of the attributes), each broadcast to shape ``(n,)``.

        Raises
        ------
        TypeError
            An unknown field name.
        """
        names = [f.name for f in fields(cls) if f.name != "t"]
        unknown = sorted(set(values) - set(names))
        if unknown:
            from geeros.i18n import _t

            raise TypeError(_t(
                "Measurements has no field {unknown}",
                unknown=', '.join(unknown)
            ))  # fmt: skip
        arrays = {
            k: np.broadcast_to(np.asarray(values.get(k, 0.0), float), (n,)).copy() for k in names
        }
        return cls(t=float(t), **arrays)


@dataclass
class References:
    """Set-points, one per robot: speed ``vxref`` (m/s) and yaw rate ``xiref`` (rad/s).

    Parameters
    ----------
    vxref : ndarray
        Speed set-point, m/s, shape ``(N,)``.
    xiref : ndarray
        Yaw-rate set-point, rad/s (> 0 turning left), shape ``(N,)``.
    """

    vxref: np.ndarray
    xiref: np.ndarray


@runtime_checkable
class Controller(Protocol):
    """A digital controller. ``step`` returns voltages ``(N, 2)`` as ``[V_RD, V_RG]``."""

    name: str

    def reset(self, n: int) -> None:
        """Clear integrators and memory for ``n`` robots (called at start / lift).

        Parameters
        ----------
        n : int
            Number of robots of the batch.
        """
        ...

    def step(self, meas: Measurements, ref: References, dt: float) -> np.ndarray:
        """One control period of measured length ``dt`` (the program's ``dt2``).

        Parameters
        ----------
        meas : Measurements
            What the program measured at this tick, arrays ``(N,)``.
        ref : References
            Set-points, arrays ``(N,)``.
        dt : float or ndarray
            Measured period ``dt2``, s (per robot when the period jitters).
        """
        ...
