"""Simulation results: named signals with units, events, per-robot status, metrics, files.

A :class:`SimResult` holds every signal sampled at the control rate, shape
``(n_samples, N)`` (robot index on the second axis), with its unit. It is computed by
:func:`geeros.sim.engine.simulate`; plotting lives in :mod:`geeros.report`
(:meth:`SimResult.plot` forwards there). :meth:`SimResult.to_pandas` and
:meth:`SimResult.to_xarray` hand the signals to pandas and xarray with their units.

Metric definitions (per robot, :meth:`SimResult.metrics`):

====================== =====================================================================
``max_tilt_deg``       largest ``|theta|`` after the start of control, deg
``settling_time_s``    last time ``|theta| > 1 deg`` after the start of control or after the
                       last disturbance (push or payload), measured from that instant, s;
                       0 if the tilt never exceeds 1 deg; ``nan`` if the robot fell
``speed_rms_error``    RMS of ``v_m - vxref`` while running, m/s
``yaw_rate_rms_error`` RMS of ``xi - xiref`` while running, rad/s
``peak_voltage``       largest ``|V_RD|``, ``|V_RG|`` applied, V
``saturation_time_s``  time with a command at the voltage limit or the PWM at +-400, s
``fell``               whether the robot fell (program's stop-on-fall or on the ground)
``fall_time_s``        time of the first ``fall`` event, s (``nan`` if none)
====================== =====================================================================

RMS errors are sums of squares in tick order (a sequential sum), the order in which the
compiled engine reduces them as it runs: a result keeps those streamed reductions
(``SimResult.streamed``, :data:`geeros.robot.FAST_METRICS`), so its metrics exist even when
no signal was recorded (:class:`Record`), and equal those computed from the signals
(``tests/test_streaming.py``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from geeros.fileio import atomic_write
from geeros.i18n import _pt, _t

#: The tilt above which a robot is not yet settled, deg (``settling_time_s``).
SETTLE_DEG = 1.0

#: Units of the signals the engine records (model conventions, SI unless stated).
SIGNAL_UNITS: dict[str, str] = {
    "x_m": "m", "y_m": "m", "psi": "rad", "theta_m": "rad", "theta": "rad", "v_m": "m/s",
    "omega": "rad/s", "xi": "rad/s", "i_RD": "A", "i_RG": "A",
    "thetames": "g", "gyro": "rad/s", "omega_RD": "rad/s", "omega_RG": "rad/s",
    "vx_meas": "m/s", "xi_meas": "rad/s", "theta_est": "rad", "dt2": "s",
    "V_RD_cmd": "V", "V_RG_cmd": "V", "V_RD": "V", "V_RG": "V",
    "pwm_RD": "counts", "pwm_RG": "counts", "V_batt": "V",
    "vxref": "m/s", "xiref": "rad/s", "running": "1",
}  # fmt: skip


@dataclass(frozen=True)
class Record:
    """Which signals a run keeps: memory grows with the robots, not robots x time.

    Parameters
    ----------
    signals : tuple of str, optional
        Signal names (states and :data:`SIGNAL_UNITS`); ``None``: every signal; ``()``:
        none (the metrics are still computed, as the run goes).
    robots : tuple of int, optional
        Batch positions of the robots whose signals are kept (``None``: all).
    every : int
        Keep every ``every``-th control tick (from tick 0).

    Examples
    --------
    >>> Record(signals=("theta",), robots=(0,), every=10).every
    10
    """

    signals: tuple[str, ...] | None = None
    robots: tuple[int, ...] | None = None
    every: int = 1

    def __post_init__(self) -> None:
        from geeros import validation as check

        check.integer(self.every, "record.every", low=1)
        if self.signals is not None:
            if isinstance(self.signals, str) or not all(isinstance(x, str) for x in self.signals):
                check.fail("record.signals", _t(
                    "record.signals must be a sequence of signal names"
                ))  # fmt: skip
            unknown = sorted(set(self.signals) - set(SIGNAL_UNITS))
            if unknown:
                check.fail("record.signals",
                           _t(
                               "record.signals: unknown signal(s) {unknown}; known: "
                               "{SIGNAL_UNITS}",
                               unknown=unknown,
                               SIGNAL_UNITS=sorted(SIGNAL_UNITS)
                           ))  # fmt: skip
            object.__setattr__(self, "signals", tuple(self.signals))
        if self.robots is not None:
            robots = tuple(check.integer(r, "record.robots", low=0) for r in self.robots)
            object.__setattr__(self, "robots", robots)

    def names(self, available: list[str]) -> list[str]:
        """The recorded names among ``available`` (in that order).

        Parameters
        ----------
        available : list of str
            The run's signal names (states first).
        """
        if self.signals is None:
            return list(available)
        return [name for name in available if name in self.signals]

    def columns(self, n: int) -> np.ndarray:
        """The batch positions recorded, sorted (refused if out of range).

        Parameters
        ----------
        n : int
            The batch size.
        """
        if self.robots is None:
            return np.arange(n)
        bad = [r for r in self.robots if r >= n]
        if bad:
            from geeros import validation as check
            from geeros.i18n import _t

            check.fail("record.robots", _t(
                "record.robots {bad} out of range for {n} robot(s)",
                bad=bad,
                n=n
            ))  # fmt: skip
        return np.array(sorted(set(self.robots)), dtype=int)


def run_meta(c: Any) -> dict[str, Any]:
    """What a :class:`SimResult` records of its configuration (a SimConfig).

    Parameters
    ----------
    c : SimConfig
        The run's configuration.
    """
    ctrl = (
        c.controller if isinstance(c.controller, str) else getattr(c.controller, "name", "custom")
    )
    return {
        "name": c.name, "seed": c.seed, "controller": ctrl, "estimator": c.estimator,
        "variant": c.variant, "equations": c.equations, "control_dt": c.control_dt,
        "physics_dt": c.physics_dt, "solver": c.solver, "duration": c.duration,
        "v_limit": c.actuators.v_limit if c.actuators.limit else None,
        "ideal_sensors": c.sensors.ideal, "start": c.start,
    }  # fmt: skip


def streamed_metrics(rows: np.ndarray, status: np.ndarray, dt: float) -> list[dict[str, Any]]:
    """:meth:`SimResult.metrics` from the reductions of :data:`geeros.robot.FAST_METRICS`.

    Parameters
    ----------
    rows : ndarray, shape (N, len(FAST_METRICS))
        The reductions of each robot.
    status : ndarray of str, shape (N,)
        Final status (``fell`` counts as a fall).
    dt : float
        Control period, s.
    """
    from geeros.robot import FAST_METRICS

    col = {name: j for j, name in enumerate(FAST_METRICS)}
    out = []
    for i, m in enumerate(np.asarray(rows, float)):
        fall = m[col["fall_time"]]
        fell = not math.isnan(fall) or status[i] == "fell"
        last = m[col["last_late"]]
        if fell:
            settling = float("nan")
        elif not math.isnan(last):
            settling = float(last - m[col["t_ref"]])
        else:
            settling = 0.0
        count = int(m[col["run_count"]])
        if count:
            speed_rms = float(np.sqrt(m[col["speed_sq"]] / count))
            yaw_rms = float(np.sqrt(m[col["yaw_sq"]] / count))
        else:
            speed_rms = yaw_rms = float("nan")
        out.append({
            "max_tilt_deg": float(np.degrees(m[col["max_tilt"]])),
            "settling_time_s": settling,
            "speed_rms_error": speed_rms,
            "yaw_rate_rms_error": yaw_rms,
            "peak_voltage": float(m[col["peak_voltage"]]),
            "saturation_time_s": float(int(m[col["sat_count"]]) * dt),
            "fell": fell,
            "fall_time_s": float(fall),
            "final_x_m": float(m[col["final_x"]]),
            "final_y_m": float(m[col["final_y"]]),
        })  # fmt: skip
    return out


@dataclass(frozen=True)
class Event:
    """Something that happened to one robot at one instant.

    Attributes
    ----------
    t : float
        Time, s.
    robot : int
        Robot index in the batch.
    name : str
        ``"start"``, ``"fall"``, ``"diverged"``, ``"push"``, ``"payload"``, ``"stop"``.
    detail : str
        Free text (e.g. ``"|thetames| >= 1 g"``).
    """

    t: float
    robot: int
    name: str
    detail: str = ""


@dataclass
class SimResult:
    """The outcome of a closed-loop run of ``N`` robots.

    Attributes
    ----------
    t : ndarray, shape (n_samples,)
        Sample times at the control rate, s.
    signals : dict of str to ndarray, shape (n_samples, N)
        Named signals (see :data:`SIGNAL_UNITS`).
    units : dict of str to str
        Unit of each signal.
    events : list of Event
        Start, fall, push, payload... events, in time order.
    status : ndarray of str, shape (N,)
        ``"ok"``, ``"fell"`` or ``"diverged"``.
    params : list
        The :class:`~geeros.params.ParameterSet` of each robot (before payloads).
    meta : dict
        Configuration summary (scenario name, seed, controller, periods...).
    streamed : list of dict, optional
        Each robot's metrics as reduced during the run (:func:`streamed_metrics`), what
        :meth:`metrics` gives when the signals were not all kept.
    columns : ndarray of int, optional
        The batch positions of the signals' columns when only some robots were recorded
        (:class:`Record`); ``None``: every robot, in order.
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    events: list[Event]
    status: np.ndarray
    params: list[Any] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    streamed: list[dict[str, Any]] | None = None
    columns: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of robots."""
        return int(self.status.shape[0])

    @property
    def recorded(self) -> np.ndarray:
        """The batch positions of the signals' columns (every robot unless :class:`Record`)."""
        return np.arange(self.n) if self.columns is None else np.asarray(self.columns)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __repr__(self) -> str:
        """A few lines: robots, duration, signals, status and event counts.

        >>> from geeros.sim.engine import SimConfig, simulate
        >>> print(repr(simulate(SimConfig(duration=0.5, n=3))))  # doctest: +NORMALIZE_WHITESPACE
        SimResult: 3 robots, 0.50 s (51 samples every 10 ms), 26 signals
          status: ok 3
          events: start 3
          controller 'stock', equations 'exact', seed 0
        """
        n_s = len(self.t)
        duration = float(self.t[-1] - self.t[0]) if n_s else 0.0
        dt = float(self.meta.get("control_dt", self.t[1] - self.t[0] if n_s > 1 else 0.0))

        robots = f"{self.n} robot" + ("s" if self.n != 1 else "")
        statuses, counts = np.unique(np.asarray(self.status, dtype=str), return_counts=True)
        kinds: dict[str, int] = {}
        for e in self.events:
            kinds[e.name] = kinds.get(e.name, 0) + 1
        lines = [
            f"SimResult: {robots}, {duration:.2f} s ("
            + _t(
                "{n_s} samples every {value:g} ms), {n_signals} signals",
                n_s=n_s,
                value=dt * 1000.0,
                n_signals=len(self.signals)
            ),
            _t("  status: ")
            + ", ".join(f"{s} {c}" for s, c in zip(statuses, counts, strict=True)),
            _t("  events: ")
            + (", ".join(f"{k} {c}" for k, c in kinds.items()) or _pt("events", "none")),
        ]  # fmt: skip
        keys = [k for k in ("controller", "equations", "seed") if k in self.meta]
        if keys:
            lines.append("  " + ", ".join(f"{k} {self.meta[k]!r}" for k in keys))
        return "\n".join(lines)

    def _check_signals(self, signals: Any) -> list[str]:
        from geeros.errors import GeerosInputError

        names = list(self.signals) if signals is None else (
            [signals] if isinstance(signals, str) else list(signals)
        )  # fmt: skip
        unknown = [s for s in names if s not in self.signals]
        if unknown or not names:
            raise GeerosInputError(
                _t(
                    "unknown signal(s) {unknown}; this result has {signals}",
                    unknown=unknown,
                    signals=sorted(self.signals)
                )
            )  # fmt: skip
        return names

    def to_pandas(self, layout: str = "long", signals: Any = None) -> Any:
        """The signals as a :class:`pandas.DataFrame`, time first; units in ``.attrs``.

        Parameters
        ----------
        layout : {"long", "wide"}
            ``"long"``: one row per robot and sample, columns ``t``, ``robot``, then the
            signals (the Parquet file's layout). ``"wide"``: one row per sample, columns
            ``t`` then ``name[i]`` for robot ``i``.
        signals : str or list of str, optional
            Which signals (default all).

        Returns
        -------
        pandas.DataFrame
            ``df.attrs["units"]`` maps every column to its unit (``t``: ``"s"``);
            ``df.attrs["status"]`` is the per-robot status list.

        Raises
        ------
        GeerosInputError
            An unknown layout or signal name.

        Examples
        --------
        >>> from geeros.sim.engine import SimConfig, simulate
        >>> df = simulate(SimConfig(duration=0.1, n=2)).to_pandas(signals=["theta", "v_m"])
        >>> list(df.columns), len(df), df.attrs["units"]["v_m"]
        (['t', 'robot', 'theta', 'v_m'], 22, 'm/s')
        >>> list(simulate(SimConfig(duration=0.1, n=2)).to_pandas("wide", "theta").columns)
        ['t', 'theta[0]', 'theta[1]']
        """
        from geeros.errors import GeerosInputError

        if layout not in ("long", "wide"):
            raise GeerosInputError(
                _t("layout = {layout!r}: use 'long' or 'wide'", layout=layout)
            )  # fmt: skip
        names = self._check_signals(signals)
        import pandas as pd

        robots = self.recorded
        n_s, N = len(self.t), len(robots)
        units = {"t": "s"}
        if layout == "long":
            cols: dict[str, np.ndarray] = {"t": np.tile(self.t, N),
                                           "robot": np.repeat(robots, n_s)}  # fmt: skip
            units["robot"] = "1"
            for name in names:
                cols[name] = np.asarray(self.signals[name]).T.reshape(-1)
                units[name] = self.units.get(name, "")
        else:
            cols = {"t": np.asarray(self.t)}
            for name in names:
                for j, i in enumerate(robots):
                    cols[f"{name}[{i}]"] = np.asarray(self.signals[name])[:, j]
                    units[f"{name}[{i}]"] = self.units.get(name, "")
        df = pd.DataFrame(cols)
        df.attrs["units"] = units
        df.attrs["status"] = [str(s) for s in self.status]
        return df

    def to_xarray(self, signals: Any = None) -> Any:
        """The signals as an :class:`xarray.Dataset` of dims ``time`` x ``robot``.

        Parameters
        ----------
        signals : str or list of str, optional
            Which signals (default all).

        Returns
        -------
        xarray.Dataset
            One variable per signal with ``attrs["units"]``; coordinates ``time`` (s),
            ``robot`` and ``status`` (per robot); the meta in the dataset's attributes.

        Raises
        ------
        GeerosInputError
            An unknown signal name.

        Examples
        --------
        >>> from geeros.sim.engine import SimConfig, simulate
        >>> ds = simulate(SimConfig(duration=0.1, n=2)).to_xarray()
        >>> ds["theta"].dims, ds["theta"].attrs["units"], ds["time"].attrs["units"]
        (('time', 'robot'), 'rad', 's')
        """
        names = self._check_signals(signals)
        import xarray as xr

        data = {
            name: (("time", "robot"), np.asarray(self.signals[name]),
                   {"units": self.units.get(name, "")})
            for name in names
        }  # fmt: skip
        coords = {
            "time": ("time", np.asarray(self.t), {"units": "s"}),
            "robot": ("robot", self.recorded),
            "status": ("robot", np.asarray([str(s) for s in self.status[self.recorded]])),
        }
        attrs = {k: (v if isinstance(v, str | int | float) and not isinstance(v, bool) else str(v))
                 for k, v in self.meta.items()}  # fmt: skip
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def plot(self, signals: Any = None, robot: int | None = None, lang: str | None = None) -> Any:
        """Time plots of some signals, one axis per signal; a matplotlib ``Figure``.

        The drawing is :func:`geeros.report.plots.plot_signals` (this only forwards); it
        never calls ``plt.show()``: display the figure in a notebook or ``fig.savefig``.

        Parameters
        ----------
        signals : str or list of str, optional
            Signal names (default ``theta``, ``v_m``, ``xi``, ``V_RD``, ``V_RG``).
        robot : int, optional
            One robot of the batch (default: every robot, up to 20 lines per axis).
        lang : {"en", "fr"}, optional
            Language of the labels (default the current one).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from geeros.report.plots import plot_signals

        return plot_signals(self, signals=signals, robot=robot, lang=lang)

    def robot(self, i: int) -> SimResult:
        """One robot's result (signals of shape ``(n_samples, 1)``).

        Parameters
        ----------
        i : int
            Robot index (negative from the end).
        """
        if not -self.n <= i < self.n:
            raise IndexError(f"robot {i} out of range for a batch of {self.n}")
        i %= self.n
        hits = np.flatnonzero(self.recorded == i)
        if self.signals and not hits.size:
            raise IndexError(f"robot {i}'s signals were not recorded (record.robots)")
        j = int(hits[0]) if hits.size else 0
        return SimResult(
            t=self.t,
            signals={k: v[:, j : j + 1].copy() for k, v in self.signals.items()},
            units=dict(self.units),
            events=[Event(e.t, 0, e.name, e.detail) for e in self.events if e.robot == i],
            status=self.status[i : i + 1].copy(),
            params=self.params[i : i + 1] if len(self.params) == self.n else list(self.params),
            meta={**self.meta, "robot": i},
            streamed=None if self.streamed is None else [dict(self.streamed[i])],
        )

    def events_named(self, name: str, robot: int | None = None) -> list[Event]:
        """Events of one kind (optionally of one robot).

        Parameters
        ----------
        name : str
            Event kind (``"start"``, ``"fall"``...).
        robot : int, optional
            Only this robot's events.
        """
        return [e for e in self.events if e.name == name and (robot is None or e.robot == robot)]

    def metrics(self, v_limit: float | None = None) -> list[dict[str, Any]]:
        """Summary metrics per robot (definitions in the module docstring).

        The streamed reductions when the run kept them (equal to those computed from the
        signals), else computed from the signals. Besides the table's metrics: the final
        position ``final_x_m``, ``final_y_m`` (m).

        Parameters
        ----------
        v_limit : float, optional
            Voltage command limit for the saturation time, V (default: ``meta["v_limit"]``,
            ``None`` there when the run applies no clip, as Geeros.py: then only the PWM's
            saturation at +-400 counts). Another limit than the run's needs every signal.

        Raises
        ------
        GeerosInputError
            Another ``v_limit`` than the run's on a result that kept only some signals.
        """
        same_limit = v_limit is None or v_limit == self.meta.get("v_limit")
        if self.streamed is not None and same_limit:
            return [dict(row) for row in self.streamed]
        needed = {"theta", "running", "v_m", "vxref", "xi", "xiref", "V_RD", "V_RG",
                  "V_RD_cmd", "V_RG_cmd", "pwm_RD", "pwm_RG", "x_m", "y_m"}  # fmt: skip
        if self.columns is not None or not needed <= set(self.signals):
            from geeros.errors import GeerosInputError
            from geeros.i18n import _t

            raise GeerosInputError(
                _t("metrics with another v_limit need every signal of every robot recorded")
            )  # fmt: skip
        return self.signal_metrics(v_limit)

    def signal_metrics(self, v_limit: float | None = None) -> list[dict[str, Any]]:
        """:meth:`metrics` computed from the recorded signals (every tick, every robot).

        Parameters
        ----------
        v_limit : float, optional
            As in :meth:`metrics`.
        """
        given = v_limit if v_limit is not None else self.meta.get("v_limit")
        lim = float(given) if given is not None else math.inf
        dt = float(self.meta.get("control_dt", self.t[1] - self.t[0] if len(self.t) > 1 else 0))
        out = []
        theta = self.signals["theta"]
        running = self.signals["running"] > 0.5
        for i in range(self.n):
            starts = [e.t for e in self.events_named("start", i)]
            t0 = starts[0] if starts else float(self.t[0])
            falls = [e.t for e in self.events_named("fall", i)]
            fell = bool(falls) or self.status[i] == "fell"
            after = self.t >= t0
            tilt = np.abs(theta[:, i])
            max_tilt = float(np.degrees(np.max(tilt[after]))) if after.any() else float("nan")
            disturbances = [
                e.t for e in self.events if e.robot == i and e.name in ("push", "payload")
            ]
            t_ref = max([t0, *disturbances])
            late = (self.t >= t_ref) & (tilt > np.radians(SETTLE_DEG))
            if fell:
                settling = float("nan")
            elif late.any():
                settling = float(self.t[late][-1] - t_ref)
            else:
                settling = 0.0
            run = running[:, i]
            if run.any():
                ev = self.signals["v_m"][run, i] - self.signals["vxref"][run, i]
                ex = self.signals["xi"][run, i] - self.signals["xiref"][run, i]
                # sums in tick order (cumsum is sequential), as the engine streams them
                speed_rms = float(np.sqrt(np.cumsum(ev**2)[-1] / ev.size))
                yaw_rms = float(np.sqrt(np.cumsum(ex**2)[-1] / ex.size))
            else:
                speed_rms = yaw_rms = float("nan")
            V = np.stack([self.signals["V_RD"][:, i], self.signals["V_RG"][:, i]], axis=1)
            Vc = np.stack([self.signals["V_RD_cmd"][:, i], self.signals["V_RG_cmd"][:, i]], axis=1)
            pwm = np.stack([self.signals["pwm_RD"][:, i], self.signals["pwm_RG"][:, i]], axis=1)
            sat = np.any((np.abs(Vc) >= lim) | (np.abs(pwm) >= 400), axis=1) & run
            out.append({
                "max_tilt_deg": max_tilt,
                "settling_time_s": settling,
                "speed_rms_error": speed_rms,
                "yaw_rate_rms_error": yaw_rms,
                "peak_voltage": float(np.max(np.abs(V))),
                "saturation_time_s": float(np.count_nonzero(sat) * dt),
                "fell": fell,
                "fall_time_s": float(falls[0]) if falls else float("nan"),
                "final_x_m": float(self.signals["x_m"][-1, i]),
                "final_y_m": float(self.signals["y_m"][-1, i]),
            })  # fmt: skip
        return out

    def to_csv(self, path: str | os.PathLike[str], robot: int = 0) -> Path:
        """Write one robot's signals as CSV, time first, header ``name (unit)``; atomic.

        The layout (first column time in s, one column per signal, ``,`` separator) is
        what the robot's dashboard tool (MyViz) imports.

        Parameters
        ----------
        path : path-like
            Output file.
        robot : int
            Which robot.
        """
        one = self.robot(robot)
        names = list(one.signals)
        header = ",".join(["t (s)", *(f"{n} ({one.units.get(n, '')})" for n in names)])
        table = np.column_stack([one.t, *(one.signals[n][:, 0] for n in names)])

        def write(tmp: Path) -> None:
            np.savetxt(tmp, table, delimiter=",", header=header, comments="", fmt="%.10g")

        return atomic_write(path, write, parents=True)

    def to_parquet(self, path: str | os.PathLike[str]) -> Path:
        """Write all robots as a long table (``robot``, ``t``, signals...) in Parquet; atomic.

        Units are stored in the schema's field metadata and the events, status and meta in
        the file metadata (JSON).

        Parameters
        ----------
        path : path-like
            Output file.
        """
        import json

        import pyarrow as pa
        import pyarrow.parquet as pq

        n_s, N = len(self.t), len(self.recorded)
        cols: dict[str, np.ndarray] = {
            "robot": np.repeat(self.recorded, n_s),
            "t": np.tile(self.t, N),
        }
        for name, arr in self.signals.items():
            cols[name] = arr.T.reshape(-1)
        fields = [
            pa.field("robot", pa.int64()),
            pa.field("t", pa.float64(), metadata={"unit": "s"}),
        ]
        fields += [pa.field(n, pa.float64(), metadata={"unit": self.units.get(n, "")})
                   for n in self.signals]  # fmt: skip
        meta = {
            "events": json.dumps([e.__dict__ for e in self.events]),
            "status": json.dumps([str(s) for s in self.status]),
            "meta": json.dumps(self.meta, default=str),
        }
        table = pa.Table.from_pydict(cols, schema=pa.schema(fields, metadata=meta))
        return atomic_write(path, lambda tmp: pq.write_table(table, tmp), parents=True)
