"""What the environments observe, reward and end on: one definition for one robot or N.

A :class:`Task` turns the engine's per-tick record (``(N,)`` arrays, named as in
:data:`geeros.sim.result.SIGNAL_UNITS`) into observations, rewards and terminations, and
draws the initial states and commands of new episodes. :mod:`geeros.gym.envs` (one robot)
and :mod:`geeros.gym.vector` (a batch in one :class:`~geeros.sim.engine.Simulation`) share
it, so both environments are the same problem.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import _t

#: What the robot's program measures, in observation order (names of the engine's record).
MEASURED = ("omega_RD", "omega_RG", "thetames", "gyro", "theta_est")
#: Their units.
MEASURED_UNITS = ("rad/s", "rad/s", "g", "rad/s", "rad")
#: The true state appended with ``observe_state=True`` (rigid variant).
STATE = ("x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi")

#: Typical size of each observation (its unit), to scale a policy's inputs.
SCALES: dict[str, float] = {
    "omega_RD": 10.0, "omega_RG": 10.0, "thetames": 0.2, "gyro": 1.0, "theta_est": 0.2,
    "vxref": 0.3, "xiref": 1.0, "x_m": 1.0, "y_m": 1.0, "psi": 1.0, "theta_m": 10.0,
    "theta": 0.2, "v_m": 0.3, "omega": 1.0, "xi": 1.0,
}  # fmt: skip


class ActionError(GeerosInputError):
    """An action that is not two finite voltages (or ``N x 2`` for the vector environment)."""


@dataclass(frozen=True)
class Task:
    """One control problem on the simulated robot.

    Attributes
    ----------
    name : {"balance", "track"}
        Balance from a random tilt, or track a speed / yaw-rate command.
    tilt_deg : float
        Initial tilts are drawn uniformly in ``[-tilt_deg, tilt_deg]``, deg.
    max_tilt_deg : float
        The episode ends (terminated) when ``|theta|`` exceeds this, deg.
    max_speed, max_yaw_rate : float
        Track: commands drawn uniformly in ``[-max_speed, max_speed]`` m/s and
        ``[-max_yaw_rate, max_yaw_rate]`` rad/s at each reset.
    observe_state : bool
        Append the true state (:data:`STATE`) to the observation.
    """

    name: str = "balance"
    tilt_deg: float = 10.0
    max_tilt_deg: float = 30.0
    max_speed: float = 0.3
    max_yaw_rate: float = 1.0
    observe_state: bool = False

    def __post_init__(self) -> None:
        if self.name not in ("balance", "track"):
            raise GeerosInputError(
                _t("unknown task {name!r}; use 'balance' or 'track'", name=self.name)
            )  # fmt: skip
        for key, hi in (("tilt_deg", 80.0), ("max_tilt_deg", 89.0), ("max_speed", 2.0),
                        ("max_yaw_rate", 10.0)):  # fmt: skip
            value = getattr(self, key)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not (math.isfinite(value) and 0 <= value <= hi)
            ):
                raise GeerosInputError(
                    _t(
                        "{key} = {value!r} must be a number in [0, {hi}]",
                        key=key,
                        value=value,
                        hi=hi
                    )
                )  # fmt: skip
        if self.tilt_deg >= self.max_tilt_deg:
            raise GeerosInputError(
                _t(
                    "tilt_deg = {tilt_deg} must be below max_tilt_deg = {max_tilt_deg}",
                    tilt_deg=self.tilt_deg,
                    max_tilt_deg=self.max_tilt_deg
                )
            )  # fmt: skip

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Names of the observation's components, in order."""
        names = MEASURED + (("vxref", "xiref") if self.name == "track" else ())
        return names + (STATE if self.observe_state else ())

    def observation_bounds(self, accel_range_g: float) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of each component (the accelerometer saturates).

        Parameters
        ----------
        accel_range_g : float
            Full scale of the accelerometer, g.
        """
        hi = np.full(len(self.observation_names), np.inf, dtype=np.float32)
        hi[self.observation_names.index("thetames")] = accel_range_g
        return -hi, hi

    def draw(
        self, rng: np.random.Generator, n: int, options: Mapping[str, Any] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Initial states ``(n, 8)`` and commands ``(n, 2)`` of new episodes.

        ``options`` (Gymnasium's ``reset(options=...)``) may fix ``"tilt"`` (rad) and, for
        ``track``, ``"vxref"`` (m/s) and ``"xiref"`` (rad/s) instead of drawing them.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the draws.
        n : int
            Number of episodes (robots).
        options : mapping, optional
            Values fixed instead of drawn.
        """
        opts = dict(options or {})
        allowed = {"tilt", "vxref", "xiref"} if self.name == "track" else {"tilt"}
        unknown = sorted(set(opts) - allowed)
        if unknown:
            raise GeerosInputError(
                _t(
                    "unknown reset option(s) {unknown}; allowed: {allowed}",
                    unknown=unknown,
                    allowed=sorted(allowed)
                )
            )  # fmt: skip
        tilt_max = math.radians(self.tilt_deg)
        x0 = np.zeros((n, len(STATE)))
        x0[:, 4] = rng.uniform(-tilt_max, tilt_max, n)
        cmd = np.zeros((n, 2))
        if self.name == "track":
            cmd[:, 0] = rng.uniform(-self.max_speed, self.max_speed, n)
            cmd[:, 1] = rng.uniform(-self.max_yaw_rate, self.max_yaw_rate, n)
        for key, col, limit, arr in (("tilt", 4, math.radians(self.max_tilt_deg), x0),
                                     ("vxref", 0, None, cmd), ("xiref", 1, None, cmd)):  # fmt: skip
            if key in opts:
                value = _finite(opts[key], key)
                if limit is not None and abs(value) >= limit:
                    raise GeerosInputError(
                        _t(
                            "tilt = {value} rad is beyond max_tilt_deg = {max_tilt_deg}",
                            value=value,
                            max_tilt_deg=self.max_tilt_deg
                        )
                    )  # fmt: skip
                arr[:, col] = value
        return x0, cmd

    def observe(self, rec: Mapping[str, Any], cmd: np.ndarray) -> np.ndarray:
        """Observations ``(N, n_obs)`` (float32) from one tick's record.

        Parameters
        ----------
        rec : mapping
            One tick's record of the engine (:meth:`Simulation.sense`).
        cmd : ndarray, shape (N, 2)
            The episodes' commands ``[vxref, xiref]`` (m/s, rad/s).
        """
        cols = [np.asarray(rec[k], float) for k in MEASURED]
        if self.name == "track":
            cols += [cmd[:, 0], cmd[:, 1]]
        if self.observe_state:
            cols += [np.asarray(rec[k], float) for k in STATE]
        return np.column_stack(cols).astype(np.float32)

    def reward(self, rec: Mapping[str, Any], cmd: np.ndarray, v_batt: float) -> np.ndarray:
        """Rewards ``(N,)`` for the period that starts at this tick's record (module table).

        Parameters
        ----------
        rec : mapping
            The record at the end of the period, with the applied ``V_RD``, ``V_RG``.
        cmd : ndarray, shape (N, 2)
            The episodes' commands (m/s, rad/s).
        v_batt : float
            Battery voltage, V (scales the voltage penalty).
        """
        theta_frac = np.asarray(rec["theta"]) / math.radians(self.max_tilt_deg)
        u2 = (np.asarray(rec["V_RD"]) ** 2 + np.asarray(rec["V_RG"]) ** 2) / (2 * v_batt**2)
        if self.name == "balance":
            r = 1.0 - theta_frac**2 - 0.1 * np.asarray(rec["v_m"]) ** 2 - 0.01 * u2
        else:
            ev = (np.asarray(rec["v_m"]) - cmd[:, 0]) / max(self.max_speed, 0.1)
            ex = (np.asarray(rec["xi"]) - cmd[:, 1]) / max(self.max_yaw_rate, 0.5)
            r = 1.0 - np.minimum(ev**2 + ex**2, 2.0) - 0.1 * theta_frac**2 - 0.01 * u2
        return np.asarray(r, dtype=float)

    def terminated(self, theta: np.ndarray, status: np.ndarray) -> np.ndarray:
        """Fallen: ``|theta|`` beyond ``max_tilt_deg``, on the ground or diverged.

        Parameters
        ----------
        theta : ndarray
            Tilts at the end of the period, rad.
        status : ndarray of str
            The engine's status per robot.
        """
        over = np.abs(np.asarray(theta)) > math.radians(self.max_tilt_deg)
        return np.asarray(over | (np.asarray(status) != "ok"), dtype=bool)


