"""The block kernels (``GEEROS_BLOCK`` robots side by side) and the kernels' own sincos.

Contract (docs/architecture.md, geeros.codegen): every lane of ``geeros_KERNEL_rhs_block``,
``geeros_KERNEL_rk4_block`` and ``geeros_imu_block`` gives bit for bit what the scalar
function gives for that robot alone, whatever the other lanes hold. The library is built
as the compiled loop builds it (``geeros.sim.fast.FAST_FLAGS``: -O3, vectorised lane loops)
and its scalar functions are also compared with the ``-O2`` library the Python engine uses.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from geeros.model import _kernels, ckernels
from geeros.sim import fast
from tests.test_kernels import MODELS, _key, random_params, random_point

_dptr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
NX = {"rigid": 8, "inductance": 10}
RNG_SEED = 20261215


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    lib.geeros_sincos_array.argtypes = [ctypes.c_int64, _dptr, _dptr, _dptr]
    lib.geeros_sincos_array.restype = None
    for eq, var in MODELS:
        k = _key(eq, var)
        for fn, args in (
            ("coef", [_dptr, _dptr]),
            ("rhs", [_dptr] * 5),
            ("rhs_block", [_dptr] * 5),
            ("rk4", ckernels._RK4_ARGTYPES),
            ("rk4_block", [ctypes.c_int64, ctypes.c_double, _dptr, _dptr, _dptr, _dptr]),
        ):
            f = getattr(lib, f"geeros_{k}_{fn}")
            f.argtypes = args
            f.restype = None
    for fn in ("imu", "imu_block"):
        getattr(lib, f"geeros_{fn}").argtypes = [_dptr] * 5
        getattr(lib, f"geeros_{fn}").restype = None
    return lib


@pytest.fixture(scope="module")
def flib() -> ctypes.CDLL:
    """The kernels compiled as the fast loop compiles them."""
    return _declare(
        ckernels.build((ckernels.SOURCE,), "geeros-kernels-fast", flags=fast.FAST_FLAGS)
    )


@pytest.fixture(scope="module")
def slib() -> ctypes.CDLL:
    """The kernels as the Python engine loads them (CFLAGS alone)."""
    lib = ckernels.load()
    assert lib is not None
    return _declare(lib)


def _lanes(lib: ctypes.CDLL) -> int:
    return int(ctypes.c_int.in_dll(lib, "geeros_block_lanes").value)


def sincos(lib: ctypes.CDLL, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.ascontiguousarray(x, dtype=np.float64)
    s, c = np.empty_like(x), np.empty_like(x)
    lib.geeros_sincos_array(x.size, x, s, c)
    return s, c


def ulps(ours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Error in units of the last place of the reference."""
    return np.abs(ours - ref) / np.spacing(np.abs(ref))


@pytest.mark.parametrize("limit", [1.0, 1e2, 1e5, 1.6e6])
def test_sincos_within_one_ulp_of_numpy(flib, limit: float) -> None:  # type: ignore[no-untyped-def]
    # 10^6 random arguments per range up to the claimed 2^20 pi/2 (geeros_sincos's comment).
    x = np.random.default_rng(RNG_SEED).uniform(-limit, limit, 1_000_000)
    s, c = sincos(flib, x)
    us, uc = ulps(s, np.sin(x)), ulps(c, np.cos(x))
    assert us.max() <= 1.0 and uc.max() <= 1.0, (us.max(), uc.max())
    # Typically exact to numpy's rounding: over 90 % of the samples bit-identical.
    assert np.mean(s == np.sin(x)) > 0.9 and np.mean(c == np.cos(x)) > 0.9


def test_sincos_near_multiples_of_half_pi(flib) -> None:  # type: ignore[no-untyped-def]
    # The reduction's hard cases: the doubles nearest k pi/2 (|r| ~ ulp(x)) and their
    # neighbours, where a two-part pi/2 would lose the result's leading digits.
    x = np.arange(-640_000, 640_000) * (np.pi / 2)
    for xs in (x, np.nextafter(x, np.inf), np.nextafter(x, -np.inf)):
        s, c = sincos(flib, xs)
        assert ulps(s, np.sin(xs)).max() <= 1.0
        assert ulps(c, np.cos(xs)).max() <= 1.0


def test_sincos_special_values(flib) -> None:  # type: ignore[no-untyped-def]
    tiny = np.array([5e-324, -5e-324, 1e-300, -1e-300, 1e-160, 1e-10, -3e-8])
    s, c = sincos(flib, tiny)
    assert np.array_equal(s, np.sin(tiny)) and np.array_equal(c, np.cos(tiny))
    s, c = sincos(flib, np.array([0.0, -0.0]))
    assert list(s) == [0.0, 0.0] and list(np.signbit(s)) == [False, True]
    assert list(c) == [1.0, 1.0]
    s, c = sincos(flib, np.array([np.nan, np.inf, -np.inf]))
    assert np.isnan(s).all() and np.isnan(c).all()


def test_sincos_beyond_its_range_degrades_gently(flib) -> None:  # type: ignore[no-untyped-def]
    # Past 2^20 pi/2 the first part of n pi/2 rounds: absolute error ~ |x| 2^-53, as
    # documented (an angle that large is itself known to about that).
    rng = np.random.default_rng(RNG_SEED + 1)
    for limit in (1e7, 1e8):
        x = rng.uniform(-limit, limit, 200_000)
        s, c = sincos(flib, x)
        err = max(np.abs(s - np.sin(x)).max(), np.abs(c - np.cos(x)).max())
        assert err <= 2 * limit * 2.0**-53, (limit, err)


