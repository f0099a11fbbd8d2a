"""Controllers behind one interface (:class:`geeros.control.base.Controller`).

* :class:`StockController`: the law of the robot's program Geeros.py, written as it is
  there (PI blocks, gains, multipliers, mixing, the program's yaw sign).
* :class:`StateFeedbackController`: ``V_x = -K_b [theta_est, v, omega, eta_v]``,
  ``V_psi = -K_y [xi, eta_xi]`` with the integrators ``eta_v += dt (v - vxref)``,
  ``eta_xi += dt (xi - xiref)`` (``docs/architecture.md``); LQR and pole placement.
* :func:`make_controller`: the registry, ``"stock"``, ``"lqr"``, ``"place"``.

To plug in your own: any object with ``name``, ``reset(n)`` and
``step(meas, ref, dt) -> (N, 2)`` volts ``[V_RD, V_RG]`` (see ``geeros.control.base``).
Optionally ``reset_robots(mask)`` (restart some robots of a batch) and
``set_gain_multipliers(**m)`` (the program's remote multipliers).

>>> import numpy as np
>>> from geeros.control.base import Measurements, References
>>> c = StockController()
>>> c.reset(1)
>>> z = np.zeros(1)
>>> meas = Measurements.zeros(1, theta_est=0.01)
>>> c.step(meas, References(z, z), 0.01).round(3).tolist()  # V_x = -Kiomega * theta
[[0.233, 0.233]]
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from geeros import robot
from geeros.control.base import Measurements, References
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot import MULTIPLIERS, STOCK_GAINS  # the robot's, re-exported here

#: The stock law as state feedback (architecture doc): K_b = [Kiomega, Kpvx, Kpomega, Kivx].
STOCK_K_B = np.array(robot.STOCK_K_B)
STOCK_K_Y = np.array(robot.STOCK_K_Y)


def _per_robot(value: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, float)
    if arr.ndim == 0 or arr.shape == (n,):
        out = np.broadcast_to(arr, (n,)).copy()
    else:
        raise GeerosInputError(
            _t(
                "{name} must be a number or have shape ({n},), got {shape}",
                name=name,
                n=n,
                shape=arr.shape,
            )
        )
    if not np.all(np.isfinite(out)):
        raise GeerosInputError(_t("{name} must be finite", name=name))
    return out


def _pair(right: np.ndarray, left: np.ndarray) -> np.ndarray:
    """``[V_RD, V_RG]`` columns, ``(N, 2)`` (cheaper than ``np.stack`` for small batches)."""
    out = np.empty((right.shape[0], 2))
    out[:, 0] = right
    out[:, 1] = left
    return out


class _Multipliers:
    """The program's remote gain multipliers Kp2, Ki2 (speed), Kpxi2, Kixi2 (yaw), default 1."""

    n: int
    mult: dict[str, np.ndarray]

    def _init_multipliers(self, n: int, keep: bool = True) -> None:
        old = getattr(self, "mult", {})
        self.mult = {k: (old[k] if keep and k in old and old[k].shape == (n,) else np.ones(n))
                     for k in MULTIPLIERS}  # fmt: skip

    def set_gain_multipliers(self, **values: Any) -> None:
        """Set some of ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2`` (numbers or ``(N,)`` arrays)."""
        for k, v in values.items():
            if k not in MULTIPLIERS:
                raise GeerosInputError(
                    _t(
                        "unknown gain multiplier {k!r}; known: {MULTIPLIERS}",
                        k=k,
                        MULTIPLIERS=", ".join(MULTIPLIERS),
                    )
                )
            self.mult[k] = _per_robot(v, self.n, k)


