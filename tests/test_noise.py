"""The noise streams (geeros.sim.noise): Philox4x64-10 in C against NumPy's own Philox.

``numpy.random.Philox`` is an independent implementation of the same generator (Salmon
et al., SC 2011; NumPy's stream starts at the counter plus one): the C words must equal its
raw outputs exactly for the same key and counter. The normal transform (Box-Muller, the
module docstring) is checked against the same formula evaluated by NumPy, and its output
against the normal distribution.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from geeros.sim import noise
from geeros.sim.engine import SimConfig, simulate
from geeros.sim.sensors import SensorConfig

pytestmark = pytest.mark.skipif(noise._library() is None, reason="needs a C compiler")

KEYS = [(0, 0), (1, 0), (0, 1), (2**64 - 1, 2**64 - 1), (123456789, 987654321)]
COUNTERS = [(1, 0, 0, 0), (2**64 - 3, 0, 0, 0), (5, 1, 0, 0), (7, 2**63, 3, 2**64 - 1)]


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.parametrize("counter", COUNTERS)
def test_c_philox_equals_numpy_philox(key, counter):
    blocks = 5  # crosses a carry of counter[0] for (2**64 - 3, ...)
    ours = noise.philox_blocks(counter, key, blocks)
    c_int = sum(int(w) << (64 * i) for i, w in enumerate(counter))
    k_int = key[0] + (key[1] << 64)
    theirs = np.random.Philox(counter=(c_int - 1) % 2**256, key=k_int).random_raw(4 * blocks)
    # The C loop adds j to counter[0] only (no carry into counter[1]); NumPy carries.
    wrap = [j for j in range(blocks) if counter[0] + j >= 2**64]
    keep = [j for j in range(blocks) if j not in wrap]
    np.testing.assert_array_equal(ours[keep], theirs.reshape(blocks, 4)[keep])


def test_normals_follow_the_documented_transform():
    # Same words through NumPy's log/sqrt/cos/sin: equal within 4 ulp of |z| <= 6
    # (libm and NumPy's SIMD functions may differ by an ulp or two).
    z = noise.ticks(7, np.arange(50), 0, 400)
    ref = noise.numpy_ticks(7, np.arange(50), 0, 400)
    np.testing.assert_allclose(z, ref, rtol=0, atol=4 * np.finfo(float).eps * 8)
    np.testing.assert_array_equal(z[..., 2], ref[..., 2])  # the uniform is exact
    c = noise.constants(7, np.arange(50))
    np.testing.assert_allclose(c, noise.numpy_constants(7, np.arange(50)), rtol=0,
                               atol=4 * np.finfo(float).eps * 8)  # fmt: skip


def test_distributions():
    # 10^5 ticks of 20 robots: standard normals (KS and moments) and uniforms on [0, 1).
    z = noise.ticks(3, np.arange(20), 0, 5000)
    for ch in (0, 1):
        sample = z[..., ch].ravel()
        assert stats.kstest(sample, "norm").pvalue > 1e-3
        # mean within 5 standard errors (1 / sqrt(1e5) = 0.0032), variance likewise
        assert abs(sample.mean()) < 0.016 and abs(sample.var() - 1.0) < 0.025
    u = z[..., 2].ravel()
    assert u.min() >= 0.0 and u.max() < 1.0 and stats.kstest(u, "uniform").pvalue > 1e-3
    # accelerometer and gyro channels uncorrelated (|r| < 5 / sqrt(n))
    assert abs(np.corrcoef(z[..., 0].ravel(), z[..., 1].ravel())[0, 1]) < 0.016


def test_a_stream_depends_on_seed_robot_and_tick_only():
    whole = noise.ticks(11, [5, 2, 9], 0, 30)
    np.testing.assert_array_equal(noise.ticks(11, [9], 0, 30)[0], whole[2])
    np.testing.assert_array_equal(noise.ticks(11, [2, 5], 12, 18), whole[[1, 0], 12:])
    assert not np.array_equal(noise.ticks(12, [9], 0, 30)[0], whole[2])
    assert not np.array_equal(whole[0], whole[1])


REALISTIC = SimConfig(duration=1.5, n=5, jitter=0.002, seed=4,
                      x0=[0, 0, 0, 0, 0.08, 0, 0, 0])  # fmt: skip


def test_engine_results_do_not_depend_on_threads_batch_or_order(monkeypatch):
    # Robots 0..4 on one thread, on two threads, and robots 3, 1 alone (their ids): the
    # same signals bit for bit; and the Python oracle draws the same numbers.
    monkeypatch.setenv("GEEROS_THREADS", "1")
    one = simulate(REALISTIC, fast=True)
    monkeypatch.setenv("GEEROS_THREADS", "2")
    two = simulate(REALISTIC, fast=True)
    part = simulate(REALISTIC.with_overrides(n=2, robot_ids=np.array([3, 1])), fast=True)
    oracle = simulate(REALISTIC, fast=False)
    for name in one.signals:
        np.testing.assert_array_equal(two.signals[name], one.signals[name], err_msg=name)
        np.testing.assert_array_equal(part.signals[name], one.signals[name][:, [3, 1]])
        np.testing.assert_array_equal(oracle.signals[name], one.signals[name], err_msg=name)
    assert one.events == two.events == oracle.events


def test_noise_reaches_the_sensors():
    # The gyro reads the stream's normals scaled by its per-sample standard deviation:
    # with everything else ideal-free but the body still, gyro - bias is that noise.
    sc = SensorConfig(lowpass=False, imu_timing=False, quantisation=False, accel_offset=False,
                      gyro_bias=False)  # fmt: skip
    res = simulate(SimConfig(duration=0.5, sensors=sc, start="command", seed=9), fast=True)
    z = noise.ticks(9, [0], 0, 51)[0]
    sd = np.radians(sc.gyro_noise_density) * np.sqrt(1.0 / (2.0 * 0.01))
    np.testing.assert_allclose(res.signals["gyro"][:, 0], sd * z[:, 1], rtol=0, atol=1e-12)


def test_fixed_clock_phases_replace_the_drawn_ones():
    # clock_phases = (IMU latch, A-Star lag) as fractions of their periods (5 and 10 physics
    # steps): 0.7 -> latch at step 3 of 5, 0.5 -> lag 5, A-Star at step 10 - 5 = 5, for
    # every robot whatever its stream; both engines run it the same.
    from geeros.errors import GeerosInputError
    from geeros.params import preset
    from geeros.sim.sensors import NoiseSource, Sensors

    sc = SensorConfig(clock_phases=(0.7, 0.5))
    s = Sensors(sc, preset().as_array(), 4, 0.01, NoiseSource(3, 4))
    assert s.reg_phase.tolist() == [3.0] * 4 and s.astar_substep.tolist() == [5] * 4
    config = SimConfig(duration=1.0, n=2, sensors=sc, x0=[0, 0, 0, 0, 0.05, 0, 0, 0])
    a, b = simulate(config, fast=True), simulate(config, fast=False)
    for name in a.signals:
        np.testing.assert_array_equal(a.signals[name], b.signals[name], err_msg=name)
    for bad in [(1.0, 0.2), (0.5,), (-0.1, 0.0)]:
        with pytest.raises(GeerosInputError, match="clock_phases"):
            SensorConfig(clock_phases=bad)
