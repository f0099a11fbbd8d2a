"""Limits on the work of one run, checked before it starts (``docs/scenarios.md``, "Limits").

A run's cost grows with what a user can type: the duration, the physics step, the number
of pushes, the number of robots. Each has a stated limit here, checked by
:class:`geeros.sim.engine.SimConfig` and :func:`geeros.sim.engine.simulate`
(:func:`check_run`) before any array is allocated, so a typo (``--duration 1e9``,
``physics_dt = 1e-9``) is a clear error instead of a machine brought down:

========================== ============ =====================================================
limit                      value        lifted by
========================== ============ =====================================================
duration of a whole run    3,600 s      (fixed; split a longer run)
physics step               >= 1e-5 s    (fixed: 100 kHz, 100x the robot's IMU filter rate)
physics steps per period   <= 10,000    (fixed)
pushes, payloads           <= 1,000     (fixed, each)
sensor speed window        <= 1,000     periods (fixed: 10 s at 10 ms)
memory estimate            2 GiB        ``SimConfig.max_memory``, ``[limits] max_memory_mb``,
                                        ``geeros simulate --max-memory MB``
========================== ============ =====================================================

The memory estimate (:func:`memory_estimate`) is what the engine allocates for the run:
``8 bytes x samples x recorded robots x recorded signals`` (``SimConfig.record``) plus
the noise buffer, the disturbance tables and each robot's own cost. It is the one place
that counts what the engine records: change it with the engine
(``tests/test_fuzz_inputs.py`` ties it to the arrays of a real run).

>>> from geeros.sim.engine import SimConfig
>>> round(memory_estimate(SimConfig(duration=10.0, n=100)) / 2**20, 1)  # MiB
20.1
"""

from __future__ import annotations

import math
from typing import Any

from geeros.errors import GeerosInputError
from geeros.i18n import _t

#: Longest simulated time of one run, s (scenario files, ``--duration``, ``SimConfig``).
MAX_DURATION_S = 3600.0
#: Shortest physics (RK4) step, s.
MIN_PHYSICS_DT_S = 1e-5
#: Most physics steps in one control period.
MAX_SUBSTEPS = 10_000
#: Most pushes (and, separately, payloads) in one run.
MAX_DISTURBANCES = 1000
#: Longest sliding speed window of the sensors, control periods.
MAX_SPEED_WINDOW = 1000
#: Default ceiling of :func:`memory_estimate`, bytes (2 GiB).
DEFAULT_MAX_MEMORY = 2 * 1024**3
#: Noise numbers per robot and tick (accelerometer, gyro, lateness) and the Python engine's
#: buffer of them, ticks (``geeros.sim.sensors``).
NOISE_CHANNELS = 3
NOISE_BLOCK = 1024
#: What a robot costs apart from its recorded signals, bytes: its streamed metrics, room for
#: its events, ids and gains in C, and its metric row and parameter objects in Python
#: (about 1 KB, measured with ``tracemalloc``).
PER_ROBOT_BYTES = 2048


def recorded_signals(config: Any, compiled: bool = True) -> int:
    """How many float64 signals the engine records per recorded robot and sample: those of
    the plant's states (8, or 10 with the inductance variant) and the loop's signals
    (:data:`geeros.sim.fast.SIGNALS`, the same names the Python engine records) that
    ``config.record`` keeps (the Python engine, ``compiled=False``, holds all of them until
    the end)."""
    from geeros.sim.fast import SIGNALS
    from geeros.sim.result import SIGNAL_UNITS

    n_x = 10 if config.variant == "inductance" else 8
    available = [*list(SIGNAL_UNITS)[:n_x], *SIGNALS]
    return len(config.record.names(available)) if compiled else len(available)


def recorded_shape(config: Any, n: int | None = None, compiled: bool = True) -> tuple[int, int]:
    """``(robots, samples)`` of the recorded arrays: the robots ``config.record`` keeps and
    every ``record.every``-th of the ``duration / control_dt + 1`` ticks (the Python engine,
    ``compiled=False``: every robot and tick)."""
    robots = int(n) if n is not None else config.robot_count()
    samples = round(config.duration / config.control_dt) + 1
    if not compiled:
        return robots, samples
    rec = config.record
    kept = robots if rec.robots is None else len(rec.robots)
    return kept, (samples - 1) // rec.every + 1


def _compiled(config: Any, compiled: bool | None) -> bool:
    if compiled is not None:
        return compiled
    from geeros.sim import fast

    return config.fast is not False and bool(fast.supports(config))


