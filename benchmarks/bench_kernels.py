"""Benchmark: the plant kernels' RK4 in C, one robot at a time against blocks of robots.

Issue 11's budget needs the exact physics near the hardware's limit. This measures, in one
run and single-threaded, robot-steps per second of RK4 at 1 ms (inputs held) for both
models (the exact one, ``rigid``, and the seed's, ``seed_rigid``):

* ``scalar``: ``geeros_KERNEL_rk4``, robots one after the other (the per-robot path);
* ``block``: ``geeros_KERNEL_rk4_block``, ``GEEROS_BLOCK`` robots side by side
  (structure of arrays), when the kernel file has it.

The kernels are compiled as :mod:`geeros.sim.fast` compiles the closed loop
(``FAST_FLAGS`` on top of :data:`geeros.model.ckernels.CFLAGS`). ``--source`` times another
kernel file (e.g. an older ``_kernels.c``) the same way. Ratios are printed against the
scalar path of the same run: the machine is shared, absolute figures are noisy.

Run: ``python benchmarks/bench_kernels.py [--robots 512] [--steps 1000] [--repeat 5]``
"""

from __future__ import annotations

import argparse
import ctypes
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from geeros.model import ckernels
from geeros.params import preset
from geeros.sim import fast

_dptr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


def _best(fn: Callable[[], object], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _lanes(source: Path) -> int:
    for line in source.read_text().splitlines():
        if line.startswith("#define GEEROS_BLOCK "):
            return int(line.split()[2])
    return 0


def _rates(lib: ctypes.CDLL, kernel: str, nx: int, lanes: int, robots: int, steps: int,
           repeat: int) -> list[tuple[str, str, float]]:  # fmt: skip
    """One kernel's scalar and (if ``lanes``) block robot-steps/s."""
    rng = np.random.default_rng(0)
    p = preset("rigid").as_array()
    x0 = np.zeros((robots, nx))
    x0[:, 4] = rng.uniform(-0.2, 0.2, robots)
    x0[:, 5:8] = rng.uniform(-0.5, 0.5, (robots, 3))
    u = rng.uniform(-1, 1, (robots, 2))
    w = np.zeros((robots, 3))
    ps = np.tile(p, (robots, 1))
    rk4 = getattr(lib, f"geeros_{kernel}_rk4")
    rk4.argtypes = ckernels._RK4_ARGTYPES
    rk4.restype = None
    x = x0.copy()

    def scalar() -> None:
        rk4(robots, steps, 1e-3, x, u, 2, w, 3, ps, len(p))

    out = [(kernel, "scalar", robots * steps / _best(scalar, repeat))]
    if not lanes:
        return out
    ncoef = ctypes.c_int.in_dll(lib, f"geeros_{kernel}_ncoef").value
    coef_fn = getattr(lib, f"geeros_{kernel}_coef")
    coef_fn.argtypes = [_dptr, _dptr]
    coef_fn.restype = None
    blk = getattr(lib, f"geeros_{kernel}_rk4_block")
    blk.argtypes = [ctypes.c_int64, ctypes.c_double, _dptr, _dptr, _dptr, _dptr]
    blk.restype = None
    nb = robots // lanes
    coefs = np.empty((robots, ncoef))
    for r in range(robots):
        coef_fn(ps[r], coefs[r])
    # Block b as (components, lanes), C order: element i of lane j at [i * lanes + j].
    blocks = [
        [np.ascontiguousarray(a[b * lanes : (b + 1) * lanes].T) for a in (x0, u, w, coefs)]
        for b in range(nb)
    ]

    def block() -> None:
        for xb, ub, wb, cb in blocks:
            blk(steps, 1e-3, xb, ub, wb, cb)

    out.append((kernel, "block", nb * lanes * steps / _best(block, repeat)))
    return out


def run(source: Path, robots: int, steps: int, repeat: int) -> list[tuple[str, str, float]]:
    """(kernel, path, robot-steps/s) for every kernel and path the source has."""
    lib = ckernels.build((source,), "geeros-bench-kernels", flags=fast.FAST_FLAGS)
    lanes = _lanes(source)
    out = []
    for kernel in ("rigid", "seed_rigid"):
        out += _rates(lib, kernel, 8, lanes, robots, steps, repeat)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print robot-steps/s per kernel and path, and each ratio to the scalar path."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=512)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--source", type=Path, default=ckernels.SOURCE)
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    rows = run(a.source, a.robots, a.steps, a.repeat)
    base = {k: v for k, path, v in rows if path == "scalar"}
    print(f"RK4 at 1 ms, single thread, {a.robots} robots x {a.steps} steps ({a.source.name})")
    for kernel, path, v in rows:
        print(f"{kernel:12s} {path:7s} {v / 1e6:8.2f} M robot-steps/s  x{v / base[kernel]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
