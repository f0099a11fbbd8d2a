"""One chunk of a study: robots' configurations in, one row of metrics per robot out.

:func:`_run_batch` is the only place a study touches the engine: one batch of
:func:`geeros.sim.engine.simulate` (the compiled loop), which gives each robot the same
result as a run on its own (``tests/test_study.py`` checks it bit for bit). A chunk's
batches come from :func:`chunk_batches`, built from the input columns: robots whose
structural inputs are equal share one, differing in per-robot quantities (parameters,
initial state, gain multipliers and gains, the first push's force, the first payload's
mass), each with its own ``robot_ids`` (its noise stream). They equal what
:func:`run_configs` makes of one-robot :class:`~geeros.sim.engine.SimConfig` objects
(:func:`robot_config`, merged), the definition, and the fallback used to find the robot
when the engine refuses a batch.
Signals: none unless the study asks (``[record]``, :class:`~geeros.study.spec.RecordSpec`):
the batch's :class:`~geeros.sim.result.Record` then keeps the chosen signals of the chosen
robots only, every ``every``-th tick; the others' metrics are streamed by the engine as it
runs, so a chunk's memory grows with its robots (and its recorded robots x time), not with
all its robots x time. :func:`run_chunk_recorded` returns those signals as a long table
(:data:`SIGNAL_KEYS` then the signals), the layout of :meth:`SimResult.to_parquet`.

Metrics per robot: those of :meth:`geeros.sim.result.SimResult.metrics`, plus the final
position ``final_x_m``, ``final_y_m`` (m), and ``status`` (``ok``, ``fell``, ``diverged``,
or ``invalid`` when the engine refuses the robot's inputs, e.g. a drawn mass below zero).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any

import numpy as np

from geeros.errors import GeerosInputError, ParameterError
from geeros.sim.scenario import _INITIAL_KEYS, _STATE_INDEX
from geeros.study.spec import RecordSpec, StudySpec, apply_inputs

#: Metric columns of a study's rows, in order (booleans as such, the rest float64).
METRICS = ("max_tilt_deg", "settling_time_s", "speed_rms_error", "yaw_rate_rms_error",
           "peak_voltage", "saturation_time_s", "fell", "fall_time_s", "final_x_m",
           "final_y_m")  # fmt: skip
STATUSES = ("ok", "fell", "diverged", "invalid")
#: The first columns of a recorded signals table (then one column per signal).
SIGNAL_KEYS = ("robot", "t")


def metric_rows(result: Any) -> list[dict[str, Any]]:
    """The study's metric row of each robot of a :class:`SimResult` (with ``status``)."""
    rows = result.metrics()
    for i, row in enumerate(rows):
        row["status"] = str(result.status[i])
    return rows


def _invalid_row() -> dict[str, Any]:
    row: dict[str, Any] = {k: float("nan") for k in METRICS}
    row["fell"] = False
    row["status"] = "invalid"
    return row


def base_config(spec: StudySpec) -> Any:
    """The base scenario's configuration, with a designed controller fixed once.

    An ``lqr`` or ``place`` controller is designed on the base robot's parameters (the
    nominal design a user would download), not on whichever robot comes first in a batch.
    """
    c = spec.base.config
    if isinstance(c.controller, str) and c.controller != "stock":
        from geeros.control.controllers import make_controller

        ctrl = make_controller(c.controller, c.params, control_dt=c.control_dt,
                               **c.controller_options)  # fmt: skip
        c = c.with_overrides(controller=ctrl, controller_options={})
    return c


def robot_config(spec: StudySpec, base: Any, inputs: Mapping[str, float], robot: int) -> Any:
    """Robot ``robot``'s configuration (``base`` from :func:`base_config`)."""
    return apply_inputs(base, {k: inputs[k] for k in spec.input_columns}, robot)


def _batch_key(c: Any) -> str:
    """What must be equal for configurations to share one batch (per-robot fields blanked)."""
    # The fields as a plain mapping (not a SimConfig: the placeholders would not validate).
    blank = {f.name: getattr(c, f.name) for f in fields(c)}
    blank.update(
        params=None, x0=None, n=None, robot_ids=None, multipliers={},
        controller_options={k: v for k, v in c.controller_options.items() if k != "gains"},
        pushes=tuple(_blank(q, "force_N") for q in c.pushes),
        payloads=tuple(_blank(q, "mass_kg") for q in c.payloads),
    )  # fmt: skip
    gains = sorted(c.controller_options.get("gains", {}))
    return repr((blank, sorted(c.multipliers), gains, id(c.controller)))


