"""Running a study: chunks on a scheduler, completed chunks kept, resumable, outputs at the end.

Layout of a study directory::

    DIR/study.toml, DIR/base.toml      the study and its base scenario, as run
    DIR/manifest.json                  the study's digest, its rounds, the completed parts
    DIR/parts/part-<first>-<last>.parquet   one per completed chunk (written atomically)
    DIR/signals/part-<first>-<last>.parquet  its recorded signals ([record]; before the part)
    DIR/robots.parquet                 every robot, one row each (at the end)
    DIR/signals.parquet                the recorded signals, by robot ([record]; at the end)
    DIR/summary.json                   counts and metric statistics (at the end)
    DIR/report/                        report.html, report.fr.html, figures (at the end)

A chunk's part is written atomically, then the manifest (atomically too): a run stopped at
any instant (Ctrl-C, ``kill -9``) leaves whole parts, and the same command again runs only
the robots no listed part holds (a part written but not yet listed is run and written
again, identically). Ctrl-C asks the run to stop after the chunks already running.

Memory: the main process holds the inputs of the robots (a few floats each) and, while a
chunk runs, its worker holds that chunk's recorded signals (``[record]``: only the chosen
robots and signals, decimated); its metric rows and those signals come back and are
written at once. :func:`check_record_memory` refuses, before anything is written, a record
whose one chunk would exceed the memory limit.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geeros.fileio import atomic_write, check_output_path, write_text_atomic
from geeros.i18n import _t
from geeros.study.chunk import METRICS, run_chunk_recorded
from geeros.study.plan import n_rounds, round_inputs
from geeros.study.signals import part_name as signals_part_name
from geeros.study.signals import write_part as write_signals_part
from geeros.study.spec import StudyError, StudySpec

MANIFEST_FORMAT = "geeros-study/1"
#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0


class StudyInterrupted(Exception):
    """The run stopped on request (Ctrl-C) after its running chunks; resumable."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"stopped after {done} of {total} robots")
        self.done, self.total = done, total


@dataclass
class StudyOutcome:
    """What :func:`run_study` produced."""

    out_dir: Path
    robots: Path
    summary: Path
    report: Path | None
    counts: dict[str, int]
    resumed_from: int


# -- schedulers ------------------------------------------------------------------------------
def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # One process per core already: the engine's batch driver runs one thread in each.
    os.environ.setdefault("GEEROS_THREADS", "1")


class _Serial:
    """Chunks one after the other in this process (one worker)."""

    workers = 1

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        f: Future[Any] = Future()
        try:
            f.set_result(fn(*args))
        except BaseException as exc:
            f.set_exception(exc)
        return f

    def wait_first(self, futures: list[Any]) -> list[Any]:
        return [f for f in futures if f.done()]

    def close(self) -> None:
        pass


