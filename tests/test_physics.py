"""Physics checks of the model beyond the seed's own numbers.

Each check is also run on a deliberately wrong model (a flipped sign), to show that it
can fail: energy conservation, linear-vs-nonlinear agreement, mirror symmetry, and the
upright equilibrium.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from scipy.linalg import expm

from geeros.linear import linearize
from geeros.model import _kernels
from geeros.model.numeric import GeerosModel
from geeros.params import ParameterSet, preset

RNG_SEED = 7
Rhs = Callable[[np.ndarray], np.ndarray]


def lossless() -> ParameterSet:
    """Eq. (56) without motor (K_t = K_b = 0), friction (d = f_w = 0); gravity stays on."""
    return preset().with_overrides({"K": 0.0, "d": 0.0, "f_w": 0.0}, name="lossless")


def rk4(rhs: Rhs, x: np.ndarray, h: float, n: int) -> np.ndarray:
    """Plain RK4 for a deliberately modified right-hand side (the model's own is in C)."""
    for _ in range(n):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def large_motion_start() -> np.ndarray:
    x = np.zeros(8)
    x[4] = 1.0  # theta = 1 rad: the body falls, swings through horizontal and beyond
    x[7] = 3.0  # xi = 3 rad/s: yaw coupled to the tilt through the body's inertia
    return x


# --- Energy --------------------------------------------------------------------------------


def test_lossless_energy_is_conserved() -> None:
    # T1 + T2 + U (eqs. 17, 19, 21) over 10 s of nonlinear motion, RK4 at h = 1e-4 s (C).
    # RK4's energy error per unit time scales as (h omega_max)^4 omega_max, about 1e-13
    # here; the bound 1e-9 leaves four orders of margin and fails on any non-conservative
    # term (the sign-flip tests below drift by more than 1e-3).
    model = GeerosModel(lossless(), backend="c")
    x = large_motion_start()
    E0 = model.energy(x).sum()
    drift, swing = 0.0, 0.0
    for _ in range(100):  # 100 chunks of 0.1 s
        x = model.step(x, np.zeros(2), 1e-4, nsteps=1000)
        drift = max(drift, abs(model.energy(x).sum() - E0) / abs(E0))
        swing = max(swing, abs(x[4]))
    assert swing > np.pi / 2  # genuinely nonlinear motion: the body went past horizontal
    assert drift < 1e-9


def test_energy_check_fails_with_gravity_flipped() -> None:
    # Dynamics with g -> -g (a sign error in the potential), energy with the true g.
    p = lossless().as_array()
    p_bad = p.copy()
    p_bad[12] = -p[12]  # g
    good = GeerosModel(p, backend="c")
    bad = GeerosModel(p_bad, backend="c")
    x0 = large_motion_start()
    E0 = good.energy(x0).sum()
    x = bad.step(x0, np.zeros(2), 1e-4, nsteps=10_000)
    assert abs(good.energy(x).sum() - E0) / abs(E0) > 1e-3


def test_energy_check_fails_with_a_flipped_centrifugal_term() -> None:
    # A copy of the rhs in which the terms in xi of the tilt and speed equations (the
    # centrifugal coupling of eq. 24) change sign: energy drifts, while the true rhs
    # integrated the same way (NumPy RK4, h = 1e-3 s, 1 s) conserves it.
    p = lossless().as_array()
    w = np.zeros(3)

    def rhs(x: np.ndarray) -> np.ndarray:
        return _kernels.rigid_rhs(x, np.zeros(2), w, p)

    def rhs_flipped(x: np.ndarray) -> np.ndarray:
        f = rhs(x)
        no_yaw = x.copy()
        no_yaw[7] = 0.0
        f0 = rhs(no_yaw)
        f[5:7] = f0[5:7] - (f[5:7] - f0[5:7])
        return f

    model = GeerosModel(p, backend="numpy")
    x0 = large_motion_start()
    E0 = model.energy(x0).sum()
    ok = abs(model.energy(rk4(rhs, x0, 1e-3, 1000)).sum() - E0) / E0
    wrong = abs(model.energy(rk4(rhs_flipped, x0, 1e-3, 1000)).sum() - E0) / E0
    assert ok < 1e-7  # h = 1e-3: (h omega)^4 ~ 1e-9 per unit time
    assert wrong > 1e-3


# --- Linear vs nonlinear -------------------------------------------------------------------


def _linear_response(A: np.ndarray, B: np.ndarray, x0: np.ndarray, u: np.ndarray,
                     ts: np.ndarray) -> np.ndarray:  # fmt: skip
    """Exact response of dx/dt = A x + B u (u constant), by the augmented exponential."""
    n = len(x0)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = A
    aug[:n, n] = B @ u
    return np.array([(expm(aug * t) @ np.append(x0, 1.0))[:n] for t in ts])


def _nonlinear_response(model: GeerosModel, x0: np.ndarray, u: np.ndarray,
                        ts: np.ndarray) -> np.ndarray:  # fmt: skip
    out = [x0]
    x = x0
    for dt in np.diff(ts):
        x = model.step(x, u, 1e-4, nsteps=round(dt / 1e-4))  # RK4 error ~1e-14: negligible
        out.append(x)
    return np.array(out)


def _linearisation_errors(A: np.ndarray) -> tuple[float, float, float]:
    """Worst error over 0.3 s for eps = 0.01 and 0.005, and the response's size at 0.01."""
    p = preset()
    lin = linearize(p)
    model = GeerosModel(p, backend="c")
    ts = np.linspace(0.0, 0.3, 31)
    direction = np.zeros(8)
    direction[4] = 1.0  # theta0 = eps rad
    u_dir = np.array([1.0, -0.5])  # eps V on the right motor, -eps/2 V on the left
    errs, size = [], 0.0
    for eps in (0.01, 0.005):
        x_lin = _linear_response(A, lin.B, eps * direction, eps * u_dir, ts)
        x_nl = _nonlinear_response(model, eps * direction, eps * u_dir, ts)
        errs.append(float(np.max(np.abs(x_nl - x_lin))))
        size = size or float(np.max(np.abs(x_lin)))
    return errs[0], errs[1], size


def test_linear_and_nonlinear_agree_near_upright() -> None:
    # A tilt of 0.01 rad and small voltages, 0.3 s (the unstable mode grows ~7.7x).
    # The model is odd in (theta, v_m, omega) and the yaw terms enter multiplied by
    # sin(theta), so the linearisation error is cubic: 8x smaller for half the
    # perturbation. Its size is set by theta^3/6 against theta, i.e. theta_max^2/6 =
    # (0.04)^2/6 ~ 3e-4 relative at the end of the run: that is the bound.
    e1, e2, size = _linearisation_errors(linearize(preset()).A)
    assert e1 / size < 3e-4
    assert 7.0 < e1 / e2 < 9.0


def test_linear_check_fails_with_the_gravity_sign_flipped() -> None:
    A = linearize(preset()).A.copy()
    A[6, 4] = -A[6, 4]  # d(domega/dt)/dtheta: gravity would stabilise instead
    e1, e2, size = _linearisation_errors(A)
    assert e1 / size > 0.1  # first-order disagreement...
    assert e1 / e2 < 2.5  # ...which halves with the perturbation instead of dividing by 8


# --- Mirror symmetry -----------------------------------------------------------------------

# Mirror through the vertical plane of the robot's heading: y_m, psi, xi (and Q_psi)
# change sign, the right and left wheels swap (V_RD <-> V_RG, i_RD <-> i_RG).
S = np.diag([1.0, -1, -1, 1, 1, 1, 1, -1])
S_W = np.diag([1.0, 1, -1])
SWAP = np.array([[0.0, 1], [1, 0]])


def _random_points(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    x = rng.uniform(-1, 1, (n, 8)) * [1, 1, np.pi, 10, 1.2, 1, 3, 3]
    u = rng.uniform(-6, 6, (n, 2))
    w = rng.uniform(-0.05, 0.05, (n, 3))
    return x, u, w


def _mirror_error(f: Callable[..., np.ndarray]) -> float:
    rng = np.random.default_rng(RNG_SEED)
    x, u, w = _random_points(rng, 50)
    lhs = f(x @ S, u @ SWAP, w @ S_W)
    rhs = f(x, u, w) @ S
    return float(np.max(np.abs(lhs - rhs)) / np.max(np.abs(rhs)))


def test_mirror_symmetry() -> None:
    model = GeerosModel(preset(), backend="numpy")
    # Exact up to rounding (the same operations on mirrored values).
    assert _mirror_error(lambda x, u, w: model.f(0.0, x, u, w)) < 1e-13


def test_mirror_symmetry_inductance_variant() -> None:
    model = GeerosModel(preset(), variant="inductance", backend="numpy")
    rng = np.random.default_rng(RNG_SEED)
    x8, u, w = _random_points(rng, 50)
    x = np.concatenate([x8, rng.uniform(-2, 2, (50, 2))], axis=1)
    S10 = np.zeros((10, 10))
    S10[:8, :8] = S
    S10[8:, 8:] = SWAP
    lhs = model.f(0.0, x @ S10, u @ SWAP, w @ S_W)
    rhs = model.f(0.0, x, u, w) @ S10
    assert np.max(np.abs(lhs - rhs)) / np.max(np.abs(rhs)) < 1e-13


def test_mirror_check_fails_on_a_miswired_motor() -> None:
    # A copy of the rhs with the sign of V_RG flipped (left motor wired backwards, i.e. a
    # sign error in eq. 41 or 42): the symmetry breaks at first order.
    model = GeerosModel(preset(), backend="numpy")
    flip = np.array([1.0, -1.0])
    assert _mirror_error(lambda x, u, w: model.f(0.0, x, u * flip, w)) > 1e-2


def test_mirror_check_fails_if_yaw_rate_is_not_mirrored() -> None:
    model = GeerosModel(preset(), backend="numpy")
    rng = np.random.default_rng(RNG_SEED)
    x, u, w = _random_points(rng, 50)
    S_wrong = np.diag([1.0, -1, -1, 1, 1, 1, 1, 1])  # xi kept: wrong
    err = model.f(0.0, x @ S_wrong, u @ SWAP, w @ S_W) - model.f(0.0, x, u, w) @ S_wrong
    assert np.max(np.abs(err)) > 1e-2


# --- Equilibrium ---------------------------------------------------------------------------


def test_upright_at_rest_is_an_equilibrium() -> None:
    # Any position and heading, body upright, at rest, zero input: dx/dt = 0 exactly
    # (every term carries sin(theta) = 0, a velocity or an input).
    rng = np.random.default_rng(RNG_SEED)
    x = np.zeros((20, 8))
    x[:, :4] = rng.uniform(-5, 5, (20, 4))
    for variant, n_x in (("rigid", 8), ("inductance", 10)):
        model = GeerosModel(preset(), variant=variant, backend="numpy")  # type: ignore[arg-type]
        xx = np.zeros((20, n_x))
        xx[:, :8] = x
        assert np.all(model.f(0.0, xx, np.zeros(2)) == 0.0)
    # Hanging down is one too (sin(pi) = 1.2e-16: zero to rounding).
    down = np.zeros(8)
    down[4] = np.pi
    assert np.max(np.abs(GeerosModel(preset()).f(0.0, down, np.zeros(2)))) < 1e-12


def test_a_forward_tilt_falls_forward() -> None:
    # At rest, tilted forward by 0.05 rad: gravity accelerates the tilt forward. With g
    # flipped (a sign error in eq. 21) the same check fails.
    x = np.zeros(8)
    x[4] = 0.05
    p = preset().as_array()
    assert GeerosModel(p).f(0.0, x, np.zeros(2))[6] > 0
    p_bad = p.copy()
    p_bad[12] = -p[12]
    assert GeerosModel(p_bad).f(0.0, x, np.zeros(2))[6] < 0


@pytest.mark.parametrize("v", [0.3, -0.8])
def test_steady_rolling_is_a_relative_equilibrium(v: float) -> None:
    # With f_w = 0 (eq. 56), rolling upright at constant speed needs only the motor torque
    # that balances its friction d: n K_t i = d v/R with i = (V - n K_b v/R)/R_m (eqs.
    # 26, 29). Then the accelerations vanish; with the back-EMF sign flipped they do not.
    p = preset().with_overrides({"K_t": 0.012, "K_b": 0.009})
    x = np.zeros(8)
    x[5] = v
    V = p.R_m * p.d * v / (p.n * p.K_t * p.R) + p.n * p.K_b * v / p.R
    model = GeerosModel(p)
    acc = model.f(0.0, x, np.array([V, V]))[5:]
    # Zero to rounding, relative to what the same voltage does from rest.
    scale = np.max(np.abs(model.f(0.0, np.zeros(8), np.array([V, V]))[5:]))
    assert np.max(np.abs(acc)) < 1e-12 * scale
    V_wrong = p.R_m * p.d * v / (p.n * p.K_t * p.R) - p.n * p.K_b * v / p.R
    assert abs(model.f(0.0, x, np.array([V_wrong, V_wrong]))[5]) > 0.1 * scale
