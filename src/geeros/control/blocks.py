"""The two design blocks (balance, yaw) augmented with their integrators, and their loops.

:func:`augmented_models` splits :func:`geeros.linear.linearize` into the balance block
``z_b = [theta, v_m, omega, eta_v]`` (input ``V_x``) and the yaw block ``z_y = [xi,
eta_xi]`` (input ``V_psi``), continuous and sampled (:mod:`geeros.control.design` explains
the augmentation); :func:`closed_loop_poles` and :func:`loop_margins` analyse the loops
``V_x = -K_b z_b``, ``V_psi = -K_y z_y``; :func:`program_estimator_poles` the balance loop
with the program's complementary filter (a partial model: the loop as the simulator runs
it is :func:`geeros.sim.loop.digital_loop`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike

from geeros import validation as check
from geeros.control.design_inputs import Method, check_dt
from geeros.linear import linearize
from geeros.params import ParameterSet


@dataclass(frozen=True)
class Margins:
    """Stability margins of one loop broken at the plant input.

    Attributes
    ----------
    loop : str
        ``"V_x"`` or ``"V_psi"``.
    domain : str
        ``"continuous"`` (``L(s) = K (sI - A)^-1 B``) or ``"discrete"`` (``L(z) = K (zI -
        Ad)^-1 Bd`` on the ZOH model at ``dt``).
    gain_margin : float
        Factor by which the loop gain may change before instability (``inf`` if none). The
        balance plant is open-loop unstable, so its margin is below 1: a lower gain margin,
        the loop stays stable down to that fraction of the gain.
    phase_margin_deg : float
        Phase margin (deg).
    gain_crossover : float
        Frequency where ``|L| = 1`` (rad/s), NaN if none.
    phase_crossover : float
        Frequency where the phase is -180 deg (rad/s), NaN if none.
    stability_margin : float
        Smallest distance of the Nyquist curve to -1 (dimensionless).
    """

    loop: str
    domain: str
    gain_margin: float
    phase_margin_deg: float
    gain_crossover: float
    phase_crossover: float
    stability_margin: float

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB (negative for a lower margin)."""
        gm = self.gain_margin
        return 20.0 * math.log10(gm) if math.isfinite(gm) and gm > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """Plain values, non-finite ones as ``None`` (JSON has no inf / NaN)."""
        out: dict[str, Any] = {"loop": self.loop, "domain": self.domain}
        for key in (
            "gain_margin",
            "gain_margin_db",
            "phase_margin_deg",
            "gain_crossover",
            "phase_crossover",
            "stability_margin",
        ):
            value = float(getattr(self, key))
            out[key] = value if math.isfinite(value) else None
        return out


@dataclass(frozen=True)
class AugmentedModels:
    """The two blocks augmented with their integrators, continuous and sampled.

    ``Ac_b (4, 4)``, ``Bc_b (4, 1)``: ``z_b' = Ac_b z_b + Bc_b V_x``; ``Ad_b``, ``Bd_b`` the
    sampled model (ZOH plant, forward-Euler integrator); likewise ``*_y`` for yaw (2 states).

    Attributes
    ----------
    Ac_b, Bc_b : ndarray, shapes (4, 4) and (4, 1)
        Continuous balance block on ``z_b = [theta, v_m, omega, eta_v]``, input ``V_x`` (V).
    Ad_b, Bd_b : ndarray, shapes (4, 4) and (4, 1)
        The balance block sampled at ``dt``.
    Ac_y, Bc_y : ndarray, shapes (2, 2) and (2, 1)
        Continuous yaw block on ``z_y = [xi, eta_xi]``, input ``V_psi`` (V).
    Ad_y, Bd_y : ndarray, shapes (2, 2) and (2, 1)
        The yaw block sampled at ``dt``.
    dt : float
        Sampling period, s.
    """

    Ac_b: np.ndarray
    Bc_b: np.ndarray
    Ad_b: np.ndarray
    Bd_b: np.ndarray
    Ac_y: np.ndarray
    Bc_y: np.ndarray
    Ad_y: np.ndarray
    Bd_y: np.ndarray
    dt: float


def augmented_models(params: ParameterSet, dt: float = 0.01) -> AugmentedModels:
    """The balance and yaw blocks of the true linearisation, augmented with integrators.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters.
    dt : float
        Control period (s), in ``[1e-4, 0.1]``.

    Returns
    -------
    AugmentedModels
    """
    dt = check_dt(dt)
    lin = linearize(params)
    balance = lin.subsystem(("theta", "v_m", "omega"), ("V_x",))
    yaw = lin.subsystem(("xi",), ("V_psi",))
    Ac_b, Bc_b, Ad_b, Bd_b = _augment(balance, np.array([0.0, 1.0, 0.0]), dt)
    Ac_y, Bc_y, Ad_y, Bd_y = _augment(yaw, np.array([1.0]), dt)
    return AugmentedModels(Ac_b, Bc_b, Ad_b, Bd_b, Ac_y, Bc_y, Ad_y, Bd_y, dt)