def memory_estimate(config: Any, n: int | None = None, compiled: bool | None = None) -> int:
    """Bytes the engine allocates for ``config`` (``n``: batch size override; ``compiled``:
    which engine runs it, by default the one :func:`geeros.sim.engine.simulate` picks).

    ``8 x (R x S x recorded_signals + K x (pushes + 2)) + N x PER_ROBOT_BYTES`` with
    ``K = duration / control_dt + 1`` ticks, ``N`` robots, ``R`` of them recorded over
    ``S`` kept samples (:func:`recorded_shape`): the recorded signals, each push's coverage
    per period, the two set-point tables, and each robot's metrics, events and parameter
    stages; the Python engine adds its noise buffer, ``8 x N x min(K, NOISE_BLOCK) x
    NOISE_CHANNELS`` (the compiled engine draws the noise in C as it goes).
    """
    use_c = _compiled(config, compiled)
    robots = int(n) if n is not None else config.robot_count()
    ticks = round(config.duration / config.control_dt) + 1
    kept, samples = recorded_shape(config, robots, use_c)
    signals = kept * samples * recorded_signals(config, use_c)
    noise = 0 if use_c else robots * min(ticks, NOISE_BLOCK) * NOISE_CHANNELS
    tables = noise + ticks * (len(config.pushes) + 2)
    per_robot = PER_ROBOT_BYTES + 8 * 19 * (len(config.payloads) + 1)
    return 8 * (signals + tables) + robots * per_robot


def check_memory(config: Any, n: int | None = None, compiled: bool | None = None) -> int:
    """Refuse ``config`` when :func:`memory_estimate` exceeds ``config.max_memory``.

    Returns the estimate, bytes.

    Raises
    ------
    GeerosInputError
        Naming the estimate, its factors and how to lift the limit.
    """
    use_c = _compiled(config, compiled)
    need = memory_estimate(config, n, use_c)
    cap = config.max_memory
    if cap is not None and need > cap:
        robots, samples = recorded_shape(config, n, use_c)
        mib, cap_mib = need / 2**20, cap / 2**20
        raise GeerosInputError(
            _t(
                "this run needs about {mib:,.0f} MiB ({robots} robots x {samples} samples x "
                "{config} signals), over the limit of {cap_mib:,.0f} MiB: shorten it, run fewer "
                "robots at once (a study runs them in chunks), or lift the limit with "
                "--max-memory MB, [limits] max_memory_mb in the scenario, or "
                "SimConfig(max_memory=bytes)",
                mib=mib,
                robots=robots,
                samples=samples,
                config=recorded_signals(config, use_c),
                cap_mib=cap_mib
            )
        )  # fmt: skip
    return need


def check_run(config: Any, n: int | None = None, compiled: bool | None = None) -> int:
    """What :func:`geeros.sim.engine.simulate` checks before a whole run: the duration
    (at most :data:`MAX_DURATION_S`; a step-wise ``Simulation``, the twin's, has no end)
    and the memory (:func:`check_memory`). Returns the memory estimate, bytes."""
    if config.duration > MAX_DURATION_S:
        raise GeerosInputError(
            _t(
                "duration = {duration:g} s: a run lasts at most {MAX_DURATION_S:g} s (split a "
                "longer one)",
                duration=config.duration,
                MAX_DURATION_S=MAX_DURATION_S
            )
        )  # fmt: skip
    return check_memory(config, n, compiled)


def check_counts(config: Any) -> None:
    """Refuse more pushes or payloads than :data:`MAX_DISTURBANCES`, and more physics steps
    per period than :data:`MAX_SUBSTEPS` (the step itself is checked by ``SimConfig``)."""
    for key, items in (("pushes", config.pushes), ("payloads", config.payloads)):
        if len(items) > MAX_DISTURBANCES:
            raise GeerosInputError(
                _t(
                    "{key}: {n_items} given, at most {MAX_DISTURBANCES} per run",
                    key=key,
                    n_items=len(items),
                    MAX_DISTURBANCES=MAX_DISTURBANCES
                )
            )  # fmt: skip
    nsub = config.control_dt / config.physics_dt
    if math.isfinite(nsub) and nsub > MAX_SUBSTEPS * (1 + 1e-9):
        raise GeerosInputError(
            _t(
                "physics_dt = {physics_dt:g} s gives {nsub:.0f} physics steps per control "
                "period, at most {MAX_SUBSTEPS}",
                physics_dt=config.physics_dt,
                nsub=nsub,
                MAX_SUBSTEPS=MAX_SUBSTEPS
            )
        )  # fmt: skip
