"""Set-point profiles and the program's command timeout.

Scenario files and the dashboard give set-points in the robot's units: longitudinal speed
in cm/s and yaw rate in deg/s **in the program's sign convention** (positive = turning
right, clockwise seen from above; ``xiref_prog = -xiref``, see ``docs/architecture.md``).
Profiles convert them to the model's SI convention (m/s; rad/s, positive = turning left).

A profile is a list of segments, applied in time order, each starting at ``t`` (s):

* step: ``{t, value}``, the set-point jumps to ``value`` at ``t``;
* ramp: ``{t, ramp_to, duration}``, linear from the current value to ``ramp_to``;
* table: ``{t = [...], value = [...]}``, linear interpolation between the points, held
  after the last one.

>>> p = Profile.from_segments([{"t": 1.0, "value": 30.0}, {"t": 2.0, "ramp_to": 0.0,
...                            "duration": 1.0}], scale=0.01)
>>> [round(p(t), 4) for t in (0.5, 1.5, 2.5, 4.0)]
[0.0, 0.3, 0.15, 0.0]
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from geeros import robot
from geeros import validation as check
from geeros.errors import GeerosInputError
from geeros.i18n import _t

#: Scale from scenario speed units (cm/s) to the model's m/s (:mod:`geeros.robot`).
SPEED_SCALE = robot.M_PER_CM
#: Scale from scenario yaw-rate units (deg/s, program convention) to model rad/s.
YAW_SCALE = robot.DASHBOARD_YAW_SCALE


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear set-point ``r(t)`` in model units, from breakpoints.

    Attributes
    ----------
    times : tuple of float
        Breakpoint times, s, non-decreasing (a repeated time is a step).
    values : tuple of float
        Values at the breakpoints (model units); ``0`` before the first one.
    """

    times: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    def __call__(self, t: float) -> float:
        """The set-point at ``t`` (s); right-continuous at steps."""
        if not self.times or t < self.times[0]:
            return 0.0
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        if k >= len(self.times) - 1:
            return self.values[-1]
        t0, t1 = self.times[k], self.times[k + 1]
        v0, v1 = self.values[k], self.values[k + 1]
        return v0 if t1 == t0 else v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    @classmethod
    def constant(cls, value: float) -> Profile:
        """A set-point held from ``t = 0``."""
        return cls((0.0,), (float(value),))

    @classmethod
    def from_segments(cls, segments: Sequence[Mapping[str, Any]], scale: float = 1.0,
                      where: str = "setpoint") -> Profile:  # fmt: skip
        """Build from step / ramp / table segments (user units times ``scale``).

        Raises
        ------
        GeerosInputError
            If a segment is malformed or out of time order (message names ``where[k]``).
        """
        times: list[float] = [0.0]
        values: list[float] = [0.0]
        for k, seg in enumerate(segments):
            name = f"{where}[{k}]"
            keys = set(seg)
            t = seg.get("t")
            if isinstance(t, list):
                vals = seg.get("value")
                if keys != {"t", "value"} or not isinstance(vals, list) or len(vals) != len(t):
                    raise GeerosInputError(
                        _t("{name}: a table needs lists t and value of equal length", name=name)
                    )
                ts = [_num(x, f"{name}.t") for x in t]
                vs = [_num(x, f"{name}.value") * scale for x in vals]
                if any(b < a for a, b in itertools.pairwise(ts)) or not ts:
                    raise GeerosInputError(
                        _t("{name}.t must be a non-empty, non-decreasing list", name=name)
                    )
                _check_order(times, ts[0], name)
                times += [ts[0], *ts]
                values += [values[-1], *vs]
                continue
            t0 = _num(t, f"{name}.t")
            _check_order(times, t0, name)
            if keys == {"t", "value"}:
                v = _num(seg["value"], f"{name}.value") * scale
                times += [t0, t0]
                values += [values[-1], v]
            elif keys == {"t", "ramp_to", "duration"}:
                dur = _num(seg["duration"], f"{name}.duration")
                if dur <= 0:
                    raise GeerosInputError(
                        _t("{name}.duration = {dur} must be > 0 (s)", name=name, dur=dur)
                    )
                v = _num(seg["ramp_to"], f"{name}.ramp_to") * scale
                times += [t0, t0 + dur]
                values += [values[-1], v]
            else:
                raise GeerosInputError(
                    _t(
                        "{name}: expected {{t, value}} (step), {{t, ramp_to, duration}} (ramp) "
                        "or lists {{t, value}} (table); got keys {keys}",
                        name=name,
                        keys=sorted(keys),
                    )
                )
        return cls(tuple(times), tuple(values))


def _num(x: Any, name: str) -> float:
    return check.number(x, name)


def _check_order(times: list[float], t0: float, name: str) -> None:
    if t0 < 0:
        raise GeerosInputError(_t("{name}.t = {t0} must be >= 0 (s)", name=name, t0=t0))
    if t0 < times[-1]:
        raise GeerosInputError(
            _t(
                "{name}.t = {t0} starts before the previous segment ends ({times} s)",
                name=name,
                t0=t0,
                times=times[-1],
            )
        )


class CommandTimeout:
    """Set-points that fall back to zero ``timeout`` s after the last command (Geeros.py).

    The robot's program zeroes ``vref`` and ``xiref`` when nothing has been received for
    2 s; the twin's server and :class:`geeros.sim.engine.Simulation` use this helper.

    Parameters
    ----------
    timeout : float
        Time without a command after which the set-points fall to zero, s (> 0).

    >>> ct = CommandTimeout(timeout=2.0)
    >>> ct.command(0.0, vxref=0.3)
    >>> ct.references(1.9), ct.references(2.1)
    ((0.3, 0.0), (0.0, 0.0))
    """

    def __init__(self, timeout: float = 2.0) -> None:
        if not timeout > 0:
            raise GeerosInputError(_t("command timeout {timeout!r} must be > 0 s", timeout=timeout))
        self.timeout = float(timeout)
        self.vxref = 0.0
        self.xiref = 0.0
        self.last: float | None = None

    def command(self, t: float, vxref: float | None = None, xiref: float | None = None) -> None:
        """Record a command received at ``t`` (s); ``None`` keeps the previous value.

        Parameters
        ----------
        t : float
            Reception time, s.
        vxref : float, optional
            Speed set-point, m/s.
        xiref : float, optional
            Yaw-rate set-point, rad/s (> 0 turning left).
        """
        if self.last is not None and t - self.last > self.timeout:
            self.vxref = self.xiref = 0.0  # both had already fallen to zero
        if vxref is not None:
            self.vxref = float(vxref)
        if xiref is not None:
            self.xiref = float(xiref)
        self.last = float(t)

    def expired(self, t: float) -> bool:
        """Whether the set-points have fallen back to zero at ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        """
        return self.last is None or t - self.last > self.timeout

    def references(self, t: float) -> tuple[float, float]:
        """``(vxref, xiref)`` in force at ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        """
        return (0.0, 0.0) if self.expired(t) else (self.vxref, self.xiref)