class StockController(_Multipliers):
    """The robot's program's control law, exactly as Geeros.py writes it.

    ``V_x = Kpvx Kp2 (0 vxref - vx) + I_v + Kpomega (0 - omega) + Kiomega (0 - thetaest)``,
    ``I_v += Kivx Ki2 dt2 (vxref - vx)``; yaw in the program's sign (``xi_p = -xi``):
    ``xi_cmd = Kpxi Kpxi2 (xiref_p - xi_p) + I_xi``, ``I_xi += Kixi Kixi2 dt2 (xiref_p - xi_p)``;
    mixing ``right = vx_cmd + tilt_cmd - xi_cmd``, ``left = vx_cmd + tilt_cmd + xi_cmd``.
    The integrators are updated after the command is formed, as in the program.

    The program's remote multipliers are set with ``set_gain_multipliers(**m)`` (any of
    ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``, numbers or ``(N,)`` arrays; default 1).

    Parameters
    ----------
    gains : dict, optional
        Any of :data:`STOCK_GAINS` to override, by the program's names (``Kpvx`` V s/m,
        ``Kivx`` V/m, ``Kpomega`` V s/rad, ``Kiomega`` V/rad, ``Kpxi`` V s/rad, ``Kixi``
        V/rad; the program's signs), numbers or ``(N,)`` arrays (one per robot).

    Raises
    ------
    GeerosInputError
        An unknown gain name, or a gain that is not finite; per-robot gains of another
        length than the batch, at :meth:`reset`.
    """

    name = "stock"

    def __init__(self, gains: dict[str, Any] | None = None) -> None:
        unknown = set(gains or {}) - set(STOCK_GAINS)
        if unknown:
            raise GeerosInputError(
                _t(
                    "unknown stock gain(s) {unknown}; known: {STOCK_GAINS}",
                    unknown=sorted(unknown),
                    STOCK_GAINS=", ".join(STOCK_GAINS),
                )
            )
        self.gains_in = {**STOCK_GAINS, **(gains or {})}
        self.n = 0
        # Ready for as many robots as the per-robot gains give (1 for scalars) until reset(n).
        self.reset(max(int(np.size(v)) for v in self.gains_in.values()))

    def reset(self, n: int) -> None:
        """Start ``n`` robots: integrators to zero, gains broadcast to ``(n,)``.

        Multipliers already set for ``n`` robots are kept; otherwise they return to 1.

        Parameters
        ----------
        n : int
            Number of robots of the batch.

        Raises
        ------
        GeerosInputError
            A gain that is not finite or not of shape ``()`` or ``(n,)``.
        """
        self.n = n
        self.g = {k: _per_robot(v, n, k) for k, v in self.gains_in.items()}
        self._init_multipliers(n)
        self.I_v = np.zeros(n)
        self.I_xi = np.zeros(n)

    def reset_robots(self, mask: np.ndarray) -> None:
        """Restart some robots of the batch: their two integrators to zero.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots to restart.
        """
        self.I_v[mask] = 0.0
        self.I_xi[mask] = 0.0

    def step(self, meas: Measurements, ref: References, dt: float | np.ndarray) -> np.ndarray:
        """One control period: the command, then the integrators' update.

        Parameters
        ----------
        meas : Measurements
            The tick's measurements (``vx``, ``omega_est``, ``theta_est``, ``xi`` are used).
        ref : References
            Speed (m/s) and yaw-rate (rad/s, model sign) set-points.
        dt : float or ndarray
            Measured period ``dt2``, s, used by the integrators.

        Returns
        -------
        ndarray, shape (N, 2)
            Motor voltages ``[V_RD, V_RG]``, V (not limited here).
        """
        g, m = self.g, self.mult
        vx, vxref = meas.vx, ref.vxref
        vx_cmd = g["Kpvx"] * m["Kp2"] * (0.0 * vxref - vx) + self.I_v
        tilt_cmd = g["Kpomega"] * (0.0 - meas.omega_est) + g["Kiomega"] * (0.0 - meas.theta_est)
        e_xi = -ref.xiref - (-meas.xi)  # program's convention: xiref_p - xi_p
        xi_cmd = g["Kpxi"] * m["Kpxi2"] * e_xi + self.I_xi
        self.I_v = self.I_v + g["Kivx"] * m["Ki2"] * dt * (vxref - vx)
        self.I_xi = self.I_xi + g["Kixi"] * m["Kixi2"] * dt * e_xi
        base = vx_cmd + tilt_cmd
        return _pair(base - xi_cmd, base + xi_cmd)


