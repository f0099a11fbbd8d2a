"""Benchmark: the plant kernels' RK4 in C, one robot at a time against blocks of robots.

Issue 11's budget needs the exact physics near the hardware's limit. This measures, in one
run and single-threaded, robot-steps per second of RK4 at 1 ms (inputs held) for both
models (the exact one, ``rigid``, and the seed's, ``seed_rigid``):

* ``scalar``: ``geeros_KERNEL_rk4``, robots one after the other (the per-robot path);
* ``block``: ``geeros_KERNEL_rk4_block``, ``GEEROS_BLOCK`` robots side by side
  (structure of arrays), when the kernel file has it.

The kernels are compiled as :mod:`geeros.sim.fast` compiles the closed loop
(``FAST_FLAGS`` on top of :data:`geeros.model.ckernels.CFLAGS`). ``--source`` times another
kernel file the same way; ``--reference`` times an older kernel file's scalar path in
the same run (e.g. ``git show cb7ab7d:src/geeros/model/_kernels.c > /tmp/old.c``, the
kernels before hoisting). Ratios are printed against the reference's scalar path (else
this source's): the machine is shared, absolute figures are noisy, ratios less so.

Run: ``python benchmarks/bench_kernels.py [--robots 512] [--steps 1000] [--repeat 5]
[--reference OLD_KERNELS.c]``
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


Case = tuple[str, str, Callable[[], object], int]  # kernel, path, timed call, robot-steps


def best_rates(cases: list[Case], repeat: int) -> list[tuple[str, str, float]]:
    """Robot-steps/s of each case, the best of ``repeat`` rounds over all cases in turn.

    Round robin rather than case after case: a burst of load on the shared machine then
    slows every case, not one, and the ratios hold.
    """
    best = [math.inf] * len(cases)
    for _ in range(repeat):
        for i, (_, _, fn, _) in enumerate(cases):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return [(k, path, n / b) for (k, path, _, n), b in zip(cases, best, strict=True)]


def _lanes(source: Path) -> int:
    for line in source.read_text().splitlines():
        if line.startswith("#define GEEROS_BLOCK "):
            return int(line.split()[2])
    return 0


def _cases(lib: ctypes.CDLL, kernel: str, nx: int, lanes: int, robots: int,
           steps: int) -> list[Case]:  # fmt: skip
    """One kernel's scalar and (if ``lanes``) block RK4 calls."""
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

    out: list[Case] = [(kernel, "scalar", scalar, robots * steps)]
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

    out.append((kernel, "block", block, nb * lanes * steps))
    return out


def cases(source: Path, robots: int, steps: int) -> list[Case]:
    """Every kernel and path the source has."""
    lib = ckernels.build((source,), "geeros-bench-kernels", flags=fast.FAST_FLAGS)
    lanes = _lanes(source)
    out = []
    for kernel in ("rigid", "seed_rigid"):
        out += _cases(lib, kernel, 8, lanes, robots, steps)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print robot-steps/s per kernel and path, and each ratio to the baseline."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=512)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--source", type=Path, default=ckernels.SOURCE)
    ap.add_argument("--reference", type=Path, default=None)
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    todo = []
    if a.reference is not None:
        ref = cases(a.reference, a.robots, a.steps)
        todo += [(k, "ref-" + path, fn, n) for k, path, fn, n in ref if path == "scalar"]
    todo += cases(a.source, a.robots, a.steps)
    rows = best_rates(todo, a.repeat)
    base_path = "ref-scalar" if a.reference is not None else "scalar"
    base = {k: v for k, path, v in rows if path == base_path}
    print(f"RK4 at 1 ms, single thread, {a.robots} robots x {a.steps} steps ({a.source.name})")
    for kernel, path, v in sorted(rows, key=lambda r: r[0]):
        ratio = v / base[kernel]
        print(f"{kernel:12s} {path:10s} {v / 1e6:8.2f} M robot-steps/s  x{ratio:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
