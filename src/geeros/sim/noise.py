"""The noise streams: Philox4x64-10, one counter-based stream per robot, in C.

Every random number of a run comes from here, for the compiled engine
(``sim/_fastloop.c`` includes ``sim/_philox.h``) and for the Python step code, its test
oracle, which calls the same C functions (``sim/_philox.c``) through ctypes, so both draw
the same bits. Robot ``i`` of seed ``s`` has the key ``(s, i)``; block ``j`` of its stream
is ``philox((j, domain, 0, 0), key)``, four 64-bit words:

* domain 1, block 0: the robot's four constants (accelerometer offset, gyro bias, the
  IMU's register phase, the A-Star's clock phase), standard normals;
* domain 0, block ``k``: tick ``k``, two standard normals (accelerometer, gyro) and the
  jitter's uniform on ``[0, 1)``.

A robot's numbers are thus a pure function of ``(seed, robot id, tick)``: they do not
depend on the batch size, the chunking of a study, the number of threads or the
scheduler. ``tests/test_noise.py`` checks the C generator against NumPy's own
``numpy.random.Philox`` (an independent implementation; NumPy's stream starts at the
counter plus one) for the same key and counter.

Normal transform (Box-Muller): from two words ``w0, w1``,
``u1 = ((w0 >> 11) + 1) 2^-53`` in ``(0, 1]``, ``u2 = (w1 >> 11) 2^-53`` in ``[0, 1)``,
``r = sqrt(-2 log u1)``, ``z0 = r cos(2 pi u2)``, ``z1 = r sin(2 pi u2)``; the uniform of a
word ``w`` is ``(w >> 11) 2^-53``. Without a C compiler the same formulas run in NumPy
(:func:`numpy_ticks`; equal to the C numbers within a few ulps of libm's ``log``, ``cos``,
``sin``).

>>> z = ticks(seed=0, ids=[0, 1], k0=0, count=2)
>>> z.shape, bool(((z[..., 2] >= 0) & (z[..., 2] < 1)).all())
((2, 2, 3), True)
"""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from geeros.model import ckernels

SOURCE = Path(__file__).with_name("_philox.c")
HEADER = Path(__file__).with_name("_philox.h")
#: Seeds and robot ids are 64-bit words of the key.
KEY_LIMIT = 2**64
_U64 = np.ctypeslib.ndpointer(dtype=np.uint64, flags="C_CONTIGUOUS")
_F64 = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_TWO_PI = 6.283185307179586
_2P_53 = 1.0 / 9007199254740992.0


@cache
def _library() -> Any:
    """The generator compiled (``_philox.c``), or ``None`` without a C compiler."""
    try:
        lib = ckernels.build((SOURCE,), "geeros-philox", (HEADER,))
    except OSError:
        return None
    lib.geeros_philox_blocks.argtypes = [_U64, _U64, ctypes.c_int64, _U64]
    lib.geeros_philox_blocks.restype = None
    lib.geeros_noise_ticks.argtypes = [ctypes.c_uint64, _U64, ctypes.c_int64, ctypes.c_int64,
                                       ctypes.c_int64, _F64]  # fmt: skip
    lib.geeros_noise_ticks.restype = None
    lib.geeros_noise_constants_of.argtypes = [ctypes.c_uint64, _U64, ctypes.c_int64, _F64]
    lib.geeros_noise_constants_of.restype = None
    return lib


def _ids(ids: Any) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(ids, dtype=np.uint64).reshape(-1))


def philox_blocks(counter: Any, key: Any, blocks: int) -> np.ndarray:
    """Raw words of the C generator: block ``j`` is ``philox(counter + j, key)``.

    Parameters
    ----------
    counter : array of 4 uint64
        The first block's counter (``counter[0]`` is incremented per block).
    key : array of 2 uint64
        The key.
    blocks : int
        How many blocks.

    Returns
    -------
    ndarray of uint64, shape (blocks, 4)
    """
    lib = _library()
    if lib is None:
        raise OSError("no C compiler: the C generator is unavailable")
    out = np.empty((blocks, 4), np.uint64)
    lib.geeros_philox_blocks(_ids(counter), _ids(key), int(blocks), out)
    return out


