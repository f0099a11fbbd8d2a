"""A study's recorded signals (``[record]``): Parquet parts, the merged file, the loader.

Layout: one long table, the layout of :meth:`geeros.sim.result.SimResult.to_parquet`:
``robot`` (int64, the study's robot number), ``t`` (float64, s), then one float64 column
per recorded signal (in the engine's order), rows sorted by robot then time. Each column's
unit is in its Parquet field metadata (``unit``); :func:`load_signals` puts them in
``DataFrame.attrs["units"]`` (or each variable's ``attrs["units"]`` in xarray).

While the study runs, each completed chunk that holds recorded robots writes
``signals/part-<first>-<last>.parquet`` (atomically, before the chunk's row part and its
manifest entry, which lists it); at the end the listed parts are copied, one at a time,
into ``signals.parquet`` (a row group per part: memory holds one part, not the study).

For instance, robots 0 and 3's tilt, one column per robot::

    df = load_signals("out/mc", robots=[0, 3], signals=["theta"])
    df.pivot(index="t", columns="robot", values="theta")
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from geeros.fileio import atomic_write
from geeros.i18n import _t
from geeros.study.chunk import SIGNAL_KEYS
from geeros.study.spec import RecordSpec, StudyError

#: The merged file of a study's recorded signals (in its directory).
SIGNALS_FILE = "signals.parquet"


def signal_schema(record: RecordSpec) -> Any:
    """The Parquet schema of a study's signals table (units in the fields' metadata)."""
    import pyarrow as pa

    from geeros.sim.result import SIGNAL_UNITS

    fields = [pa.field("robot", pa.int64()), pa.field("t", pa.float64(), metadata={"unit": "s"})]
    fields += [pa.field(n, pa.float64(), metadata={"unit": SIGNAL_UNITS[n]})
               for n in record.signals]  # fmt: skip
    return pa.schema(fields, metadata={"every": str(record.every)})


def part_name(start: int, stop: int) -> str:
    """The signals part of the chunk of robots ``start .. stop - 1``."""
    return f"signals/part-{start:09d}-{stop - 1:09d}.parquet"


def write_part(out_dir: Path, name: str, record: RecordSpec, cols: dict[str, np.ndarray]) -> None:
    """Write one chunk's signals table (:func:`geeros.study.chunk.run_chunk_recorded`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pydict(cols, schema=signal_schema(record))
    atomic_write(out_dir / name, lambda tmp: pq.write_table(table, tmp), parents=True)


def merge_parts(out_dir: Path, record: RecordSpec, parts: Iterable[dict[str, Any]]) -> Path:
    """Copy the listed signal parts, by robot, into ``signals.parquet`` (atomically)."""
    import pyarrow.parquet as pq

    files = [p["signals"] for p in sorted(parts, key=lambda p: p["start"]) if p.get("signals")]

    def write(tmp: Path) -> None:
        with pq.ParquetWriter(tmp, signal_schema(record)) as writer:
            for f in files:
                writer.write_table(pq.read_table(out_dir / f))

    return atomic_write(out_dir / SIGNALS_FILE, write)


def load_signals(out_dir: str | os.PathLike[str], robots: Sequence[int] | None = None,
                 signals: Sequence[str] | None = None, format: str = "pandas") -> Any:  # fmt: skip
    """The signals a study recorded (``[record]``), as pandas or xarray.

    Reads ``signals.parquet`` once the study is complete, else the parts of its completed
    chunks (a study stopped or still running: the robots done so far).

    Parameters
    ----------
    out_dir : path-like
        The study directory.
    robots : sequence of int, optional
        Study robot numbers (default: every recorded robot).
    signals : sequence of str, optional
        Signal names (default: every recorded signal).
    format : {"pandas", "xarray"}
        ``"pandas"``: a long :class:`pandas.DataFrame`, columns ``robot``, ``t``, then the
        signals, ``attrs["units"]`` their units. ``"xarray"``: an :class:`xarray.Dataset`
        of dims ``time`` x ``robot`` (as :meth:`SimResult.to_xarray`), units in each
        variable's ``attrs``.

    Raises
    ------
    StudyError
        Not a study directory, a study without ``[record]``, a robot not recorded (or not
        yet run), an unknown signal or format.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    if format not in ("pandas", "xarray"):
        raise StudyError(_t("format = {format!r}: use 'pandas' or 'xarray'", format=format))
    d = Path(out_dir)
    record, manifest = _study_record(d)
    names = list(record.signals) if signals is None else list(signals)
    unknown = [s for s in names if s not in record.signals]
    if unknown or not names:
        raise StudyError(_t("signals {unknown}: the study recorded {signals}",
                            unknown=unknown, signals=list(record.signals)))  # fmt: skip
    columns = [*SIGNAL_KEYS, *names]
    filters = None if robots is None else [("robot", "in", [int(k) for k in robots])]
    if manifest.get("complete") and (d / SIGNALS_FILE).exists():
        table = pq.read_table(d / SIGNALS_FILE, columns=columns, filters=filters)
    else:
        files = [p["signals"] for p in sorted(manifest.get("parts", []), key=lambda p: p["start"])
                 if p.get("signals")]  # fmt: skip
        tables = [pq.read_table(d / f, columns=columns, filters=filters) for f in files]
        schema = signal_schema(record)
        table = pa.concat_tables(tables) if tables else schema.empty_table().select(columns)
    got = np.unique(table.column("robot").to_numpy())
    if robots is not None:
        missing = sorted(set(int(k) for k in robots) - set(got.tolist()))
        if missing:
            raise StudyError(_t(
                "robots {missing}: not recorded by {d!r} (or not run yet); recorded: see "
                "[record] in its study.toml", missing=missing, d=str(d)
            ))  # fmt: skip
    units = {f.name: (f.metadata or {}).get(b"unit", b"1").decode() for f in table.schema}
    df = table.to_pandas()
    if format == "pandas":
        df.attrs["units"] = units
        return df
    import xarray as xr

    n_r = got.size
    n_s = len(df) // n_r if n_r else 0
    t = df["t"].to_numpy()[:n_s]
    data = {n: (("time", "robot"), df[n].to_numpy().reshape(n_r, n_s).T, {"units": units[n]})
            for n in names}  # fmt: skip
    coords = {"time": ("time", t, {"units": "s"}), "robot": ("robot", got)}
    return xr.Dataset(data, coords=coords, attrs={"every": record.every})


def _study_record(d: Path) -> tuple[RecordSpec, dict[str, Any]]:
    from geeros.study.spec import read_study_dir

    spec, manifest = read_study_dir(d, repr(str(d)))
    if spec.record is None:
        raise StudyError(_t("{d!r}: the study recorded no signal (add a [record] table)",
                            d=str(d)))  # fmt: skip
    return spec.record, manifest