def _blank(item: Any, name: str) -> Any:
    return (type(item).__name__, tuple((k, v) for k, v in vars(item).items() if k != name))


def _merge(configs: Sequence[Any]) -> Any:
    """One batch configuration from one-robot configurations of the same key."""
    from geeros.sim.disturbances import Payload, Push
    from geeros.sim.result import Record

    first = configs[0]
    n = len(configs)

    def stack(get: Any) -> np.ndarray:
        return np.array([float(get(c)) for c in configs])

    changes: dict[str, Any] = {
        "n": n,
        "record": Record(signals=()),
        "params": [c.params for c in configs],
        "x0": np.vstack([np.asarray(c.x0, float).reshape(1, -1) for c in configs]),
        "robot_ids": np.concatenate([np.asarray(c.robot_ids, int) for c in configs]),
    }
    if first.multipliers:
        changes["multipliers"] = {k: stack(lambda c, k=k: c.multipliers[k])
                                  for k in first.multipliers}  # fmt: skip
    gains = first.controller_options.get("gains")
    if gains:
        changes["controller_options"] = {
            **first.controller_options,
            "gains": {k: stack(lambda c, k=k: c.controller_options["gains"][k]) for k in gains},
        }
    if first.pushes:
        changes["pushes"] = tuple(
            Push(q.t, stack(lambda c, j=j: c.pushes[j].force_N), q.duration_s, q.height_m,
                 q.direction, q.lateral_offset_m)
            for j, q in enumerate(first.pushes)
        )  # fmt: skip
    if first.payloads:
        changes["payloads"] = tuple(
            Payload(q.t, stack(lambda c, j=j: c.payloads[j].mass_kg), q.height_m, q.offset_m)
            for j, q in enumerate(first.payloads)
        )  # fmt: skip
    return first.with_overrides(**changes)