def ticks(seed: int, ids: Any, k0: int, count: int) -> np.ndarray:
    """Ticks ``k0 .. k0 + count - 1`` of the robots ``ids``: ``(N, count, 3)``.

    Channels: accelerometer and gyro standard normals, the jitter's uniform on ``[0, 1)``.

    Parameters
    ----------
    seed : int
        The run's seed (``0 <= seed < 2**64``).
    ids : array of int
        The robots' ids (their streams).
    k0, count : int
        First tick and number of ticks.
    """
    ids = _ids(ids)
    lib = _library()
    if lib is None:
        return numpy_ticks(seed, ids, k0, count)
    out = np.empty((ids.size, count, 3))
    lib.geeros_noise_ticks(int(seed), ids, ids.size, int(k0), int(count), out)
    return out


def constants(seed: int, ids: Any) -> np.ndarray:
    """The robots' four constant standard normals, ``(N, 4)``.

    Parameters
    ----------
    seed : int
        The run's seed.
    ids : array of int
        The robots' ids.
    """
    ids = _ids(ids)
    lib = _library()
    if lib is None:
        return numpy_constants(seed, ids)
    out = np.empty((ids.size, 4))
    lib.geeros_noise_constants_of(int(seed), ids, ids.size, out)
    return out


def _numpy_words(seed: int, robot: int, counter: int, blocks: int) -> np.ndarray:
    """``(blocks, 4)`` words from NumPy's Philox (its stream starts at ``counter + 1``)."""
    bits = np.random.Philox(counter=(counter - 1) % 2**256, key=int(seed) + (int(robot) << 64))
    return bits.random_raw(4 * blocks).astype(np.uint64).reshape(blocks, 4)


def box_muller(w0: np.ndarray, w1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The module's normal transform of two arrays of words, in NumPy.

    Parameters
    ----------
    w0, w1 : ndarray of uint64
        The words (``u1`` from ``w0``, ``u2`` from ``w1``).
    """
    u1 = ((w0 >> np.uint64(11)) + np.uint64(1)).astype(float) * _2P_53
    u2 = (w1 >> np.uint64(11)).astype(float) * _2P_53
    r = np.sqrt(-2.0 * np.log(u1))
    a = _TWO_PI * u2
    return r * np.cos(a), r * np.sin(a)


def numpy_ticks(seed: int, ids: Any, k0: int, count: int) -> np.ndarray:
    """:func:`ticks` computed with ``numpy.random.Philox`` (no C compiler).

    Parameters
    ----------
    seed, ids, k0, count
        As for :func:`ticks`.
    """
    ids = _ids(ids)
    out = np.empty((ids.size, count, 3))
    for i, robot in enumerate(ids):
        w = _numpy_words(seed, int(robot), int(k0), count)
        out[i, :, 0], out[i, :, 1] = box_muller(w[:, 0], w[:, 1])
        out[i, :, 2] = (w[:, 2] >> np.uint64(11)).astype(float) * _2P_53
    return out


def numpy_constants(seed: int, ids: Any) -> np.ndarray:
    """:func:`constants` computed with ``numpy.random.Philox`` (no C compiler).

    Parameters
    ----------
    seed, ids
        As for :func:`constants`.
    """
    ids = _ids(ids)
    out = np.empty((ids.size, 4))
    for i, robot in enumerate(ids):
        w = _numpy_words(seed, int(robot), 1 << 64, 1)[0]
        z = box_muller(w[[0, 2]], w[[1, 3]])
        out[i] = [z[0][0], z[1][0], z[0][1], z[1][1]]
    return out
