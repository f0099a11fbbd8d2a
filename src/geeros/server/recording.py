"""Recordings of the twin: a CSV writer of tick rows and the loader replay reads.

:class:`Recorder` writes the tick signals, time first (column ``t``, s; headers ``name
(unit)`` as :meth:`geeros.sim.result.SimResult.to_csv` writes them), into a hidden
temporary dot-file moved into place when the recording stops (:class:`geeros.fileio.AtomicFile`),
so a file named ``*.csv`` is always complete. :func:`load_recording` reads such a file
(or a ``SimResult`` CSV) back and refuses anything else with a :class:`RecordingError`.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geeros.errors import GeerosInputError
from geeros.fileio import AtomicFile
from geeros.i18n import _t
from geeros.sim.result import SIGNAL_UNITS


class RecordingError(GeerosInputError):
    """A file that is not a readable recording (the text says why)."""


@dataclass
class Recording:
    """A CSV recording loaded for replay: column names (``t`` first) and rows."""

    columns: list[str]
    rows: np.ndarray
    path: Path

    def tick(self, k: int) -> dict[str, float]:
        """Row ``k`` as a tick mapping."""
        return dict(zip(self.columns, (float(v) for v in self.rows[k]), strict=True))


def load_recording(path: str | os.PathLike[str]) -> Recording:
    """Read a CSV written by the twin's recorder (or ``SimResult.to_csv``).

    Raises
    ------
    RecordingError
        If the file is missing, unreadable, not time-first, empty or non-numeric.
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            # Headers read "name (unit)", as SimResult.to_csv writes them.
            header = [h.split(" (")[0].strip() for h in next(reader, None) or []]
            if not header or header[0] not in ("t", "time"):
                raise RecordingError(
                    _t(
                        "{name}: not a recording (the first column must be time 't')",
                        name=path.name,
                    )
                )
            rows = [[float(v) for v in row] for row in reader if row]
    except OSError as exc:
        raise RecordingError(
            _t("cannot read {name}: {strerror}", name=path.name, strerror=exc.strerror)
        ) from None
    except ValueError as exc:
        raise RecordingError(
            _t("{name}: non-numeric value ({exc})", name=path.name, exc=exc)
        ) from None
    if not rows:
        raise RecordingError(_t("{name}: the recording has no rows", name=path.name))
    if any(len(r) != len(header) for r in rows):
        raise RecordingError(
            _t(
                "{name}: rows do not all have {n_header} columns",
                name=path.name,
                n_header=len(header),
            )
        )
    data = np.asarray(rows, dtype=float)
    if not np.all(np.isfinite(data)):
        raise RecordingError(_t("{name}: the recording holds non-finite values", name=path.name))
    if np.any(np.diff(data[:, 0]) < 0):
        raise RecordingError(_t("{name}: time is not increasing", name=path.name))
    columns = ["t", *header[1:]]
    return Recording(columns, data, path)


class Recorder:
    """CSV writer of tick rows, time first, moved into place on close (:class:`AtomicFile`)."""

    def __init__(self, directory: Path, first: Mapping[str, Any]) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        k = 0
        while True:
            name = f"geeros-{stamp}{'-' + str(k) if k else ''}.csv"
            if not (directory / name).exists():
                break
            k += 1
        self.path = directory / name
        self.columns = ["t"] + [key for key, v in first.items() if key != "t" and _is_number(v)]
        self._file: AtomicFile | None = AtomicFile(self.path)
        self._fh = self._file.file
        header = [f"{c} ({SIGNAL_UNITS.get(c, 's' if c == 't' else '1')})" for c in self.columns]
        self._fh.write(",".join(header) + "\n")
        self.rows = 0

    def write(self, tick: Mapping[str, Any]) -> None:
        if self._file is not None:
            self._file.write(",".join(f"{float(tick.get(c, math.nan)):.9g}" for c in self.columns))
            self._file.write("\n")
            self.rows += 1

    def close(self) -> Path:
        if self._file is not None:
            self._file.commit()
            self._file = None
        return self.path


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.number | bool | np.bool_)