def run_configs(configs: Sequence[Any | None], record: RecordSpec | None = None,
                wanted: Sequence[bool] | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """Run one-robot configurations; one metric row each, in the same order.

    ``None`` stands for a robot whose inputs were refused (its row has status
    ``invalid``). Each configuration must carry ``robot_ids`` (its noise stream).
    With ``record``, the row of each robot whose ``wanted`` is true also holds
    ``"signals"`` (:func:`_run_batch`).
    """
    rows: list[dict[str, Any] | None] = [None] * len(configs)
    groups: dict[str, list[int]] = {}
    for i, c in enumerate(configs):
        if c is None:
            rows[i] = _invalid_row()
        else:
            groups.setdefault(_batch_key(c), []).append(i)
    for members in groups.values():
        batch = [configs[i] for i in members]
        sub = None if wanted is None else [wanted[i] for i in members]
        try:
            got = _run_batch(_merge(batch), record, sub)
        except GeerosInputError:
            # One robot's values refused by the engine: run them one by one to find it.
            if len(members) == 1:
                rows[members[0]] = _invalid_row()
                continue
            got = run_configs(batch, record, sub)
        for i, row in zip(members, got, strict=True):
            rows[i] = row
    return [r if r is not None else _invalid_row() for r in rows]


def _run_batch(config: Any, record: RecordSpec | None, wanted: Sequence[bool] | None
               ) -> list[dict[str, Any]]:  # fmt: skip
    """The metric rows of one engine batch; with ``record``, the robots whose ``wanted`` is
    true are recorded (the batch's :class:`~geeros.sim.result.Record`) and their rows hold
    ``"signals"``: ``{"t": times, name: values}`` (1-D, every ``record.every``-th tick),
    exactly the samples of the robot's run alone with the same ``Record``."""
    from geeros.sim.engine import simulate
    from geeros.sim.result import Record

    keep = [j for j, w in enumerate(wanted or ()) if w]
    if record is not None and keep:
        config = config.with_overrides(
            record=Record(signals=record.signals, robots=tuple(keep), every=record.every)
        )
    else:
        keep = []
    result = simulate(config)
    rows = metric_rows(result)
    for col, j in enumerate(result.recorded if keep else ()):
        rows[int(j)]["signals"] = {"t": result.t,
                                   **{k: v[:, col] for k, v in result.signals.items()}}  # fmt: skip
    return rows


#: Inputs a batch of the engine can hold per robot (parameters, initial state, multipliers,
#: stock gains, the first push's force, the first payload's mass); any other input (a push's
#: time or duration, a payload's height...) changes the batch's structure.
_PER_ROBOT_GROUPS = ("params", "initial", "program", "gains")
_PER_ROBOT_NAMES = ("push.force_N", "payload.mass_kg")


def _per_robot(name: str) -> bool:
    return name.split(".", 1)[0] in _PER_ROBOT_GROUPS or name in _PER_ROBOT_NAMES


def chunk_batches(spec: StudySpec, base: Any, robots: np.ndarray,
                  inputs: Mapping[str, np.ndarray]) -> tuple[list[tuple[Any, np.ndarray]],
                                                             np.ndarray]:  # fmt: skip
    """The engine batches of a chunk, built column-wise: ``([(config, members)], invalid)``.

    The same configurations as :func:`_merge` of each robot's :func:`robot_config` (robots
    whose structural inputs are equal share a batch), built from the input columns without
    one ``SimConfig`` per robot: at a million robots that per-robot construction and
    validation cost more than the run itself (about 0.5 ms a robot against 0.1-0.2 ms of
    simulation). ``members`` are positions in ``robots``; ``invalid`` flags the robots whose
    inputs are refused (not finite, not upright, a parameter out of its range), as
    :func:`robot_config` would refuse them. ``tests/test_study.py`` ties both builds.
    """
    from geeros.sim.disturbances import Payload, Push
    from geeros.sim.result import Record

    names = list(spec.input_columns)
    cols = {n: np.asarray(inputs[n], float).reshape(-1) for n in names}
    count = len(robots)
    invalid = np.zeros(count, bool)
    for n in names:
        invalid |= ~np.isfinite(cols[n])
    structural = [n for n in names if not _per_robot(n)]
    groups: dict[tuple[float, ...], list[int]] = {}
    for j in np.flatnonzero(~invalid).tolist():
        groups.setdefault(tuple(float(cols[n][j]) for n in structural), []).append(j)
    batches: list[tuple[Any, np.ndarray]] = []
    for key, members in groups.items():
        try:
            template = apply_inputs(base, dict(zip(structural, key, strict=True)),
                                    int(robots[members[0]]))  # fmt: skip
        except GeerosInputError:
            invalid[members] = True
            continue
        idx = np.array(members)
        x0 = np.tile(np.asarray(template.x0, float).reshape(1, -1), (idx.size, 1))
        params: Any = template.params
        per_params = [n for n in names if n.startswith("params.")]
        if per_params:
            plist = []
            for j in members:
                try:
                    plist.append(
                        template.params.with_overrides(
                            {n.split(".", 1)[1]: float(cols[n][j]) for n in per_params}
                        )
                    )
                except ParameterError:
                    plist.append(None)
                    invalid[j] = True
            params = plist
        for n in names:
            if n.startswith("initial."):
                state, scale = _INITIAL_KEYS[n.split(".", 1)[1]]
                x0[:, _STATE_INDEX[state]] = cols[n][idx] * scale
        invalid[idx[np.abs(x0[:, 4]) >= math.pi / 2]] = True
        keep = ~invalid[idx]
        if not keep.any():
            continue
        idx, x0 = idx[keep], x0[keep]
        if per_params:
            params = [q for q, k in zip(params, keep.tolist(), strict=True) if k]

        def column(name: str, constant: float, idx: np.ndarray = idx) -> np.ndarray:
            return cols[name][idx] if name in cols else np.full(idx.size, float(constant))

        changes: dict[str, Any] = {
            "n": int(idx.size), "record": Record(signals=()), "params": params, "x0": x0,
            "robot_ids": np.asarray(robots, np.int64)[idx],
        }  # fmt: skip

        def table(group: str, base: Mapping[str, float]) -> dict[str, np.ndarray]:
            # Keys as apply_inputs makes them: the base's, then each varied one (whose
            # column always exists: the base value is only for the others).
            keys = list(base) + [n.split(".", 1)[1] for n in names if n.startswith(group + ".")
                                 and n.split(".", 1)[1] not in base]  # fmt: skip
            return {k: column(f"{group}.{k}", base.get(k, math.nan)) for k in keys}

        mult = table("program", template.multipliers)
        if mult:
            changes["multipliers"] = mult
        gains = table("gains", template.controller_options.get("gains", {}))
        if gains:
            changes["controller_options"] = {**template.controller_options, "gains": gains}
        if template.pushes:
            changes["pushes"] = tuple(
                Push(q.t, column("push.force_N", q.force_N) if j == 0
                     else np.full(idx.size, float(q.force_N)),
                     q.duration_s, q.height_m, q.direction, q.lateral_offset_m)
                for j, q in enumerate(template.pushes)
            )  # fmt: skip
        if template.payloads:
            changes["payloads"] = tuple(
                Payload(q.t, column("payload.mass_kg", q.mass_kg) if j == 0
                        else np.full(idx.size, float(q.mass_kg)), q.height_m, q.offset_m)
                for j, q in enumerate(template.payloads)
            )  # fmt: skip
        batches.append((template.with_overrides(**changes), idx))
    return batches, invalid


def run_chunk(spec: StudySpec, robots: np.ndarray, inputs: Mapping[str, np.ndarray]
              ) -> dict[str, np.ndarray]:  # fmt: skip
    """Run robots ``robots`` (global numbers) with their ``inputs`` (arrays, same order).

    Returns the chunk's columns: ``robot``, the inputs, the metrics (:data:`METRICS`) and
    ``status``. Runs in a worker process (local scheduler) or a Dask worker. The batches
    come from :func:`chunk_batches`; a batch the engine refuses (one robot's value, e.g. a
    multiplier out of range) is run robot by robot through :func:`run_configs` to find it.
    """
    return run_chunk_recorded(spec, robots, inputs)[0]


def run_chunk_recorded(spec: StudySpec, robots: np.ndarray, inputs: Mapping[str, np.ndarray]
                       ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:  # fmt: skip
    """:func:`run_chunk`, and the signals of its robots that ``spec.record`` asks for.

    Returns
    -------
    cols : dict of str to ndarray
        As :func:`run_chunk`.
    signals : dict of str to ndarray or None
        ``None`` without ``[record]``; else a long table: ``robot`` (int64), ``t`` (s),
        then one float64 column per recorded signal, rows by robot then time (no row for
        a robot of the chunk that is not recorded, nor for an ``invalid`` one, which did
        not run).
    """
    base = base_config(spec)
    rec = spec.record
    wanted = None if rec is None else rec.mask(robots)
    batches, invalid = chunk_batches(spec, base, robots, inputs)
    rows: list[dict[str, Any] | None] = [None] * len(robots)
    for config, members in batches:
        sub = None if wanted is None else wanted[members].tolist()
        try:
            got = _run_batch(config, rec, sub)
        except GeerosInputError:
            configs: list[Any | None] = []
            for j in members.tolist():
                try:
                    configs.append(
                        robot_config(spec, base, {n: inputs[n][j] for n in inputs}, int(robots[j]))
                    )
                except GeerosInputError:
                    configs.append(None)
            got = run_configs(configs, rec, sub)
        for j, row in zip(members.tolist(), got, strict=True):
            rows[j] = row
    done = [r if r is not None and not invalid[j] else _invalid_row() for j, r in enumerate(rows)]
    cols: dict[str, np.ndarray] = {"robot": np.asarray(robots, np.int64)}
    for name, values in inputs.items():
        cols[name] = np.asarray(values, float)
    for m in METRICS:
        cols[m] = np.array([r[m] for r in done], bool if m == "fell" else float)
    cols["status"] = np.array([r["status"] for r in done], dtype=object)
    if rec is None:
        return cols, None
    traces = [(int(k), r["signals"]) for k, r in zip(robots, done, strict=True) if "signals" in r]
    sig: dict[str, np.ndarray] = {
        "robot": np.concatenate([np.full(len(s["t"]), k, np.int64) for k, s in traces]
                                or [np.zeros(0, np.int64)]),
    }  # fmt: skip
    for name in ("t", *rec.signals):
        sig[name] = np.concatenate([np.asarray(s[name], float) for _, s in traces]
                                   or [np.zeros(0)])  # fmt: skip
    return cols, sig
