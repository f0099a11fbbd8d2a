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
``8 bytes x samples x robots x (recorded signals + noise channels)`` plus the disturbance
tables. It is the one place that counts what the engine records: change it with the
engine (``tests/test_fuzz_inputs.py`` ties it to the arrays of a real run).

>>> from geeros.sim.engine import SimConfig
>>> round(memory_estimate(SimConfig(duration=10.0, n=100)) / 2**20, 1)  # MiB
22.2
"""

from __future__ import annotations

import math
from typing import Any

from geeros.errors import GeerosInputError
from geeros.i18n import tr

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
#: Standard normals drawn per robot and tick (accelerometer, gyro, lateness).
NOISE_CHANNELS = 3


def recorded_signals(config: Any) -> int:
    """How many float64 signals the engine records per robot and sample: the plant's
    states (8, or 10 with the inductance variant) and the loop's signals
    (:data:`geeros.sim.fast.SIGNALS`, the same names the Python engine records)."""
    from geeros.sim.fast import SIGNALS

    n_x = 10 if config.variant == "inductance" else 8
    return n_x + len(SIGNALS)


def memory_estimate(config: Any, n: int | None = None) -> int:
    """Bytes the engine allocates for ``config`` (``n``: batch size override).

    ``8 x K x (N x (recorded_signals + NOISE_CHANNELS) + pushes + 2)`` with
    ``K = duration / control_dt + 1`` samples and ``N`` robots: the recorded signals, the
    noise drawn up front, each push's coverage per period and the two set-point tables.
    """
    robots = int(n) if n is not None else config.robot_count()
    samples = round(config.duration / config.control_dt) + 1
    per_sample = robots * (recorded_signals(config) + NOISE_CHANNELS) + len(config.pushes) + 2
    return 8 * samples * per_sample


def check_memory(config: Any, n: int | None = None) -> int:
    """Refuse ``config`` when :func:`memory_estimate` exceeds ``config.max_memory``.

    Returns the estimate, bytes.

    Raises
    ------
    GeerosInputError
        Naming the estimate, its factors and how to lift the limit.
    """
    need = memory_estimate(config, n)
    cap = config.max_memory
    if cap is not None and need > cap:
        robots = int(n) if n is not None else config.robot_count()
        samples = round(config.duration / config.control_dt) + 1
        mib, cap_mib = need / 2**20, cap / 2**20
        raise GeerosInputError(
            tr(f"this run needs about {mib:,.0f} MiB ({robots} robots x {samples} samples x "
               f"{recorded_signals(config)} signals), over the limit of {cap_mib:,.0f} MiB: "
               "shorten it, run fewer robots at once (a study runs them in chunks), or lift "
               "the limit with --max-memory MB, [limits] max_memory_mb in the scenario, or "
               "SimConfig(max_memory=bytes)",
               f"cette simulation demande environ {mib:,.0f} Mio ({robots} robots x {samples} "
               f"échantillons x {recorded_signals(config)} signaux), au-delà de la limite de "
               f"{cap_mib:,.0f} Mio : raccourcissez-la, simulez moins de robots à la fois (une "
               "étude les groupe par paquets), ou relevez la limite avec --max-memory Mo, "
               "[limits] max_memory_mb dans le scénario, ou SimConfig(max_memory=octets)")
        )  # fmt: skip
    return need


def check_run(config: Any, n: int | None = None) -> int:
    """What :func:`geeros.sim.engine.simulate` checks before a whole run: the duration
    (at most :data:`MAX_DURATION_S`; a step-wise ``Simulation``, the twin's, has no end)
    and the memory (:func:`check_memory`). Returns the memory estimate, bytes."""
    if config.duration > MAX_DURATION_S:
        raise GeerosInputError(
            tr(f"duration = {config.duration:g} s: a run lasts at most {MAX_DURATION_S:g} s "
               "(split a longer one)",
               f"duration = {config.duration:g} s : une simulation dure au plus "
               f"{MAX_DURATION_S:g} s (découpez-en une plus longue)")
        )  # fmt: skip
    return check_memory(config, n)


def check_counts(config: Any) -> None:
    """Refuse more pushes or payloads than :data:`MAX_DISTURBANCES`, and more physics steps
    per period than :data:`MAX_SUBSTEPS` (the step itself is checked by ``SimConfig``)."""
    for key, items in (("pushes", config.pushes), ("payloads", config.payloads)):
        if len(items) > MAX_DISTURBANCES:
            raise GeerosInputError(
                tr(f"{key}: {len(items)} given, at most {MAX_DISTURBANCES} per run",
                   f"{key} : {len(items)} donnés, au plus {MAX_DISTURBANCES} par simulation")
            )  # fmt: skip
    nsub = config.control_dt / config.physics_dt
    if math.isfinite(nsub) and nsub > MAX_SUBSTEPS * (1 + 1e-9):
        raise GeerosInputError(
            tr(f"physics_dt = {config.physics_dt:g} s gives {nsub:.0f} physics steps per control "
               f"period, at most {MAX_SUBSTEPS}",
               f"physics_dt = {config.physics_dt:g} s donne {nsub:.0f} pas physiques par période "
               f"de commande, au plus {MAX_SUBSTEPS}")
        )  # fmt: skip