class _Local:
    """Processes on this machine (``concurrent.futures``), SIGINT ignored in the workers."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self.pool.submit(fn, *args)

    def wait_first(self, futures: list[Any]) -> list[Any]:
        done, _ = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
        return list(done)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class _Dask:
    """A Dask distributed scheduler (``dask.distributed``, imported only here)."""

    def __init__(self, address: str, timeout: float) -> None:
        try:
            from distributed import Client
        except ImportError as exc:
            raise StudyError(_t(
                "--scheduler {address}: dask.distributed is not installed ({exc})",
                address=address,
                exc=exc
            )) from None  # fmt: skip
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise StudyError(
                _t(
                    "--scheduler {address!r}: the scheduler cannot be reached within {timeout:g} "
                    "s ({exc_type}: {exc})",
                    address=address,
                    timeout=timeout,
                    exc_type=type(exc).__name__,
                    exc=exc,
                )
            ) from None
        info = self.client.scheduler_info()
        self.workers = max(sum(w.get("nthreads", 1) for w in info["workers"].values()), 1)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self.client.submit(fn, *args, pure=False)

    def wait_first(self, futures: list[Any]) -> list[Any]:
        done = [f for f in futures if f.done()]
        if not done:
            time.sleep(0.02)  # polled: the client is not made the process's default
        return done

    def close(self) -> None:
        self.client.close()


def make_scheduler(scheduler: str, workers: int | None, timeout: float = CONNECT_TIMEOUT_S) -> Any:
    """``"local"`` (processes on every core, or ``workers``) or a Dask scheduler address."""
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise StudyError(_t("--workers {workers!r} must be a positive integer", workers=workers))
    if scheduler == "local":
        n = workers or os.cpu_count() or 1
        return _Serial() if n == 1 else _Local(n)
    if not isinstance(scheduler, str) or not scheduler:
        raise StudyError(
            _t("--scheduler {scheduler!r}: use 'local' or a Dask address", scheduler=scheduler)
        )
    return _Dask(scheduler, timeout)


# -- the directory ---------------------------------------------------------------------------
def check_study_dir(out_dir: Path, spec: StudySpec) -> dict[str, Any] | None:
    """The manifest of a previous run of this study in ``out_dir`` (to resume), else None.

    Raises
    ------
    StudyError
        ``out_dir`` is a file, or a non-empty directory that holds something else (another
        study, or files that are not a study's).
    """
    check_output_path(out_dir, _t("output path"))
    if not out_dir.exists():
        return None
    if not out_dir.is_dir():
        raise StudyError(
            _t("output path {out_dir!r} exists and is not a directory", out_dir=str(out_dir))
        )
    if not any(out_dir.iterdir()):
        return None
    try:
        manifest = json.loads((out_dir / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        manifest = None
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        raise StudyError(_t(
            "output directory {out_dir!r} is not empty and holds no study; choose another one",
            out_dir=str(out_dir)
        ))  # fmt: skip
    if manifest.get("digest") != spec.digest:
        raise StudyError(
            _t(
                "output directory {out_dir!r} holds another study ({manifest!r}, or this one "
                "changed); choose another one",
                out_dir=str(out_dir),
                manifest=manifest.get("name"),
            )
        )
    return manifest


def _write_manifest(out_dir: Path, manifest: dict[str, Any]) -> None:
    write_text_atomic(out_dir / "manifest.json", json.dumps(manifest, indent=1) + "\n")


def check_record_memory(spec: StudySpec, chunk: int) -> None:
    """Refuse a ``[record]`` whose chunk of ``chunk`` robots would need more memory than the
    base scenario allows (:func:`geeros.sim.limits.check_memory`, the engine's estimate of
    the batch with its recorded robots), before anything is written.

    Raises
    ------
    StudyError
        Naming the estimate, and how to lower it (``--chunk``, fewer robots or signals, a
        larger ``every``) or lift the limit.
    """
    rec = spec.record
    if rec is None:
        return
    from geeros.errors import GeerosInputError
    from geeros.sim import limits
    from geeros.sim.result import Record

    kept = min(chunk, rec.count(spec.max_robots))
    config = spec.base.config.with_overrides(
        record=Record(signals=rec.signals, robots=tuple(range(kept)), every=rec.every)
    )
    try:
        limits.check_memory(config, n=chunk)
    except GeerosInputError as exc:
        raise StudyError(_t(
            "{name}: [record] with chunks of {chunk} robots ({kept} recorded): {exc}",
            name=spec.name, chunk=chunk, kept=kept, exc=exc
        )) from None  # fmt: skip


def _part_name(start: int, stop: int) -> str:
    return f"parts/part-{start:09d}-{stop - 1:09d}.parquet"


def _write_part(out_dir: Path, name: str, cols: dict[str, np.ndarray]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: pa.array(v.tolist() if v.dtype == object else v)
                      for k, v in cols.items()})  # fmt: skip
    atomic_write(out_dir / name, lambda tmp: pq.write_table(table, tmp), parents=True)


def read_parts(out_dir: Path, parts: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """The columns of the listed parts, concatenated, sorted by robot."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not parts:
        return {}
    table = pa.concat_tables([pq.read_table(out_dir / p["file"]) for p in parts])
    cols = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    order = np.argsort(cols["robot"], kind="stable")
    return {k: v[order] for k, v in cols.items()}


def _chunks(robots: np.ndarray, size: int) -> Iterator[np.ndarray]:
    """Contiguous runs of ``robots`` (sorted), each cut to at most ``size``."""
    if robots.size == 0:
        return
    breaks = np.flatnonzero(np.diff(robots) != 1) + 1
    for run in np.split(robots, breaks):
        for j in range(0, run.size, size):
            yield run[j : j + size]


# -- the run ---------------------------------------------------------------------------------
def run_study(
    spec: StudySpec,
    out_dir: str | os.PathLike[str],
    scheduler: str = "local",
    chunk: int | None = None,
    workers: int | None = None,
    progress: bool = True,
    report: bool = True,
    connect_timeout: float = CONNECT_TIMEOUT_S,
) -> StudyOutcome:
    """Run (or resume) a study into ``out_dir``.

    Parameters
    ----------
    spec : StudySpec
        The validated study (:func:`geeros.study.spec.load_study`).
    out_dir : path-like
        The study directory: created, or a previous run of the same study to resume.
    scheduler : str
        ``"local"`` (processes on this machine) or a Dask distributed scheduler address.
    chunk : int, optional
        Robots per chunk (default: the study's ``chunk``). Results do not depend on it.
    workers : int, optional
        Local processes (default: every core; 1 runs in this process).
    progress : bool
        A progress bar with ETA on stderr (tqdm).
    report : bool
        Write the HTML report at the end.

    Raises
    ------
    StudyError
        Bad options, a directory that holds something else, an unreachable scheduler:
        raised before anything is written.
    StudyInterrupted
        Ctrl-C: the running chunks were completed and kept; run again to resume.
    """
    out = Path(out_dir)
    size = spec.chunk if chunk is None else chunk
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise StudyError(_t("--chunk {size!r} must be a positive integer", size=size))
    check_record_memory(spec, size)
    manifest = check_study_dir(out, spec)
    sched = make_scheduler(scheduler, workers, connect_timeout)  # may refuse: nothing written
    try:
        if manifest is None:
            manifest = {"format": MANIFEST_FORMAT, "name": spec.name, "digest": spec.digest,
                        "kind": spec.kind, "rounds": [], "parts": []}  # fmt: skip
            out.mkdir(parents=True, exist_ok=True)
            write_text_atomic(out / "study.toml", spec.text)
            write_text_atomic(out / "base.toml", spec.base_text)
            _write_manifest(out, manifest)
        resumed_from = sum(p["stop"] - p["start"] for p in manifest["parts"])
        _run_rounds(spec, out, manifest, sched, size, progress)
    finally:
        sched.close()
    return _finish(spec, out, manifest, report, resumed_from)


def _run_rounds(spec: StudySpec, out: Path, manifest: dict[str, Any], sched: Any, size: int,
                progress: bool) -> None:  # fmt: skip
    stop = threading.Event()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        offset = 0
        for r in range(n_rounds(spec)):
            # A region's refinement sees the rounds before this one only (not the parts of
            # this round a stopped run already completed): the same points on every resume.
            earlier = read_parts(out, [p for p in manifest["parts"] if p["round"] < r]) if r else {}
            if earlier:
                earlier["up"] = earlier["status"] == "ok"
            inputs = round_inputs(spec, r, earlier)
            count = len(next(iter(inputs.values()))) if inputs else spec.robots
            if r >= len(manifest["rounds"]):
                manifest["rounds"].append({"start": offset, "count": count})
                _write_manifest(out, manifest)
            robots = np.arange(offset, offset + count)
            done = np.zeros(count, bool)
            for p in manifest["parts"]:
                lo, hi = max(p["start"], offset), min(p["stop"], offset + count)
                if lo < hi:
                    done[lo - offset : hi - offset] = True
            _run_round(spec, out, manifest, sched, size, progress, stop, robots[~done],
                       inputs, offset, count, r)  # fmt: skip
            if stop.is_set():
                finished = sum(p["stop"] - p["start"] for p in manifest["parts"])
                raise StudyInterrupted(finished, offset + count)
            offset += count
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def _run_round(spec: StudySpec, out: Path, manifest: dict[str, Any], sched: Any, size: int,
               progress: bool, stop: threading.Event, todo: np.ndarray,
               inputs: dict[str, np.ndarray], offset: int, count: int, r: int) -> None:  # fmt: skip
    from tqdm import tqdm

    bar = tqdm(total=count, initial=count - todo.size, unit="robot", disable=not progress,
               desc=f"{spec.name} {r + 1}/{n_rounds(spec)}", file=sys.stderr, dynamic_ncols=True,
               smoothing=0.1)  # fmt: skip
    pending = _chunks(todo, size)
    running: dict[Any, np.ndarray] = {}
    window = 2 * sched.workers
    try:
        while True:
            while not stop.is_set() and len(running) < window:
                robots = next(pending, None)
                if robots is None:
                    break
                local = robots - offset
                args = {k: v[local] for k, v in inputs.items()}
                running[sched.submit(run_chunk_recorded, spec, robots, args)] = robots
            if not running:
                break
            for fut in sched.wait_first(list(running)):
                robots = running.pop(fut)
                cols, sig = fut.result()
                start, stop_ = int(robots[0]), int(robots[-1]) + 1
                entry: dict[str, Any] = {"file": _part_name(start, stop_), "start": start,
                                         "stop": stop_, "round": r}  # fmt: skip
                if sig is not None and sig["robot"].size and spec.record is not None:
                    # Written before the part and the manifest entry that lists both.
                    entry["signals"] = signals_part_name(start, stop_)
                    write_signals_part(out, entry["signals"], spec.record, sig)
                _write_part(out, entry["file"], cols)
                manifest["parts"].append(entry)
                _write_manifest(out, manifest)
                bar.update(robots.size)
    finally:
        bar.close()


# -- the outputs -----------------------------------------------------------------------------
def _finish(spec: StudySpec, out: Path, manifest: dict[str, Any], report: bool,
            resumed_from: int) -> StudyOutcome:  # fmt: skip
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = read_parts(out, manifest["parts"])
    total = sum(r["count"] for r in manifest["rounds"])
    robots = cols.get("robot", np.zeros(0, np.int64))
    if robots.size != total or not np.array_equal(robots, np.arange(total)):
        raise RuntimeError(f"study {spec.name}: the parts hold {robots.size} robots, expected "
                           f"0..{total - 1} once each")  # fmt: skip
    table = pa.table({k: pa.array(v.tolist() if v.dtype == object else v)
                      for k, v in cols.items()},
                     metadata={"study": spec.name, "digest": spec.digest})  # fmt: skip
    robots_path = atomic_write(out / "robots.parquet", lambda tmp: pq.write_table(table, tmp))
    traces = None
    if spec.record is not None:
        from geeros.study.signals import load_signals, merge_parts

        merge_parts(out, spec.record, manifest["parts"])
        shown = spec.record.mask(robots) & (cols["status"] != "invalid")
        if report and shown.any():
            from geeros.study.report import TRACES

            traces = load_signals(out, robots=robots[shown][:TRACES].tolist(), format="pandas")
    summary = summary_dict(spec, cols)
    summary_path = write_text_atomic(
        out / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n"
    )
    report_path = None
    if report:
        from geeros.study.report import write_study_report

        report_path = write_study_report(spec, cols, summary, out / "report", traces)
    manifest["complete"] = True
    _write_manifest(out, manifest)
    return StudyOutcome(
        out, robots_path, summary_path, report_path, summary["status"], resumed_from
    )


def _stat(values: np.ndarray) -> dict[str, float | None]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"count": 0, "min": None, "mean": None, "p50": None, "p95": None, "max": None}
    return {"count": int(v.size), "min": float(v.min()), "mean": float(v.mean()),
            "p50": float(np.percentile(v, 50)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max())}  # fmt: skip


