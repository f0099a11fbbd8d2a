"""The robot's control program (Geeros.py) as a vectorised object, and its linear closed loop.

:class:`ControlProgram` does at each tick what the program's loop does: estimate the tilt
(complementary filter with the measured period ``dt2``, or a Kalman filter), run the
controller, and handle the start-when-lifted and stop-on-fall logic:

* start: control is off until ``thetames`` changes sign (the robot lifted past vertical,
  ``start="lift"``); then integrators and the estimate are reset (the estimate to 0, as
  the program does: the robot is at vertical then). ``start="immediate"`` starts at the
  first tick with the estimate set to the first ``thetames`` (the robot held still at that
  tilt); ``start="command"`` waits for :meth:`ControlProgram.start` (the twin's explicit
  start, emulating a lift).
* fall: ``|thetames| >= 1 g`` stops the control (motors 0 V) and records a ``fall``; in
  ``lift`` and ``command`` modes the program re-arms and restarts on the next lift/start.

:func:`stock_closed_loop` builds the stock law's linear closed loop (continuous with ideal
sensors, whose poles are the published ones, or discrete with the program's filter).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from geeros.control.base import Controller, Measurements, References
from geeros.control.controllers import STOCK_GAINS
from geeros.errors import GeerosInputError
from geeros.params import ParameterSet

START_MODES = ("immediate", "lift", "command")
#: Stop-on-fall threshold of the program, g.
FALL_THRESHOLD_G = 1.0


@dataclass
class ProgramOutput:
    """One tick of the program: commands ``(N, 2)`` and what happened."""

    V_cmd: np.ndarray
    theta_est: np.ndarray
    omega_est: np.ndarray
    started: np.ndarray
    fell: np.ndarray


class ControlProgram:
    """Geeros.py's loop for a batch of ``n`` robots.

    Parameters
    ----------
    controller : Controller
        The control law (``reset``/``step``); its output is zeroed while not running.
    estimator : Estimator
        Tilt estimator (see :mod:`geeros.control.estimators`).
    n : int
        Number of robots.
    start : {"immediate", "lift", "command"}
        Start logic (module docstring).
    """

    def __init__(self, controller: Controller, estimator: Any, n: int,
                 start: str = "immediate") -> None:  # fmt: skip
        if start not in START_MODES:
            raise GeerosInputError(
                f"unknown start mode {start!r}; use one of {', '.join(START_MODES)}"
            )
        self.controller = controller
        self.estimator = estimator
        self.n = n
        self.start_mode = start
        self.reset()

    def reset(self) -> None:
        """Back to power-on: not running, not fallen, everything cleared."""
        n = self.n
        self.controller.reset(n)
        self.estimator.reset(n, np.zeros(n))
        self.running = np.zeros(n, bool)
        self.fallen = np.zeros(n, bool)
        self._pending = np.full(n, self.start_mode == "immediate")
        self._prev_sign: np.ndarray | None = None
        self._V_x_prev = np.zeros(n)

    def start(self, mask: np.ndarray | None = None) -> None:
        """Request a start at the next tick (the twin's emulated lift)."""
        sel = np.ones(self.n, bool) if mask is None else np.asarray(mask, bool)
        self._pending = self._pending | sel

    def stop(self) -> None:
        """Stop control (motors 0 V) without a fall."""
        self.running[:] = False
        self._pending[:] = False

    def set_gain_multipliers(self, **values: Any) -> None:
        """The remote multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2`` (if the law has them)."""
        setter = getattr(self.controller, "set_gain_multipliers", None)
        if setter is None:
            raise GeerosInputError(f"controller {self.controller.name!r} has no gain multipliers")
        setter(**values)

    def note_applied(self, V_applied: np.ndarray) -> None:
        """The voltages actually applied over the coming period (the Kalman filter's input)."""
        self._V_x_prev = (V_applied[:, 0] + V_applied[:, 1]) / 2.0

    def _begin(self, mask: np.ndarray, theta0: np.ndarray) -> None:
        reset_robots = getattr(self.controller, "reset_robots", None)
        if reset_robots is not None:
            reset_robots(mask)
        else:
            self.controller.reset(self.n)  # a user law without per-robot reset restarts all
        self.estimator.reset_robots(mask, theta0)
        self.running |= mask
        self.fallen &= ~mask

    def tick(self, t: float, thetames: np.ndarray, gyro: np.ndarray, omega_RD: np.ndarray,
             omega_RG: np.ndarray, vx: np.ndarray, xi: np.ndarray, theta_m: np.ndarray,
             psi: np.ndarray, vxref: np.ndarray, xiref: np.ndarray,
             dt2: np.ndarray | float) -> ProgramOutput:  # fmt: skip
        """One period: start/fall logic, estimator, control law. Arrays are ``(N,)``."""
        sign = thetames >= 0.0
        if self.start_mode == "lift":
            if self._prev_sign is not None:
                self._pending |= (sign != self._prev_sign) & ~self.running
            theta0 = np.zeros(self.n)
        else:
            theta0 = thetames
        self._prev_sign = sign
        started = self._pending & ~self.running
        if started.any():
            self._begin(started, theta0)
        self._pending &= ~started
        fell = self.running & (np.abs(thetames) >= FALL_THRESHOLD_G)
        if fell.any():
            self.running &= ~fell
            self.fallen |= fell
        theta_est, omega_est = self.estimator.update(thetames, gyro, vx, self._V_x_prev, dt2)
        meas = Measurements(t=t, thetames=thetames, omega=gyro, omega_RD=omega_RD,
                            omega_RG=omega_RG, vx=vx, xi=xi, theta_m=theta_m, psi=psi,
                            theta_est=theta_est, omega_est=omega_est)  # fmt: skip
        # dt2 is a float, or an (N,) array when the period jitters per robot; the laws here
        # are elementwise in it.
        step = self.controller.step
        V = np.asarray(step(meas, References(vxref, xiref), dt2), dtype=np.float64)  # type: ignore[arg-type]
        V_cmd = np.where(self.running[:, None], V, 0.0)
        return ProgramOutput(V_cmd=V_cmd, theta_est=theta_est, omega_est=omega_est,
                             started=started, fell=fell)  # fmt: skip


_BLOCK = ("theta", "v_m", "omega", "xi")


def stock_closed_loop(params: ParameterSet, gains: dict[str, float] | None = None,
                      dt: float | None = None, tau: float = 1.0) -> ct.StateSpace:  # fmt: skip
    """Linear closed loop of the stock law on the upright linearisation, ideal sensors.

    Parameters
    ----------
    params : ParameterSet
        Plant parameters (linearised by :func:`geeros.linear.linearize`).
    gains : dict, optional
        Stock gains to override (:data:`geeros.control.controllers.STOCK_GAINS`).
    dt : float, optional
        ``None``: continuous time, the law applied continuously with ``thetaest = theta``
        (states ``theta, v_m, omega, xi, I_v, I_xi``). A period (s): the digital program
        with a zero-order hold, the complementary filter on ideal measurements and the
        integrators as written (states ``theta, v_m, omega, xi, thetaest_prev, I_v, I_xi``).
    tau : float
        Complementary filter time constant for the discrete loop, s.

    Returns
    -------
    control.StateSpace
        Inputs ``vxref`` (m/s), ``xiref`` (rad/s); outputs the states and ``V_x``, ``V_psi``.

    Examples
    --------
    >>> from geeros.params import preset
    >>> ev = np.linalg.eigvals(stock_closed_loop(preset("document")).A)
    >>> sorted(np.round(ev, 2).tolist(), key=lambda z: (z.real, z.imag))  # balance, yaw
    [(-9.21-9.7j), (-9.21+9.7j), (-5.7-1.78j), (-5.7+1.78j), (-1.09-1.04j), (-1.09+1.04j)]
    """
    from geeros.linear import T_VX_VPSI, linearize

    k = {**STOCK_GAINS, **(gains or {})}
    lin = linearize(params)
    idx = [lin.index(s) for s in _BLOCK]
    A = lin.A[np.ix_(idx, idx)]
    B = (lin.B @ T_VX_VPSI)[idx, :]
    # Law: V_x = -Kpvx v - Kpomega omega - Kiomega thetaest + I_v,
    #      V_psi = -Kpxi (xi - xiref) - I_xi.
    Kx = np.array([[-k["Kiomega"], -k["Kpvx"], -k["Kpomega"], 0.0], [0.0, 0.0, 0.0, -k["Kpxi"]]])
    if dt is None:
        # z = [x(4), I_v, I_xi]; dI_v = Kivx (vxref - v), dI_xi = Kixi (xi - xiref)
        Acl = np.zeros((6, 6))
        Acl[:4, :4] = A + B @ Kx
        Acl[:4, 4] = B[:, 0]
        Acl[:4, 5] = -B[:, 1]
        Acl[4, 1] = -k["Kivx"]
        Acl[5, 3] = k["Kixi"]
        Bcl = np.zeros((6, 2))
        Bcl[:4, 1] = B[:, 1] * k["Kpxi"]
        Bcl[4, 0] = k["Kivx"]
        Bcl[5, 1] = -k["Kixi"]
        U = np.zeros((2, 6))  # V_x, V_psi outputs
        U[:, :4] = Kx
        U[0, 4], U[1, 5] = 1.0, -1.0
        D = np.array([[0.0, 0.0], [0.0, k["Kpxi"]]])
        C = np.vstack([np.eye(6), U])
        return ct.ss(Acl, Bcl, C, np.vstack([np.zeros((6, 2)), D]),
                     states=[*_BLOCK, "I_v", "I_xi"], inputs=["vxref", "xiref"],
                     outputs=[*_BLOCK, "I_v", "I_xi", "V_x", "V_psi"], name="stock_cl")  # fmt: skip
    if not dt > 0:
        raise GeerosInputError(f"dt = {dt!r} must be > 0 s")
    d = ct.c2d(ct.ss(A, B, np.eye(4), np.zeros((4, 2))), dt, method="zoh")
    Ad, Bd = np.asarray(d.A), np.asarray(d.B)
    # thetaest_k = a_om omega_k + a_th theta_k + a_prev thetaest_{k-1} (Geeros.py, dt2 = dt)
    a_om, a_th, a_prev = tau * dt / (dt + tau), dt / (dt + tau), tau / (dt + tau)
    est = np.array([a_th, 0.0, a_om, 0.0, a_prev, 0.0, 0.0])  # row over z
    # z = [x(4), thetaest_prev, I_v, I_xi]; u_k = F z_k + G r_k
    F = np.zeros((2, 7))
    F[0] = -k["Kiomega"] * est
    F[0, 1] += -k["Kpvx"]
    F[0, 2] += -k["Kpomega"]
    F[0, 5] += 1.0
    F[1, 3] = -k["Kpxi"]
    F[1, 6] = -1.0
    G = np.array([[0.0, 0.0], [0.0, k["Kpxi"]]])
    Acl = np.zeros((7, 7))
    Acl[:4, :4] = Ad
    Acl[:4] += Bd @ F
    Acl[4] = est
    Acl[5] = np.eye(7)[5]
    Acl[5, 1] = -k["Kivx"] * dt
    Acl[6] = np.eye(7)[6]
    Acl[6, 3] = k["Kixi"] * dt
    Bcl = np.zeros((7, 2))
    Bcl[:4] = Bd @ G
    Bcl[5, 0] = k["Kivx"] * dt
    Bcl[6, 1] = -k["Kixi"] * dt
    C = np.vstack([np.eye(7), F])
    Dcl = np.vstack([np.zeros((7, 2)), G])
    return ct.ss(Acl, Bcl, C, Dcl, dt,
                 states=[*_BLOCK, "thetaest_prev", "I_v", "I_xi"], inputs=["vxref", "xiref"],
                 outputs=[*_BLOCK, "thetaest_prev", "I_v", "I_xi", "V_x", "V_psi"],
                 name="stock_cl_discrete")  # fmt: skip