def as_task(task: Task | str, observe_state: bool = False) -> Task:
    """A :class:`Task` from itself or its name; ``observe_state=True`` switches it on.

    Parameters
    ----------
    task : Task or str
        A task or its name.
    observe_state : bool
        Append the true state to the observation.
    """
    if isinstance(task, Task):
        return replace(task, observe_state=True) if observe_state else task
    return Task(task, observe_state=observe_state)


def _finite(value: Any, key: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        out = math.nan
    if not math.isfinite(out):
        raise GeerosInputError(
            _t("reset option {key} = {value!r} must be a finite number", key=key, value=value)
        )  # fmt: skip
    return out


def check_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """The action as float64 voltages of ``shape``; :class:`ActionError` otherwise.

    Parameters
    ----------
    action : array_like
        The agent's action.
    shape : tuple of int
        The shape it must have.
    """
    try:
        arr = np.array(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ActionError(
            _t("the action must be voltages [V_RD, V_RG] in V, got {action!r}", action=action)
        ) from None  # fmt: skip
    if arr.shape != shape:
        raise ActionError(
            _t(
                "the action must have shape {shape} (V_RD, V_RG in V), got {shape2}",
                shape=shape,
                shape2=arr.shape
            )
        )  # fmt: skip
    if not np.isfinite(arr).all():
        raise ActionError(
            _t("the action must be finite voltages, got {arr}", arr=arr.tolist())
        )  # fmt: skip
    return arr