def _augment(block: ct.StateSpace, C: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    # Continuous: eta' = C x - ref. Sampled: ZOH plant, eta[k+1] = eta[k] + dt (C x[k] - ref).
    n = block.nstates
    A = np.asarray(block.A, float)
    B = np.asarray(block.B, float)
    sampled = ct.c2d(ct.ss(A, B, np.eye(n), np.zeros((n, 1))), dt, "zoh")
    Ac = np.zeros((n + 1, n + 1))
    Ac[:n, :n] = A
    Ac[n, :n] = C
    Bc = np.zeros((n + 1, 1))
    Bc[:n] = B
    Ad = np.zeros((n + 1, n + 1))
    Ad[:n, :n] = sampled.A
    Ad[n, :n] = dt * C
    Ad[n, n] = 1.0
    Bd = np.zeros((n + 1, 1))
    Bd[:n] = sampled.B
    return Ac, Bc, Ad, Bd


def closed_loop_poles(
    models: AugmentedModels, K_b: ArrayLike, K_y: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Continuous and sampled closed-loop poles (balance 4 then yaw 2) for given gains.

    Parameters
    ----------
    models : AugmentedModels
        The augmented blocks (:func:`augmented_models`).
    K_b : array_like, shape (4,)
        Balance gains, ``V_x = -K_b z_b`` (V/rad, V s/m, V s/rad, V/m).
    K_y : array_like, shape (2,)
        Yaw gains, ``V_psi = -K_y z_y`` (V s/rad, V/rad).

    Returns
    -------
    poles_continuous : ndarray, shape (6,)
        Eigenvalues of ``Ac - Bc K``, rad/s, each block fastest first (decreasing
        ``|s|``; of a conjugate pair, positive imaginary part first).
    poles_discrete : ndarray, shape (6,)
        Eigenvalues of ``Ad - Bd K`` (z), each block fastest first (increasing ``|z|``).
    """
    K_b = np.asarray(K_b, float).reshape(1, 4)
    K_y = np.asarray(K_y, float).reshape(1, 2)
    pc = np.concatenate(
        [
            _sorted_eig(models.Ac_b - models.Bc_b @ K_b, sampled=False),
            _sorted_eig(models.Ac_y - models.Bc_y @ K_y, sampled=False),
        ]
    )
    pd = np.concatenate(
        [
            _sorted_eig(models.Ad_b - models.Bd_b @ K_b, sampled=True),
            _sorted_eig(models.Ad_y - models.Bd_y @ K_y, sampled=True),
        ]
    )
    return pc, pd


def loop_margins(
    models: AugmentedModels, K_b: np.ndarray, K_y: np.ndarray, domain: Method
) -> dict[str, Margins]:
    """Margins of each loop broken at the plant input, ``L = K (sI - A)^-1 B`` (or in z).

    Gain and phase margins and crossovers come from ``control.stability_margins``. The
    stability margin ``min |1 + L|`` is evaluated here on a dense frequency grid (up to
    1e4 rad/s, or the Nyquist frequency ``pi/dt``), because for an LQR loop ``|1 + L|``
    decreases monotonically to 1 and python-control then finds no minimum.

    Parameters
    ----------
    models : AugmentedModels
        The augmented blocks (:func:`augmented_models`).
    K_b : ndarray, shape (4,)
        Balance gains (V/rad, V s/m, V s/rad, V/m).
    K_y : ndarray, shape (2,)
        Yaw gains (V s/rad, V/rad).
    domain : {"continuous", "discrete"}
        ``L(s)`` on the continuous blocks, or ``L(z)`` on the sampled ones at
        ``models.dt``.

    Returns
    -------
    dict of str to Margins
        ``"V_x"`` (balance) and ``"V_psi"`` (yaw).
    """
    out = {}
    for loop, K, (Ac, Bc, Ad, Bd) in (
        ("V_x", K_b, (models.Ac_b, models.Bc_b, models.Ad_b, models.Bd_b)),
        ("V_psi", K_y, (models.Ac_y, models.Bc_y, models.Ad_y, models.Bd_y)),
    ):
        Kr = np.asarray(K, float).reshape(1, -1)
        if domain == "continuous":
            L = ct.ss(Ac, Bc, Kr, np.zeros((1, 1)))
            w = np.logspace(-3, 4, 4000)
        else:
            L = ct.ss(Ad, Bd, Kr, np.zeros((1, 1)), models.dt)
            w = np.logspace(-3, math.log10(math.pi / models.dt), 4000)
        with warnings.catch_warnings():
            # python-control falls back from its polynomial method to a frequency-response
            # one for these ill-scaled loops, and says so; the fallback is what we want.
            warnings.simplefilter("ignore")
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(L)
        sm = float(
            np.min(
                np.abs(
                    1.0
                    + np.asarray(
                        L(1j * w if domain == "continuous" else np.exp(1j * w * models.dt))
                    ).reshape(-1)
                )
            )
        )
        out[loop] = Margins(
            loop=loop,
            domain=domain,
            gain_margin=float(gm),
            phase_margin_deg=float(pm),
            gain_crossover=float(wgc),
            phase_crossover=float(wpc),
            stability_margin=sm,
        )
    return out


def program_estimator_poles(
    params: ParameterSet,
    K_b: ArrayLike,
    dt: float = 0.01,
    tau: float = 1.0,
    imu_height: float | None = None,
    contamination: bool = True,
) -> np.ndarray:
    """Sampled balance-loop poles when the tilt comes from the program's estimator.

    A partial model, kept to study the estimator alone: it leaves out the encoder on the
    motor shaft, the 100 ms speed window, the IMU's filter and the sensors' timing, which
    move the fast pair from about -9.8 +- 10.2j to -1.4 +- 9.5j. The loop as the
    simulator runs it is :func:`geeros.sim.loop.digital_loop` (what ``geeros design``
    prints).

    The designs assume the tilt is measured; the robot's program estimates it with its
    complementary filter ``thetaest_k = (tau dt omega_k + dt thetames_k + tau
    thetaest_{k-1}) / (dt + tau)``, and its accelerometer reads, linearised,
    ``thetames = theta - (dv_m/dt + h domega/dt) / g``: the body's own acceleration at the
    IMU height ``h`` enters the tilt measurement (:func:`geeros.model.symbolic.imu_expressions`).
    The accelerations at the sample instant depend on the voltage still held from the
    previous period, so the loop's state is ``[theta, v_m, omega, eta_v, thetaest_prev,
    V_x_prev]``, with ``V_x = -K_b [thetaest, v_m, omega, eta_v]``.

    Parameters
    ----------
    params : ParameterSet
        Physical parameters.
    K_b : array_like, shape (4,)
        Balance gains (the stock law: ``[-23.3, -15.3, -1.87, -6.8]``).
    dt : float
        Control period (s).
    tau : float
        Filter time constant (s); the program's is 1 s.
    imu_height : float, optional
        IMU height above the axle (m); default the body height ``a``.
    contamination : bool
        ``False`` measures ``thetames = theta`` (an ideal inclinometer), to compare.

    Returns
    -------
    ndarray, shape (6,)
        Closed-loop poles in z, sorted by decreasing modulus (the slowest first).

    Examples
    --------
    >>> from geeros.params import preset
    >>> from geeros.robot import STOCK_K_B
    >>> z = program_estimator_poles(preset("document"), STOCK_K_B)
    >>> bool(np.all(np.abs(z) < 1))
    True
    """
    dt = check_dt(dt)
    check.number(tau, "tau", low=0.0, low_open=True, unit="s")
    h = check.number(params.a if imu_height is None else imu_height, "imu_height", low=0.0,
                     high=2.0, unit="m")  # fmt: skip
    K = np.asarray(K_b, float).reshape(4)
    models = augmented_models(params, dt)
    Ac, Bc = models.Ac_b[:3, :3], models.Bc_b[:3, 0]
    Ad, Bd = models.Ad_b[:3, :3], models.Bd_b[:3, 0]
    n = 6  # theta, v_m, omega, eta_v, thetaest_prev, V_x_prev
    # thetames_k over the loop state: theta_k minus the body's acceleration at h, over g.
    meas = np.zeros(n)
    meas[0] = 1.0
    if contamination:
        acc = np.zeros(n)
        acc[:3] = Ac[1] + h * Ac[2]
        acc[5] = Bc[1] + h * Bc[2]
        meas -= acc / params.g
    a_om, a_th, a_prev = tau * dt / (dt + tau), dt / (dt + tau), tau / (dt + tau)
    est = a_th * meas
    est[2] += a_om
    est[4] += a_prev
    # V_x,k = -K_b [thetaest_k, v_m, omega, eta_v]
    F = -K[0] * est
    F[1:4] -= K[1:4]
    Acl = np.zeros((n, n))
    Acl[:3, :3] = Ad
    Acl[:3] += np.outer(Bd, F)
    Acl[3, 3] = 1.0
    Acl[3, 1] = dt  # eta_v[k+1] = eta_v[k] + dt v_m[k] (vref = 0)
    Acl[4] = est
    Acl[5] = F
    z = np.linalg.eigvals(Acl)
    return z[np.argsort(-np.abs(z), kind="stable")]


def _sorted_eig(M: np.ndarray, sampled: bool) -> np.ndarray:
    # Fastest first, as the published list: decreasing |s|, or increasing |z|; +j first.
    ev = np.linalg.eigvals(M)
    speed = np.abs(ev) if not sampled else -np.abs(ev)
    return ev[np.lexsort((-ev.imag, -speed))]