def summary_dict(spec: StudySpec, cols: dict[str, np.ndarray]) -> dict[str, Any]:
    """Counts by status, the probability of staying up, metric statistics (JSON-safe)."""
    from geeros.study.chunk import STATUSES

    status = cols["status"]
    n = int(status.size)
    counts = {s: int(np.count_nonzero(status == s)) for s in STATUSES}
    up = counts["ok"]
    return {
        "study": spec.name,
        "kind": spec.kind,
        "robots": n,
        "status": counts,
        "p_up": up / n if n else None,
        "p_up_wilson95": list(wilson(up, n)) if n else None,
        "variables": spec.input_columns,
        "metrics": {m: _stat(cols[m].astype(float)) for m in METRICS if m != "fell"},
    }


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (95 % by default).

    >>> [round(v, 4) for v in wilson(5, 10)]
    [0.2366, 0.7634]
    """
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return float(centre - half), float(centre + half)


def rerun_config(out_dir: str | os.PathLike[str], robot: int) -> tuple[Any, Any]:
    """Robot ``robot`` of a study, alone: ``(SimConfig, base Scenario)``; run it with
    :func:`geeros.sim.engine.simulate` for every signal.

    The configuration is rebuilt from the study and base scenario kept in ``out_dir`` and
    the robot's inputs as stored (float64 in Parquet: the same bits), so its metrics equal
    the study's row bit for bit.

    Raises
    ------
    StudyError
        Not a study directory, or no such robot.
    """
    import pyarrow.parquet as pq

    from geeros.study.chunk import base_config, robot_config
    from geeros.study.spec import read_study_dir

    d = Path(out_dir)
    spec, manifest = read_study_dir(d, f"--from-study {str(d)!r}")
    if isinstance(robot, bool) or not isinstance(robot, int) or robot < 0:
        raise StudyError(_t("--robot {robot!r} must be a non-negative integer", robot=robot))
    part = next((p for p in manifest.get("parts", []) if p["start"] <= robot < p["stop"]), None)
    if part is None:
        raise StudyError(
            _t("--robot {robot}: no completed chunk of {d!r} holds it", robot=robot, d=str(d))
        )
    table = pq.read_table(d / part["file"]).to_pydict()
    j = table["robot"].index(robot)
    inputs = {k: table[k][j] for k in spec.input_columns}
    config = robot_config(spec, base_config(spec), inputs, robot)
    config = config.with_overrides(name=f"{spec.name}-robot-{robot}")
    return config, spec.base
