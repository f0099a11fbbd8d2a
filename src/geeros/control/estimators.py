"""Tilt estimators: the program's complementary filter and a steady-state Kalman filter.

Both take the measurements the program has (``thetames`` in g, used as an angle as the
program does; the gyro tilt rate; the encoders' ``vx``) and return the tilt estimate
``theta_est`` (rad) and the tilt-rate estimate ``omega_est`` (rad/s), one per robot.

>>> import numpy as np
>>> f = ComplementaryFilter(tau=1.0)
>>> f.reset(1, np.zeros(1))
>>> for _ in range(500):
...     th, om = f.update(np.array([0.1]), np.zeros(1), np.zeros(1), np.zeros(1), 0.01)
>>> round(float(th[0]), 4)  # after 5 tau the estimate has reached the accelerometer's DC
0.0993
"""

from __future__ import annotations

import inspect
from typing import Any, Protocol

import numpy as np
import scipy.linalg

from geeros import robot
from geeros.errors import GeerosInputError
from geeros.i18n import _t


class Estimator(Protocol):
    """What :class:`geeros.control.program.ControlProgram` needs from an estimator."""

    name: str

    def reset(self, n: int, theta0: np.ndarray) -> None:
        """Start ``n`` robots with tilt estimate ``theta0`` (rad).

        Parameters
        ----------
        n : int
            Number of robots.
        theta0 : ndarray, shape (n,) or scalar
            Initial tilt estimate, rad.
        """
        ...

    def reset_robots(self, mask: np.ndarray, theta0: np.ndarray) -> None:
        """Restart the robots selected by ``mask`` with estimate ``theta0[mask]``.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots to restart.
        theta0 : ndarray, shape (N,)
            Their new tilt estimate, rad (entries outside ``mask`` are not used).
        """
        ...

    def update(self, thetames: np.ndarray, gyro: np.ndarray, vx: np.ndarray, V_x: np.ndarray,
               dt2: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One tick; ``V_x`` is the input applied over the previous period (V).

        Parameters
        ----------
        thetames : ndarray, shape (N,)
            Accelerometer tilt measurement, g, used as an angle (rad) as the program does.
        gyro : ndarray, shape (N,)
            Gyro tilt rate, rad/s.
        vx : ndarray, shape (N,)
            Encoders' longitudinal speed, m/s.
        V_x : ndarray, shape (N,)
            The balance voltage applied over the previous period, V.
        dt2 : float or ndarray
            Measured period, s.

        Returns
        -------
        theta_est : ndarray, shape (N,)
            Tilt estimate, rad.
        omega_est : ndarray, shape (N,)
            Tilt-rate estimate, rad/s.
        """
        ...


class ComplementaryFilter:
    """Geeros.py's filter, ``thetaest = (tau dt2 omega + dt2 thetames + tau thetaest)/(dt2 + tau)``.

    It is the backward-Euler discretisation of ``tau dthetaest/dt = thetames - thetaest +
    tau omega``: low-pass on the accelerometer, high-pass on the integrated gyro, DC gain 1
    from ``thetames``, time constant ``tau`` (1 s in the program). The measured period
    ``dt2`` is used, as the program does. ``omega_est`` is the gyro itself.

    Parameters
    ----------
    tau : float
        Time constant, s (> 0; default the program's 1 s).

    Raises
    ------
    GeerosInputError
        If ``tau`` is not finite and positive.
    """

    name = "complementary"

    def __init__(self, tau: float = robot.FILTER_TAU_S) -> None:
        if not (np.isfinite(tau) and tau > 0):
            raise GeerosInputError(_t("estimator tau = {tau!r} must be > 0 s", tau=tau))
        self.tau = float(tau)
        self.theta = np.zeros(0)

    def reset(self, n: int, theta0: np.ndarray) -> None:
        """Start ``n`` robots with tilt estimate ``theta0``.

        Parameters
        ----------
        n : int
            Number of robots.
        theta0 : ndarray, shape (n,) or scalar
            Initial tilt estimate, rad.
        """
        self.theta = np.array(np.broadcast_to(theta0, (n,)), float)

    def reset_robots(self, mask: np.ndarray, theta0: np.ndarray) -> None:
        """Restart the robots selected by ``mask`` with estimate ``theta0[mask]``.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots to restart.
        theta0 : ndarray, shape (N,) or scalar
            Their new tilt estimate, rad (entries outside ``mask`` are not used).
        """
        self.theta = np.where(mask, theta0, self.theta)

    def update(self, thetames: np.ndarray, gyro: np.ndarray, vx: np.ndarray, V_x: np.ndarray,
               dt2: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One tick of the filter.

        Parameters
        ----------
        thetames : ndarray, shape (N,)
            Accelerometer tilt measurement, g, used as an angle (rad) as the program does.
        gyro : ndarray, shape (N,)
            Gyro tilt rate, rad/s.
        vx : ndarray, shape (N,)
            Encoders' speed, m/s (not used by this filter).
        V_x : ndarray, shape (N,)
            Balance voltage of the previous period, V (not used by this filter).
        dt2 : float or ndarray
            Measured period, s.

        Returns
        -------
        theta_est : ndarray, shape (N,)
            Tilt estimate, rad.
        omega_est : ndarray, shape (N,)
            The gyro itself, rad/s.
        """
        tau = self.tau
        self.theta = (tau * dt2 * gyro + dt2 * thetames + tau * self.theta) / (dt2 + tau)
        return self.theta, gyro


def kalman_gain(
    A: np.ndarray, C: np.ndarray, Qn: np.ndarray, Rn: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state Kalman gain (filter form) and prior covariance.

    For ``x+ = A x + w``, ``y = C x + v`` with covariances ``Qn``, ``Rn``:

    ``P`` solves the discrete algebraic Riccati equation
    ``P = A P A' - A P C' (C P C' + Rn)^-1 C P A' + Qn`` and ``K = P C' (C P C' + Rn)^-1``,
    so that ``x_hat = x_prior + K (y - C x_prior)``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State transition matrix of the sampled model.
    C : ndarray, shape (p, n)
        Measurement matrix.
    Qn : ndarray, shape (n, n)
        Process noise covariance (symmetric, positive semidefinite).
    Rn : ndarray, shape (p, p)
        Measurement noise covariance (symmetric, positive definite).

    Returns
    -------
    K : ndarray, shape (n, p)
        Filter-form Kalman gain.
    P : ndarray, shape (n, n)
        Steady-state prior (predicted) error covariance.

    Raises
    ------
    numpy.linalg.LinAlgError, ValueError
        From :func:`scipy.linalg.solve_discrete_are` when the Riccati equation has no
        stabilising solution (e.g. ``(A, C)`` not detectable).
    """
    P = scipy.linalg.solve_discrete_are(A.T, C.T, Qn, Rn)
    K = P @ C.T @ np.linalg.inv(C @ P @ C.T + Rn)
    return K, P


class KalmanFilter:
    """Steady-state discrete Kalman filter on the balance block ``[theta, v_m, omega]``.

    Designed on the zero-order-hold discretisation (period ``dt``) of the linearised plant
    (:func:`geeros.linear.linearize`, upright) with input ``V_x``; measurements
    ``[thetames (as theta), vx (as v_m), gyro (as omega)]``, in the state order. One design
    per distinct parameter set in the batch.

    Parameters
    ----------
    params : sequence of ParameterSet (one per robot) or a single ParameterSet
        Parameters of the design model.
    dt : float
        Design period, s (the nominal control period).
    sigma_theta : float
        Standard deviation of ``thetames`` as a tilt measurement, rad (default 0.02: the
        body's acceleration in the accelerometer dominates its white noise).
    sigma_gyro : float
        Gyro noise, rad/s (default 0.005: filtered white noise plus bias).
    sigma_vx : float
        Encoder speed error, m/s (default 0.01: window lag and quantisation).
    sigma_V : float
        Process noise as an input voltage error, V (default 0.3: PWM steps, model error).
    sigma_state : float
        Small extra process noise on every state (default 1e-4) to keep the design regular.

    Raises
    ------
    GeerosInputError
        A standard deviation that is not finite and positive.
    """

    name = "kalman"

    def __init__(
        self,
        params: Any,
        dt: float,
        sigma_theta: float = 0.02,
        sigma_gyro: float = 0.005,
        sigma_vx: float = 0.01,
        sigma_V: float = 0.3,
        sigma_state: float = 1e-4,
    ) -> None:
        import control as ct

        from geeros.linear import linearize
        from geeros.params import ParameterSet

        for name, value in (("sigma_theta", sigma_theta), ("sigma_gyro", sigma_gyro),
                            ("sigma_vx", sigma_vx), ("sigma_V", sigma_V),
                            ("sigma_state", sigma_state)):  # fmt: skip
            # Squared in the covariances: 1e-6 to 1e6 keeps every product a finite float.
            if isinstance(value, bool) or not (
                isinstance(value, int | float | np.floating) and 1e-6 <= value <= 1e6
            ):
                raise GeerosInputError(
                    _t(
                        "estimator {name} = {value!r} must be in [1e-06, 1e+06]",
                        name=name,
                        value=value,
                    )
                )
        plist = [params] if isinstance(params, ParameterSet) else list(params)
        keys = [tuple(p.as_array()) for p in plist]
        unique = list(dict.fromkeys(keys))
        self.index = np.array([unique.index(k) for k in keys])
        self.C = np.eye(3)
        Rn = np.diag([sigma_theta**2, sigma_vx**2, sigma_gyro**2])  # y = [theta, v_m, omega]
        A_list, B_list, K_list = [], [], []
        for k in unique:
            p = plist[keys.index(k)]
            sub = linearize(p).subsystem(("theta", "v_m", "omega"), ("V_x",))
            d = ct.c2d(sub, dt, method="zoh")
            Ad, Bd = np.asarray(d.A), np.asarray(d.B)
            Qn = sigma_V**2 * Bd @ Bd.T + sigma_state**2 * np.eye(3)
            K, _ = kalman_gain(Ad, self.C, Qn, Rn)
            A_list.append(Ad)
            B_list.append(Bd[:, 0])
            K_list.append(K)
        self.A = np.array(A_list)[self.index]
        self.B = np.array(B_list)[self.index]
        self.K = np.array(K_list)[self.index]
        self.Qn, self.Rn, self.dt = Qn, Rn, dt
        self.z = np.zeros((len(plist), 3))

    def reset(self, n: int, theta0: np.ndarray) -> None:
        """Start ``n`` robots with tilt estimate ``theta0``, speed and tilt rate zero.

        A filter designed for one robot serves any ``n``.

        Parameters
        ----------
        n : int
            Number of robots.
        theta0 : ndarray, shape (n,) or scalar
            Initial tilt estimate, rad.

        Raises
        ------
        GeerosInputError
            If the filter was designed for several robots and ``n`` differs.
        """
        if n != self.A.shape[0] and self.A.shape[0] == 1:
            self.A, self.B, self.K = (np.repeat(m, n, axis=0) for m in (self.A, self.B, self.K))
        if n != self.A.shape[0]:
            raise GeerosInputError(
                _t("Kalman filter designed for {shape} robots, not {n}", shape=self.A.shape[0], n=n)
            )
        self.z = np.zeros((n, 3))
        self.z[:, 0] = theta0

    def reset_robots(self, mask: np.ndarray, theta0: np.ndarray) -> None:
        """Restart the robots selected by ``mask``: tilt ``theta0[mask]``, the rest zero.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            The robots to restart.
        theta0 : ndarray, shape (N,) or scalar
            Their new tilt estimate, rad (entries outside ``mask`` are not used).
        """
        self.z[mask] = 0.0
        self.z[mask, 0] = np.broadcast_to(theta0, mask.shape)[mask]

    def update(self, thetames: np.ndarray, gyro: np.ndarray, vx: np.ndarray, V_x: np.ndarray,
               dt2: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One tick: predict with ``V_x`` over the design period, correct with the readings.

        Parameters
        ----------
        thetames : ndarray, shape (N,)
            Accelerometer tilt measurement, g, taken as the tilt (rad).
        gyro : ndarray, shape (N,)
            Gyro tilt rate, rad/s.
        vx : ndarray, shape (N,)
            Encoders' speed, m/s, taken as ``v_m``.
        V_x : ndarray, shape (N,)
            Balance voltage applied over the previous period, V.
        dt2 : float or ndarray
            Measured period, s (not used: the filter is designed at ``dt``).

        Returns
        -------
        theta_est : ndarray, shape (N,)
            Tilt estimate, rad.
        omega_est : ndarray, shape (N,)
            Tilt-rate estimate, rad/s.
        """
        prior = np.einsum("nij,nj->ni", self.A, self.z) + self.B * V_x[:, None]
        y = np.stack([thetames, vx, gyro], axis=1)  # in the state order theta, v_m, omega
        self.z = prior + np.einsum("nij,nj->ni", self.K, y - prior)
        return self.z[:, 0], self.z[:, 2]


def _known_options(name: str, options: dict[str, Any], known: tuple[str, ...]) -> None:
    # A misspelt option is a user mistake (GeerosInputError), not a TypeError.
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise GeerosInputError(_t(
            "unknown option(s) {unknown} for the {name} estimator; known: {known}",
            unknown=', '.join(unknown),
            name=name,
            known=', '.join(known)
        ))  # fmt: skip


ESTIMATORS = ("complementary", "kalman")


def make_estimator(name: str, params: Any, dt: float, **options: Any) -> Estimator:
    """An estimator by name: ``"complementary"`` (default, ``tau``) or ``"kalman"``.

    Parameters
    ----------
    name : {"complementary", "kalman"}
        :class:`ComplementaryFilter` (the program's) or :class:`KalmanFilter`.
    params : ParameterSet or sequence of ParameterSet
        Design model of the Kalman filter (one per robot or one for all); unused by the
        complementary filter.
    dt : float
        Design period of the Kalman filter, s; unused by the complementary filter.
    **options
        ``complementary``: ``tau``; ``kalman``: ``sigma_theta``, ``sigma_gyro``,
        ``sigma_vx``, ``sigma_V``, ``sigma_state`` (see the classes).

    Returns
    -------
    Estimator

    Raises
    ------
    GeerosInputError
        Unknown name or unknown options.
    """
    if name == "complementary":
        _known_options(name, options, ("tau",))
        return ComplementaryFilter(**options)
    if name == "kalman":
        _known_options(name, options, tuple(inspect.signature(KalmanFilter).parameters)[2:])
        return KalmanFilter(params, dt, **options)
    raise GeerosInputError(
        _t(
            "unknown estimator {name!r}; use one of {ESTIMATORS}",
            name=name,
            ESTIMATORS=", ".join(ESTIMATORS),
        )
    )