class StateFeedbackController(_Multipliers):
    """Augmented state feedback with integral action on speed and yaw rate.

    ``V_x = -K_b @ [theta_est, vx, omega_est, eta_v]``, ``eta_v += dt (vx - vxref)``;
    ``V_psi = -K_y @ [xi, eta_xi]``, ``eta_xi += dt (xi - xiref)``; ``[V_RD, V_RG] =
    [V_x + V_psi, V_x - V_psi]`` (eq. 43). The program's multipliers scale the speed terms
    (``Kp2`` on ``K_b[1]``, ``Ki2`` on ``K_b[3]``) and the yaw terms (``Kpxi2``, ``Kixi2``).

    Parameters
    ----------
    K_b : array (4,) or (N, 4)
        Balance gains (V/rad, V s/m, V s/rad, V/m).
    K_y : array (2,) or (N, 2)
        Yaw gains (V s/rad, V/rad).
    name : str
        Controller name.

    Raises
    ------
    GeerosInputError
        Gains of the wrong shape or not finite.
    """

    def __init__(self, K_b: Any, K_y: Any, name: str = "state-feedback") -> None:
        self.K_b_in = np.asarray(K_b, float)
        self.K_y_in = np.asarray(K_y, float)
        if self.K_b_in.shape[-1:] != (4,) or self.K_y_in.shape[-1:] != (2,):
            raise GeerosInputError(_t(
                "K_b must be (4,) or (N, 4) and K_y (2,) or (N, 2); got {shape}, {shape2}",
                shape=self.K_b_in.shape,
                shape2=self.K_y_in.shape
            ))  # fmt: skip
        if not (np.all(np.isfinite(self.K_b_in)) and np.all(np.isfinite(self.K_y_in))):
            raise GeerosInputError(_t("state-feedback gains must be finite"))
        self.name = name
        self.n = 0
        self.reset(self.K_b_in.shape[0] if self.K_b_in.ndim == 2 else 1)

    def reset(self, n: int) -> None:
        """Start ``n`` robots: integrators ``eta_v``, ``eta_xi`` to zero, gains to ``(n, .)``.

        Multipliers already set for ``n`` robots are kept; otherwise they return to 1.

        Parameters
        ----------
        n : int
            Number of robots of the batch.

        Raises
        ------
        GeerosInputError
            Per-robot gains ``(N, 4)`` or ``(N, 2)`` given for another number of robots.
        """
        for K in (self.K_b_in, self.K_y_in):
            if K.ndim == 2 and K.shape[0] != n:
                raise GeerosInputError(
                    _t("gains given for {shape} robots, batch has {n}", shape=K.shape[0], n=n)
                )
        self.n = n
        self.K_b = np.broadcast_to(self.K_b_in, (n, 4)).copy()
        self.K_y = np.broadcast_to(self.K_y_in, (n, 2)).copy()
        self._init_multipliers(n)
        self.eta_v = np.zeros(n)
        self.eta_xi = np.zeros(n)

    def reset_robots(self, mask: np.ndarray) -> None:
        """Restart some robots of the batch: their two integrators to zero.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots to restart.
        """
        self.eta_v[mask] = 0.0
        self.eta_xi[mask] = 0.0

    def step(self, meas: Measurements, ref: References, dt: float | np.ndarray) -> np.ndarray:
        """One control period: the command, then the integrators' update.

        Parameters
        ----------
        meas : Measurements
            The tick's measurements (``theta_est``, ``vx``, ``omega_est``, ``xi`` are used).
        ref : References
            Speed (m/s) and yaw-rate (rad/s, model sign) set-points.
        dt : float or ndarray
            Measured period ``dt2``, s, used by the integrators.

        Returns
        -------
        ndarray, shape (N, 2)
            Motor voltages ``[V_RD, V_RG] = [V_x + V_psi, V_x - V_psi]``, V (not limited
            here).
        """
        K, Ky, m = self.K_b, self.K_y, self.mult
        V_x = -(K[:, 0] * meas.theta_est + K[:, 1] * m["Kp2"] * meas.vx
                + K[:, 2] * meas.omega_est + K[:, 3] * m["Ki2"] * self.eta_v)  # fmt: skip
        V_psi = -(Ky[:, 0] * m["Kpxi2"] * meas.xi + Ky[:, 1] * m["Kixi2"] * self.eta_xi)
        self.eta_v = self.eta_v + dt * (meas.vx - ref.vxref)
        self.eta_xi = self.eta_xi + dt * (meas.xi - ref.xiref)
        return _pair(V_x + V_psi, V_x - V_psi)


CONTROLLERS = ("stock", "lqr", "place")


def _known_options(name: str, options: dict[str, Any], known: tuple[str, ...]) -> None:
    # A misspelt option is a user mistake (GeerosInputError), not a TypeError.
    known = tuple(k for k in known if k != "dt")  # the period is control_dt
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise GeerosInputError(_t(
            "unknown option(s) {unknown} for the {name} controller; known: {known}",
            unknown=', '.join(unknown),
            name=name,
            known=', '.join(known)
        ))  # fmt: skip


def make_controller(name: str, params: Any, control_dt: float = 0.01, **options: Any) -> Any:
    """A controller by name.

    Parameters
    ----------
    name : {"stock", "lqr", "place"}
        ``stock``: the program's law (:class:`StockController`); ``lqr``: LQR on the
        linearised plant (:func:`geeros.control.design.lqr`); ``place``: pole placement
        (:func:`geeros.control.design.place`), both as a :class:`StateFeedbackController`.
    params : ParameterSet
        The nominal robot the ``lqr`` and ``place`` designs use (unused by ``stock``).
    control_dt : float
        Control period, s, passed to the designs as their ``dt``.
    **options
        ``stock``: ``gains``; ``lqr``: ``Q``, ``R``, ``method``; ``place``:
        ``poles_b``, ``poles_y``, ``domain`` (the design functions' arguments except
        ``params`` and ``dt``).

    Returns
    -------
    StockController or StateFeedbackController

    Raises
    ------
    GeerosInputError
        Unknown name, unknown options or bad option values.
    """
    if name == "stock":
        _known_options(name, options, ("gains",))
        return StockController(**options)
    if name in ("lqr", "place"):
        from geeros.control import design  # lazy: written separately, imports heavier tools

        fn = design.lqr if name == "lqr" else design.place
        _known_options(name, options, tuple(inspect.signature(fn).parameters)[1:])
        if name == "lqr":
            d = design.lqr(params, dt=control_dt, **options)
        else:
            d = design.place(params, dt=control_dt, **options)
        return StateFeedbackController(d.K_b, d.K_y, name=name)
    raise GeerosInputError(
        _t(
            "unknown controller {name!r}; use one of {CONTROLLERS}",
            name=name,
            CONTROLLERS=", ".join(CONTROLLERS),
        )
    )
