"""Compile and load the generated C kernels (``_kernels.c``) with ctypes.

Why C: one closed-loop run steps the plant 40 000 times (RK4 at 1 kHz for 10 s); through
NumPy each derivative costs tens of microseconds of per-call overhead, while the same
generated expressions in C cost well under a microsecond (``benchmarks/`` measures it).
The C source is generated from the same SymPy expressions as the NumPy kernels and
``tests/test_kernels.py`` checks both against each other at random states.

The shared library is built on first use with the system C compiler (``$CC`` or ``cc``)
into ``$GEEROS_CACHE_DIR`` (default ``~/.cache/geeros``), named by the hash of the source,
so a regenerated kernel is rebuilt. ``-ffp-contract=off`` keeps IEEE semantics (no fused
multiply-add) so results do not depend on the machine's FMA support.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import warnings
from collections.abc import Sequence
from functools import cache
from pathlib import Path

import numpy as np

from geeros.fileio import atomic_write

SOURCE = Path(__file__).with_name("_kernels.c")
CFLAGS = ("-O2", "-std=c99", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")


def cache_dir() -> Path:
    """Where compiled kernels are kept."""
    env = os.environ.get("GEEROS_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "geeros"


def _build(sources: Sequence[Path], target: Path, flags: Sequence[str] = ()) -> None:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise OSError("no C compiler found (set $CC)")

    def compile_to(tmp: Path) -> None:
        subprocess.run(
            [cc, *CFLAGS, *flags, "-o", str(tmp), *map(str, sources), "-lm"],
            check=True,
            capture_output=True,
            text=True,
        )

    try:
        # Concurrent builders never see a partial file.
        atomic_write(target, compile_to, parents=True)
    except subprocess.CalledProcessError as exc:
        raise OSError(f"C compiler failed: {exc.stderr.strip()[:500]}") from None


_dptr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_RK4_ARGTYPES = [
    ctypes.c_int64,
    ctypes.c_int64,
    ctypes.c_double,
    _dptr,
    _dptr,
    ctypes.c_int64,
    _dptr,
    ctypes.c_int64,
    _dptr,
    ctypes.c_int64,
]


def build(sources: Sequence[Path], stem: str, headers: Sequence[Path] = (),
          flags: Sequence[str] = ()) -> ctypes.CDLL:  # fmt: skip
    """Compile C ``sources`` into one shared library (cached by their hash) and load it.

    ``headers`` are the files the sources include: they count in the hash. ``flags`` are
    added to :data:`CFLAGS` (which keep ``-ffp-contract=off -fno-fast-math``, the IEEE
    arithmetic as written, whatever the optimisation).

    Used for the kernels alone and, by :mod:`geeros.sim.fast`, for the kernels linked with
    the closed-loop port ``sim/_fastloop.c``.

    Raises
    ------
    OSError
        No compiler, a compiler error, or a library that cannot be loaded.
    """
    text = b"".join(Path(s).read_bytes() for s in (*sources, *headers))
    digest = hashlib.sha256(text + " ".join((*CFLAGS, *flags)).encode()).hexdigest()[:16]
    target = cache_dir() / f"{stem}-{digest}.so"
    if not target.exists():
        _build(sources, target, flags)
    return ctypes.CDLL(str(target))


@cache
def load() -> ctypes.CDLL | None:
    """The compiled kernel library, or ``None`` (with a warning) if it cannot be built."""
    try:
        lib = build((SOURCE,), "geeros-kernels")
    except OSError as exc:
        from geeros.i18n import _t

        warnings.warn(
            _t("C kernels unavailable, using NumPy (slower): {exc}", exc=exc), stacklevel=2
        )
        return None
    models = [
        f"{prefix}{variant}" for prefix in ("", "seed_") for variant in ("rigid", "inductance")
    ]
    for model in models:
        fn = getattr(lib, f"geeros_{model}_rk4")
        fn.argtypes = _RK4_ARGTYPES
        fn.restype = None
        fn = getattr(lib, f"geeros_{model}_rhs")
        fn.argtypes = [_dptr, _dptr, _dptr, _dptr, _dptr]
        fn.restype = None
        fn = getattr(lib, f"geeros_{model}_tick")
        fn.argtypes = [ctypes.c_int64, _dptr, _dptr, _dptr, _dptr, _dptr, _dptr, _dptr]
        fn.restype = None
    return lib


def available() -> bool:
    """Whether the C kernels could be built and loaded."""
    return load() is not None
