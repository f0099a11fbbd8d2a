"""Robot logs: MyViz's ``savefile.csv`` per lab program, the twin's recordings, generic CSV.

A log is read into a :class:`Log`: time ``t`` (s) and signals under the twin's names, in
the model's units and signs (``docs/architecture.md``), whatever wrote it:

============ =========================== ========== =========================================
name         MyViz key                   unit       note
============ =========================== ========== =========================================
``t``        ``Temps``                   s          2 dp
``u_set``    ``Consigne``                V or rad/s the generator's output (2 dp)
``omega_RD`` ``omegaDroit``              rad/s      right wheel, > 0 forward (2 dp)
``omega_RG`` ``omegaGauche``             rad/s      left wheel (2 dp)
``V_batt``   ``TensionAlim``/``tensionAlim`` V      battery as the program reads it (2 dp)
``V_RD_cmd`` ``commandeDroit``           V          right motor command (2 dp)
``V_RG_cmd`` ``commandeGauche``          V          left motor command (2 dp)
``gyro``     ``omega``                   rad/s      tilt rate, gyro (3 dp)
``thetames`` ``thetames``                g          accelerometer tilt (3 dp)
``vxref``    ``Consigne vitesse longitudinale`` m/s speed set-point (2 dp)
``xiref``    ``Consigne vitesse de rotation``   rad/s  yaw set-point; sent in deg/s with the
                                                       program's sign, so ``-pi/180`` x (2 dp)
``vx_meas``  ``Vitesse longitudinale``   m/s        (2 dp)
``xi_meas``  ``Vitesse de rotation``     rad/s      as ``xiref`` (2 dp)
============ =========================== ========== =========================================

The keys a MyViz export holds tell which program wrote it (``shared/reference/
lab-programs.md``, sections 3-8): ``TensionAlim`` CommandeEnTension2.py, ``tensionAlim``
AsservissementVitesse2.py, ``Angle`` AsservissementAngle.py, ``thetames`` Geeros.py, the
speeds without ``thetames`` GeerosAvecBoules.py. MyViz writes the header line of key names
joined by ``,``, then one line per robot message with exactly the strings the robot sent
(empty where a key is missing, and likely a first line of empty fields), no quoting.

The twin's recordings (``geeros serve --record-dir``, ``SimResult.to_csv``) have the
header ``t (s),x_m (m),...`` and already use these names. Any other CSV can be read with a
column map ``{name: header}``.

Every defect is a :class:`LogError` naming the file, the row (line number in the file) and
the column: a missing column, a non-numeric or empty cell, time going backwards.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geeros.errors import GeerosInputError
from geeros.fileio import MAX_LOG_BYTES, read_input_text
from geeros.i18n import _t

_DEG = math.pi / 180.0


class LogError(GeerosInputError):
    """A log that cannot be used: the message names the file, row and column."""


@dataclass(frozen=True)
class KeySpec:
    """One key a robot program sends: our signal name, scale to model units, decimals."""

    key: str
    name: str
    scale: float
    decimals: int


def _keys(*items: tuple[str, str, float, int]) -> tuple[KeySpec, ...]:
    return tuple(KeySpec(*item) for item in items)


_TEMPS = ("Temps", "t", 1.0, 2)
_WHEELS = (("omegaDroit", "omega_RD", 1.0, 2), ("omegaGauche", "omega_RG", 1.0, 2))
_COMMANDS = (("commandeDroit", "V_RD_cmd", 1.0, 2), ("commandeGauche", "V_RG_cmd", 1.0, 2))
_SETPOINTS = (
    ("Consigne vitesse longitudinale", "vxref", 1.0, 2),
    ("Consigne vitesse de rotation", "xiref", -_DEG, 2),
)
_SPEEDS = (
    ("Vitesse longitudinale", "vx_meas", 1.0, 2),
    ("Vitesse de rotation", "xi_meas", -_DEG, 2),
)


@dataclass(frozen=True)
class ProgramSpec:
    """A lab program as its log shows it: file name, keys sent, send period."""

    name: str
    program: str
    keys: tuple[KeySpec, ...]
    period: float

    def by_key(self) -> dict[str, KeySpec]:
        """The keys by MyViz key name."""
        return {k.key: k for k in self.keys}

    def by_name(self) -> dict[str, KeySpec]:
        """The keys by our signal name."""
        return {k.name: k for k in self.keys}


#: The lab programs (lab-programs.md, sections 3-7; geeros-robot.md for Geeros.py).
PROGRAMS: dict[str, ProgramSpec] = {
    "tension": ProgramSpec(
        "tension",
        "CommandeEnTension2.py",
        _keys(_TEMPS, ("Consigne", "u_set", 1.0, 2), *_WHEELS, ("TensionAlim", "V_batt", 1.0, 2)),
        0.02,
    ),
    "vitesse": ProgramSpec(
        "vitesse",
        "AsservissementVitesse2.py",
        _keys(
            _TEMPS,
            ("Consigne", "u_set", 1.0, 2),
            *_WHEELS,
            *_COMMANDS,
            ("tensionAlim", "V_batt", 1.0, 2),
        ),
        0.02,
    ),
    "geeros": ProgramSpec(
        "geeros",
        "Geeros.py",
        _keys(
            _TEMPS,
            *_COMMANDS,
            ("omega", "gyro", 1.0, 3),
            *_WHEELS,
            ("thetames", "thetames", 1.0, 3),
            *_SETPOINTS,
            *_SPEEDS,
        ),
        0.1,
    ),
    "boules": ProgramSpec(
        "boules",
        "GeerosAvecBoules.py",
        _keys(_TEMPS, *_SETPOINTS, *_SPEEDS, *_WHEELS, *_COMMANDS),
        0.1,
    ),
    "angle": ProgramSpec(
        "angle",
        "AsservissementAngle.py",
        _keys(
            _TEMPS,
            *_COMMANDS,
            ("omega", "gyro", 1.0, 3),
            *_WHEELS,
            ("thetames", "thetames", 1.0, 3),
            *_SETPOINTS,
            *_SPEEDS,
            ("consigne_psi", "psiref", -_DEG, 2),
            ("Vitesse de rotation gyro", "gz", -_DEG, 2),
            ("Angle", "psi_meas", -_DEG, 2),
        ),
        0.1,
    ),
}


@dataclass
class Log:
    """One log: time and signals under the twin's names, in model units.

    Attributes
    ----------
    path : Path
        The file.
    program : str
        Key of :data:`PROGRAMS` (``"geeros"`` for the twin's recordings).
    fmt : str
        ``"myviz"``, ``"twin"`` or ``"generic"``.
    t : array
        Time of each row, s (non-decreasing).
    lines : array of int
        The file line of each row (1 = header), for messages.
    resolution : dict
        Per signal, the step of the written values in model units (their decimals).

    Use :meth:`signal` to get a column as numbers; cells are checked then.
    """

    path: Path
    program: str
    fmt: str
    t: np.ndarray
    lines: np.ndarray
    resolution: dict[str, float]
    _raw: dict[str, tuple[str, list[str], float]] = field(repr=False)
    _cache: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def names(self) -> tuple[str, ...]:
        """The signals this log holds (besides ``t``)."""
        return tuple(self._raw)

    @property
    def duration(self) -> float:
        """Time from the first to the last row, s."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    def has(self, name: str) -> bool:
        """Whether the log holds the signal ``name``."""
        return name in self._raw

    def require(self, names: Iterable[str], why: str) -> None:
        """Raise :class:`LogError` naming the missing columns (``why``: the experiment)."""
        missing = [n for n in names if n not in self._raw]
        if missing:
            cols = ", ".join(self.column_of(n) for n in missing)
            raise LogError(
                _t(
                    "{path}: row 1 (header): missing column(s) {cols}, needed for {why}",
                    path=self.path,
                    cols=cols,
                    why=why,
                )
            )

    def column_of(self, name: str) -> str:
        """The file's column header of a signal (its MyViz key for a MyViz export)."""
        if name in self._raw:
            return repr(self._raw[name][0])
        spec = PROGRAMS[self.program].by_name().get(name) if self.program in PROGRAMS else None
        return repr(spec.key if spec is not None and self.fmt == "myviz" else name)

    def signal(self, name: str) -> np.ndarray:
        """The signal as floats in model units (every cell checked)."""
        if name in self._cache:
            return self._cache[name]
        if name not in self._raw:
            self.require([name], name)
        header, cells, scale = self._raw[name]
        values = _numbers(self.path, header, cells, self.lines)
        self._cache[name] = values * scale
        return self._cache[name]


def _numbers(path: Path, header: str, cells: Sequence[str], lines: np.ndarray) -> np.ndarray:
    out = np.empty(len(cells))
    for i, cell in enumerate(cells):
        text = cell.strip()
        try:
            v = float(text)
        except ValueError:
            what = _t("is empty") if not text else _t("{text!r} is not a number", text=text)
            raise LogError(
                _t(
                    "{path}: {value} {lines}, {value2} {header!r}: {what}",
                    path=path,
                    value=_t("row"),
                    lines=int(lines[i]),
                    value2=_t("column"),
                    header=header,
                    what=what,
                )
            ) from None
        if not math.isfinite(v):
            raise LogError(
                f"{path}: {_t('row')} {int(lines[i])}, {_t('column')} "
                f"{header!r}: {text!r} " + _t("is not a finite number")
            )
        out[i] = v
    return out


def _split_lines(path: Path) -> list[tuple[int, list[str]]]:
    text = read_input_text(path, _t("log file"), LogError, MAX_LOG_BYTES)
    rows = []
    for k, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if not line.strip():
            continue
        rows.append((k, [c.strip() for c in line.split(",")]))
    if not rows:
        raise LogError(_t("{path}: the file is empty", path=path))
    return rows


def detect_program(keys: Iterable[str]) -> str | None:
    """The lab program whose MyViz export has these keys (``None`` if none fits).

    >>> detect_program("Temps,Consigne,omegaDroit,omegaGauche,TensionAlim".split(","))
    'tension'
    >>> detect_program(["Temps", "commandeDroit", "omega", "thetames"])
    'geeros'
    """
    k = set(keys)
    if "TensionAlim" in k:
        return "tension"
    if "tensionAlim" in k:
        return "vitesse"
    if "Angle" in k or "consigne_psi" in k:
        return "angle"
    if "thetames" in k:
        return "geeros"
    if "Vitesse longitudinale" in k or "Consigne vitesse longitudinale" in k:
        return "boules"
    if "Consigne" in k:
        return "tension"
    return None


def _build(
    path: Path,
    program: str,
    fmt: str,
    rows: list[tuple[int, list[str]]],
    columns: Mapping[str, tuple[int, float, int | None]],
    time_col: int,
    time_header: str,
    time_scale: float = 1.0,
) -> Log:
    """A :class:`Log` from split rows; ``columns``: name -> (index, scale, decimals)."""
    header = rows[0][1]
    body = rows[1:]
    width = len(header)
    # MyViz's first update may be a line of empty fields: rows without a time are dropped
    # only if every field is empty.
    body = [(k, r) for k, r in body if any(c for c in r)]
    for k, r in body:
        if len(r) != width:
            raise LogError(
                _t(
                    "{path}: row {k}: {n_r} fields, the header has {width}",
                    path=path,
                    k=k,
                    n_r=len(r),
                    width=width,
                )
            )
    if not body:
        raise LogError(_t("{path}: no data rows", path=path))
    lines = np.array([k for k, _ in body], dtype=int)
    t = _numbers(path, time_header, [r[time_col] for _, r in body], lines) * time_scale
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise LogError(
            _t(
                "{path}: row {lines}, column {time_header!r}: time goes backwards ({t:g} s then "
                "{t2:g} s; did the program restart its clock? keep one run per file)",
                path=path,
                lines=lines[i],
                time_header=time_header,
                t=t[i - 1],
                t2=t[i],
            )
        )
    raw: dict[str, tuple[str, list[str], float]] = {}
    resolution: dict[str, float] = {}
    for name, (j, scale, decimals) in columns.items():
        cells = [r[j] for _, r in body]
        raw[name] = (header[j], cells, scale)
        dp = decimals if decimals is not None else _decimals(cells)
        resolution[name] = abs(scale) * 10.0**-dp
    return Log(path, program, fmt, t, lines, resolution, raw)


def _decimals(cells: Sequence[str]) -> int:
    """The most decimals written in a column (its resolution), at most 12."""
    best = 0
    for c in cells:
        c = c.strip().lower()
        if "e" in c:
            return 12
        if "." in c:
            best = max(best, len(c.split(".", 1)[1]))
    return min(best, 12)


def read_myviz(path: str | os.PathLike[str], program: str | None = None) -> Log:
    """Read a MyViz ``savefile.csv`` of a lab program (detected from its keys if not given).

    Raises
    ------
    LogError
        Unknown program, malformed rows, non-numeric times, time going backwards.
    """
    p = Path(path)
    rows = _split_lines(p)
    header = rows[0][1]
    prog = program or detect_program(header)
    if prog is None or prog not in PROGRAMS:
        raise LogError(
            _t(
                "{p}: row 1 (header): cannot tell which lab program wrote these keys ({header}); "
                "give --program ({PROGRAMS})",
                p=p,
                header=", ".join(header),
                PROGRAMS=", ".join(PROGRAMS),
            )
        )
    spec = PROGRAMS[prog].by_key()
    if "Temps" not in header:
        raise LogError(_t("{p}: row 1 (header): no column 'Temps' (time)", p=p))
    columns = {
        spec[h].name: (j, spec[h].scale, spec[h].decimals)
        for j, h in enumerate(header)
        if h in spec and h != "Temps"
    }
    return _build(p, prog, "myviz", rows, columns, header.index("Temps"), "Temps")


def read_twin(path: str | os.PathLike[str]) -> Log:
    """Read a recording of the twin (``geeros serve``) or ``SimResult.to_csv`` (Geeros.py).

    The twin records every signal at 10 ms as ``%.9g``; its yaw signals are already in the
    model's sign.
    """
    p = Path(path)
    rows = _split_lines(p)
    header = [h.split(" (")[0].strip() for h in rows[0][1]]
    if not header or header[0] not in ("t", "time"):
        raise LogError(
            _t(
                "{p}: row 1 (header): not a twin recording (the first column must be time 't (s)')",
                p=p,
            )
        )
    known = set(PROGRAMS["geeros"].by_name()) | {"V_batt", "V_RD", "V_RG", "running"}
    columns = {h: (j, 1.0, None) for j, h in enumerate(header) if j > 0 and h in known}
    log = _build(p, "geeros", "twin", rows, columns, 0, rows[0][1][0])
    return log


def parse_column_map(items: Iterable[str]) -> dict[str, str]:
    """``NAME=HEADER`` strings (``--columns``) into a mapping; ``t`` must be among them."""
    out: dict[str, str] = {}
    known = {k.name for spec in PROGRAMS.values() for k in spec.keys}
    for item in items:
        for part in item.split(";"):
            name, sep, head = part.partition("=")
            name, head = name.strip(), head.strip()
            if not sep or not name or not head:
                raise LogError(_t("--columns expects NAME=HEADER, got {part!r}", part=part))
            if name not in known:
                raise LogError(
                    _t(
                        "--columns: unknown signal {name!r}; known: {known}",
                        name=name,
                        known=", ".join(sorted(known)),
                    )
                )
            out[name] = head
    if "t" not in out:
        raise LogError(_t("--columns must map the time: t=HEADER (in s)"))
    return out


def read_generic(path: str | os.PathLike[str], columns: Mapping[str, str], program: str) -> Log:
    """Read any CSV with a header line: ``columns`` maps our names to its headers.

    Values must be in the model's units and signs (the table of the module docstring); the
    resolution of each column is taken from the decimals written.
    """
    p = Path(path)
    if program not in PROGRAMS:
        raise LogError(
            _t(
                "unknown program {program!r}; use one of {PROGRAMS}",
                program=program,
                PROGRAMS=", ".join(PROGRAMS),
            )
        )
    rows = _split_lines(p)
    header = rows[0][1]
    idx = {}
    for name, head in columns.items():
        if head not in header:
            raise LogError(
                _t(
                    "{p}: row 1 (header): no column {head!r} (for {name})",
                    p=p,
                    head=head,
                    name=name,
                )
            )
        idx[name] = header.index(head)
    cols = {n: (j, 1.0, None) for n, j in idx.items() if n != "t"}
    return _build(p, program, "generic", rows, cols, idx["t"], columns["t"])


def read_log(
    path: str | os.PathLike[str],
    program: str | None = None,
    columns: Mapping[str, str] | None = None,
) -> Log:
    """Read any supported log: generic with ``columns``, else the twin's or MyViz's format."""
    if columns:
        return read_generic(path, columns, program or "geeros")
    p = Path(path)
    first = _split_lines(p)[0][1]
    if first and first[0].split(" (")[0].strip() in ("t", "time"):
        return read_twin(p)
    return read_myviz(p, program)


def format_myviz(program: str, t: np.ndarray, signals: Mapping[str, np.ndarray]) -> str:
    """A MyViz ``savefile.csv`` of ``program`` holding these rows (model units in).

    The columns are the program's keys in its dashboard's order, each value written as the
    robot sends it (``"%.Nf"`` with the program's decimals; ``-0.00`` occurs); lines end
    with ``\\n``, none after the last, as MyViz saves. The inverse of :func:`read_myviz`.
    """
    spec = PROGRAMS[program]
    keys = [k for k in spec.keys if k.name == "t" or k.name in signals]
    lines = [",".join(k.key for k in keys)]
    cols = [
        np.asarray(t, float) if k.name == "t" else np.asarray(signals[k.name], float) / k.scale
        for k in keys
    ]
    for i in range(len(t)):
        lines.append(",".join(f"{c[i]:.{k.decimals}f}" for c, k in zip(cols, keys, strict=True)))
    return "\n".join(lines)
