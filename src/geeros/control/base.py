"""The controller interface: what the simulation engine, the twin and users' code share.

A controller sees what the robot's program sees (measurements, set-points, the measured
step time ``dt2``) and returns the two motor voltage commands. All arrays carry the robot
index on their only axis, shape ``(N,)``, so one controller object drives a whole batch.

To plug in your own, write a class with ``reset(n)`` and ``step(meas, ref, dt)``:

>>> import numpy as np
>>> class Zero:
...     name = "zero"
...     def reset(self, n: int) -> None:
...         self.n = n
...     def step(self, meas: "Measurements", ref: "References", dt: float) -> np.ndarray:
...         return np.zeros((self.n, 2))
>>> isinstance(Zero(), Controller)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass
class Measurements:
    """What the robot's program has at a control tick, one value per robot (shape ``(N,)``).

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


@dataclass
class References:
    """Set-points, one per robot: speed ``vxref`` (m/s) and yaw rate ``xiref`` (rad/s)."""

    vxref: np.ndarray
    xiref: np.ndarray


@runtime_checkable
class Controller(Protocol):
    """A digital controller. ``step`` returns voltages ``(N, 2)`` as ``[V_RD, V_RG]``."""

    name: str

    def reset(self, n: int) -> None:
        """Clear integrators and memory for ``n`` robots (called at start / lift)."""
        ...

    def step(self, meas: Measurements, ref: References, dt: float) -> np.ndarray:
        """One control period of measured length ``dt`` (the program's ``dt2``)."""
        ...