def test_scalar_kernels_agree_with_the_engine_build(flib, slib) -> None:  # type: ignore[no-untyped-def]
    # The same source under -O2 (the engine) and -O3 -march=native (the fast loop): the
    # IEEE operations as written (-ffp-contract=off), so the same bits.
    rng = np.random.default_rng(RNG_SEED + 2)
    x = rng.uniform(-4e4, 4e4, 10_000)
    assert all(np.array_equal(a, b) for a, b in zip(sincos(flib, x), sincos(slib, x), strict=True))
    for eq, var in MODELS:
        k, n_x = _key(eq, var), NX[var]
        for _ in range(20):
            p = random_params(rng).as_array()
            xs, u, w = random_point(rng, n_x)
            a, b = np.zeros(n_x), np.zeros(n_x)
            getattr(flib, f"geeros_{k}_rhs")(xs, u, w, p, a)
            getattr(slib, f"geeros_{k}_rhs")(xs, u, w, p, b)
            assert np.array_equal(a, b)


def _block(rows: list[np.ndarray]) -> np.ndarray:
    """Robots' vectors (one per lane) as a block: element i of lane j at [i * B + j]."""
    return np.ascontiguousarray(np.array(rows).T)


def _robots(rng: np.random.Generator, n_x: int, lanes: int) -> tuple[list[np.ndarray], ...]:
    # Five different robots, the remaining lanes padded with copies of the first ones (as a
    # partial block is), every lane at its own state.
    base = [(random_params(rng).as_array(), *random_point(rng, n_x)) for _ in range(5)]
    picks = [base[j % len(base)] for j in range(lanes)]
    ps = [q[0] for q in picks]
    xs = [q[1].copy() for q in picks]
    xs[5:] = [x + rng.uniform(-1e-3, 1e-3, n_x) for x in xs[5:]]
    return ps, xs, [q[2] for q in picks], [q[3] for q in picks]


@pytest.mark.parametrize(("equations", "variant"), MODELS)
def test_rhs_block_is_the_scalar_rhs_bit_for_bit(flib, equations: str, variant: str) -> None:  # type: ignore[no-untyped-def]
    k, n_x = _key(equations, variant), NX[variant]
    lanes = _lanes(flib)
    ncoef = ctypes.c_int.in_dll(flib, f"geeros_{k}_ncoef").value
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(20):
        ps, xs, us, ws = _robots(rng, n_x, lanes)
        coefs = [np.zeros(ncoef) for _ in range(lanes)]
        for p, c in zip(ps, coefs, strict=True):
            getattr(flib, f"geeros_{k}_coef")(p, c)
        out = np.zeros((n_x, lanes))
        getattr(flib, f"geeros_{k}_rhs_block")(
            _block(xs), _block(us), _block(ws), _block(coefs), out
        )
        for j in range(lanes):
            ref = np.zeros(n_x)
            getattr(flib, f"geeros_{k}_rhs")(xs[j], us[j], ws[j], ps[j], ref)
            assert np.array_equal(out[:, j], ref), (k, j)
            # ... and the hoisted polynomials are the derivation (NumPy prints it as it is).
            num = getattr(_kernels, f"{k}_rhs")(xs[j], us[j], ws[j], ps[j])
            scale = max(1.0, float(np.max(np.abs(num))))
            assert np.max(np.abs(ref - num)) <= 1e-12 * scale


@pytest.mark.parametrize(("equations", "variant"), MODELS)
def test_rk4_block_is_the_scalar_rk4_bit_for_bit(flib, equations: str, variant: str) -> None:  # type: ignore[no-untyped-def]
    k, n_x = _key(equations, variant), NX[variant]
    lanes = _lanes(flib)
    ncoef = ctypes.c_int.in_dll(flib, f"geeros_{k}_ncoef").value
    rng = np.random.default_rng(RNG_SEED + 4)
    ps, xs, us, ws = _robots(rng, n_x, lanes)
    for x in xs:
        x[4] *= 0.3  # moderate tilts: 1000 steps of 1 ms stay far from a fall's singularity
        x[5:8] *= 0.3
    coefs = [np.zeros(ncoef) for _ in range(lanes)]
    for p, c in zip(ps, coefs, strict=True):
        getattr(flib, f"geeros_{k}_coef")(p, c)
    xb = _block(xs)
    getattr(flib, f"geeros_{k}_rk4_block")(1000, 1e-3, xb, _block(us), _block(ws), _block(coefs))
    for j in range(lanes):
        ref = xs[j].copy()
        getattr(flib, f"geeros_{k}_rk4")(1, 1000, 1e-3, ref, us[j], 2, ws[j], 3, ps[j], 19)
        assert np.all(np.isfinite(ref)) and np.max(np.abs(ref - xs[j])) > 1e-3  # it moved
        assert np.array_equal(xb[:, j], ref), (k, j)


def test_imu_block_is_the_scalar_imu_bit_for_bit(flib) -> None:  # type: ignore[no-untyped-def]
    lanes = _lanes(flib)
    rng = np.random.default_rng(RNG_SEED + 5)
    ps, xs, _, _ = _robots(rng, 8, lanes)
    dxs = [rng.uniform(-5, 5, 8) for _ in range(lanes)]
    xs[0][4] = 3e4  # a large angle goes through the same reduction in both
    g = np.array([p[12] for p in ps])
    height = rng.uniform(0.0, 0.3, lanes)
    out = np.zeros((5, lanes))
    flib.geeros_imu_block(_block(xs), _block(dxs), g, height, out)
    for j in range(lanes):
        ref = np.zeros(5)
        flib.geeros_imu(xs[j], dxs[j], ps[j], height[j : j + 1].copy(), ref)
        assert np.array_equal(out[:, j], ref)
        num = _kernels.imu(xs[j], dxs[j], ps[j], height[j : j + 1])
        assert np.max(np.abs(ref - num)) <= 1e-12 * max(1.0, float(np.max(np.abs(num))))
