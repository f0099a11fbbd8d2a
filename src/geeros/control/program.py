"""The robot's control program (Geeros.py) as a vectorised object, and its linear closed loop.

:class:`ControlProgram` does at each tick what ``CalculVitesse`` of Geeros.py v3.1 does,
in its order (``docs/program.md`` lists every rule, how it is reproduced and what differs):

* **start** (a level test, not an edge): while stopped the program reads the
  accelerometer, ``ax = -accel_y * 9.81`` (``thetames * 9.81``), and starts as soon as
  ``ax * signe_ax < 0``. ``signe_ax = -1`` at power-on (a robot leaning forward starts at
  once); at each fall it takes the sign of ``thetames`` (``+1`` if ``thetames > 0``), so a
  robot lying on its face starts when lifted back past vertical. This is ``start="lift"``.
  On each start the integrators are reset, the estimate ``thetaest`` is 0 before the
  tick's filter update, and the received set-points are zeroed (the engine does that).
  ``start="immediate"``: the robot was held still at its initial tilt and is released at
  ``t = 0``: control runs from the first tick and the estimate starts at the
  accelerometer's static reading of that pose (given by the engine); after a fall the
  level rule applies. ``start="command"``: the program waits for :meth:`ControlProgram.start`
  (the twin's emulated lift), after a fall too.
* **fall**: ``|thetames| >= 1 g`` stops the control: ``en = 0`` from that tick on, motors
  at 0 V. While stopped the program waits in its start loop: nothing is integrated and
  ``thetaest`` stays 0.
* **en**: the program multiplies its measured speeds, tilt rate and set-points by ``en``
  (``vxmes = (omegaDroit + omegaGauche) R / 2 * en``...) before its law, and its voltages
  too: nothing can wind up while stopped, and the speeds it reports are 0 then.

:func:`stock_closed_loop` builds the stock law's linear closed loop (continuous with ideal
sensors, whose poles are the published ones, or discrete with the program's filter).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from geeros import robot
from geeros import validation as check
from geeros.control.base import Controller, Measurements, References
from geeros.control.controllers import STOCK_GAINS
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.params import ParameterSet
from geeros.robot import (  # the robot's thresholds, re-exported here
    FALL_THRESHOLD_G,
    SIGNE_AX_POWER_ON,
    START_GRAVITY,
)

START_MODES = ("immediate", "lift", "command")


@dataclass(frozen=True)
class ProgramConstants:
    """The program's own constants, apart from the plant's parameters.

    Geeros.py converts encoder counts and wheel speeds with its constants whatever the
    robot really is: ``omegaGauche = 2 ((2 * 3.141592 * counts) / 1632) / (Nmoy dt)``,
    ``vxmes = (omegaDroit + omegaGauche) R / 2``, ``ximes = -(omegaDroit - omegaGauche) R / W``
    with ``R = 0.045``, ``W = 0.14``. A plant whose track ``W`` differs (0.17 m in the
    document's parameters) therefore shows the real robot's mismatch: a 45 deg/s command
    turns it at ``45 * 0.14 / 0.17 = 37.1`` deg/s.

    Attributes
    ----------
    R : float
        Wheel radius the program uses, m (0.045).
    W : float
        Track width the program uses, m (0.14).
    pi : float
        The program's pi (3.141592).
    counts_per_rev : float
        Counts per wheel revolution the program assumes (``1632 / 2 = 816``).
    """

    R: float = robot.PROGRAM_R_M
    W: float = robot.PROGRAM_W_M
    pi: float = robot.PROGRAM_PI
    counts_per_rev: float = float(robot.COUNTS_PER_REV)

    def __post_init__(self) -> None:
        for name, low, high in (("R", 0.0, 0.5), ("W", 0.0, 2.0), ("pi", 3.0, 3.3),
                                ("counts_per_rev", 0.0, 1e6)):  # fmt: skip
            check.number(getattr(self, name), f"program.{name}", low=low, high=high,
                         low_open=True)  # fmt: skip


@dataclass
class ProgramOutput:
    """One tick of the program: commands ``(N, 2)`` and what happened.

    ``vx``, ``xi``: the speeds the program computed and reports (``vxmes``, ``ximes`` in
    the model's yaw sign), already multiplied by ``en``; ``en`` the enable flag (0 or 1).
    """

    V_cmd: np.ndarray
    theta_est: np.ndarray
    omega_est: np.ndarray
    started: np.ndarray
    fell: np.ndarray
    en: np.ndarray
    vx: np.ndarray
    xi: np.ndarray


@dataclass
class SensedTick:
    """What the program has after the first half of a period (:meth:`ControlProgram.sense`):
    the law's measurements and set-points (already times ``en``), ``dt2``, who started,
    fell and is enabled, and the estimator's outputs, ``(N,)``."""

    meas: Measurements
    ref: References
    dt2: np.ndarray | float
    started: np.ndarray
    fell: np.ndarray
    en: np.ndarray
    theta_est: np.ndarray
    omega_est: np.ndarray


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
                _t(
                    "unknown start mode {start!r}; use one of {START_MODES}",
                    start=start,
                    START_MODES=", ".join(START_MODES),
                )
            )
        self.controller = controller
        self.estimator = estimator
        self.n = n
        self.start_mode = start
        self.reset()

    def reset(self) -> None:
        """Back to power-on: not running, not fallen, everything cleared, ``signe_ax = -1``."""
        n = self.n
        self.controller.reset(n)
        self.estimator.reset(n, np.zeros(n))
        self.running = np.zeros(n, bool)
        self.fallen = np.zeros(n, bool)
        self.signe_ax = np.full(n, SIGNE_AX_POWER_ON)
        self._pending = np.zeros(n, bool)
        self._first = True
        self._V_x_prev = np.zeros(n)

    def start(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Request a start at the next tick (the twin's emulated lift) of stopped robots.

        Returns the robots that will start. Raises :class:`GeerosInputError` when every
        selected robot is already running: Geeros.py only starts from its waiting loop.
        """
        sel = np.ones(self.n, bool) if mask is None else np.asarray(mask, bool)
        stopped = sel & ~self.running
        if not stopped.any():
            from geeros.i18n import _t

            raise GeerosInputError(
                _t(
                    "start refused: control is already running (the program starts only while "
                    "stopped: after power-on or a fall)"
                )
            )
        self._pending = self._pending | stopped
        return stopped

    def restart(self, mask: np.ndarray, theta0: np.ndarray) -> None:
        """Start the robots of ``mask`` now, running or not, with the estimate ``theta0``
        (rad): a robot put down by hand in a new pose (:meth:`Simulation.place`)."""
        mask = np.asarray(mask, bool)
        self._pending &= ~mask
        self._begin(mask, np.asarray(theta0, float))

    def fall(self, mask: np.ndarray, side: np.ndarray) -> None:
        """Stop the robots of ``mask`` as at a fall, ``signe_ax`` from ``side`` (the sign
        of ``thetames``, or of the tilt on the ground)."""
        mask = np.asarray(mask, bool)
        self.running &= ~mask
        self.fallen |= mask
        self._pending &= ~mask
        self.signe_ax = np.where(mask, np.where(np.asarray(side) > 0, 1.0, -1.0), self.signe_ax)

    def set_gain_multipliers(self, **values: Any) -> None:
        """The remote multipliers ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2`` (if the law has them)."""
        setter = getattr(self.controller, "set_gain_multipliers", None)
        if setter is None:
            raise GeerosInputError(
                _t("controller {name!r} has no gain multipliers", name=self.controller.name)
            )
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
             psi: np.ndarray, vxref: np.ndarray, xiref: np.ndarray, dt2: np.ndarray | float,
             theta_static: np.ndarray | None = None,
             received_refs: bool = False,
             V_external: np.ndarray | None = None) -> ProgramOutput:  # fmt: skip
        """One period: start rule, estimator, fall test, control law. Arrays are ``(N,)``.

        ``theta_static``: the accelerometer's static reading of the initial pose, the
        estimate of ``start="immediate"`` at the first tick (default 0).
        ``received_refs``: the set-points were received (not a profile): a robot that
        starts uses 0 at this tick, as Geeros.py zeroes ``x1``, ``x2`` at each start.
        ``V_external``: see :meth:`control`. The same as :meth:`sense` then
        :meth:`control`.
        """
        sensed = self.sense(t, thetames, gyro, omega_RD, omega_RG, vx, xi, theta_m, psi,
                            vxref, xiref, dt2, theta_static, received_refs)  # fmt: skip
        return self.control(sensed, V_external)

    def sense(self, t: float, thetames: np.ndarray, gyro: np.ndarray, omega_RD: np.ndarray,
              omega_RG: np.ndarray, vx: np.ndarray, xi: np.ndarray, theta_m: np.ndarray,
              psi: np.ndarray, vxref: np.ndarray, xiref: np.ndarray, dt2: np.ndarray | float,
              theta_static: np.ndarray | None = None,
              received_refs: bool = False) -> SensedTick:  # fmt: skip
        """The first half of a period: start rule, estimator, fall test (see :meth:`tick`);
        what the control law will see."""
        n = self.n
        was_running = self.running.copy()
        # Start: the twin's lift, the level rule ax * signe_ax < 0, or the release at t = 0.
        level = (thetames * START_GRAVITY) * self.signe_ax < 0.0
        if self.start_mode == "command":
            want = self._pending.copy()
        elif self.start_mode == "immediate" and self._first:
            want = np.ones(n, bool)
        else:
            want = self._pending | level
        started = want & ~was_running
        self._pending[:] = False
        if started.any():
            release = self.start_mode == "immediate" and self._first
            theta0 = (theta_static if (release and theta_static is not None)
                      else np.zeros(n))  # fmt: skip
            self._begin(started, theta0)
        self._first = False
        if received_refs and started.any():
            vxref = np.where(started, 0.0, vxref)
            xiref = np.where(started, 0.0, xiref)
        theta_est, omega_est = self.estimator.update(thetames, gyro, vx, self._V_x_prev, dt2)
        # While waiting in its start loop the program keeps thetaest = 0.
        idle = ~(was_running | started)
        if idle.any():
            self.estimator.reset_robots(idle, np.zeros(n))
            theta_est = np.where(idle, 0.0, theta_est)
        # Fall: abs(thetames) < 1 keeps en = 1; else en = 0 and signe_ax = sign(thetames).
        fell = self.running & (np.abs(thetames) >= FALL_THRESHOLD_G)
        if fell.any():
            self.fall(fell, thetames)
        en = self.running.astype(np.float64)
        vx_en, xi_en = vx * en, xi * en
        meas = Measurements(t=t, thetames=thetames, omega=gyro * en, omega_RD=omega_RD,
                            omega_RG=omega_RG, vx=vx_en, xi=xi_en, theta_m=theta_m, psi=psi,
                            theta_est=theta_est, omega_est=omega_est * en)  # fmt: skip
        return SensedTick(meas=meas, ref=References(vxref * en, xiref * en), dt2=dt2,
                          started=started, fell=fell, en=en, theta_est=theta_est,
                          omega_est=omega_est)  # fmt: skip

    def control(self, sensed: SensedTick, V_external: np.ndarray | None = None) -> ProgramOutput:
        """The second half of a period: the control law on what :meth:`sense` gave.

        ``V_external``: voltages ``(N, 2)`` chosen outside the program (a user's controller,
        a learned policy): the control law is not called this period and these are the
        commands, whether the program runs or not; the start rule, estimator and fall
        test have run, so the estimate and ``running`` stay what the robot would report.
        """
        if V_external is not None:
            V_cmd = np.array(V_external, dtype=np.float64)
        else:
            # dt2 is a float, or an (N,) array when the period jitters per robot; the laws
            # here are elementwise in it.
            step = self.controller.step
            V = np.asarray(step(sensed.meas, sensed.ref, sensed.dt2), dtype=np.float64)  # type: ignore[arg-type]
            V_cmd = np.where(self.running[:, None], V, 0.0)
        m = sensed.meas
        return ProgramOutput(V_cmd=V_cmd, theta_est=sensed.theta_est, omega_est=sensed.omega_est,
                             started=sensed.started, fell=sensed.fell, en=sensed.en, vx=m.vx,
                             xi=m.xi)  # fmt: skip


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
        raise GeerosInputError(_t("dt = {dt!r} must be > 0 s", dt=dt))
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
