"""One simulated Geeros as a Gymnasium environment (the task definitions: :mod:`.tasks`)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from geeros.gym.tasks import STATE, Task, as_task, check_action
from geeros.i18n import _t
from geeros.params import ParameterSet, preset
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.engine import SimConfig, Simulation
from geeros.sim.sensors import SensorConfig

#: Longest episode the engine is configured for, s (Gymnasium's TimeLimit ends them first).
_HORIZON_S = 3600.0


def make_config(params: ParameterSet | None, sensors: SensorConfig | None,
                actuators: ActuatorConfig | None, n: int) -> SimConfig:  # fmt: skip
    """The engine configuration the environments run: the robot released at once
    (``start="immediate"``), its program's estimator running, commands from the agent.

    Parameters
    ----------
    params : ParameterSet or None
        The robot (default :func:`geeros.params.preset`).
    sensors : SensorConfig or None
        Sensor effects (default realistic).
    actuators : ActuatorConfig or None
        Actuator effects (default Geeros.py's drive).
    n : int
        Number of robots.
    """
    return SimConfig(
        params=params if params is not None else preset(),
        n=n,
        duration=_HORIZON_S,
        sensors=sensors if sensors is not None else SensorConfig(),
        actuators=actuators if actuators is not None else ActuatorConfig(),
        start="immediate",
        command_timeout=None,
        name="gym",
    )


class GeerosEnv(gym.Env[np.ndarray, np.ndarray]):
    """The simulated robot under an agent's voltages (one robot; see the package docstring).

    Parameters
    ----------
    task : Task or {"balance", "track"}
        What is rewarded and when the episode ends.
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns the side view as an ``(H, W, 3)`` image.
    params : ParameterSet, optional
        The robot (default :func:`geeros.params.preset`).
    sensors, actuators : SensorConfig, ActuatorConfig, optional
        Sensor and actuator effects (default: realistic sensors, Geeros.py's drive).
    observe_state : bool
        Append the true state to the observation.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}  # noqa: RUF012

    def __init__(self, task: Task | str = "balance", render_mode: str | None = None,
                 params: ParameterSet | None = None, sensors: SensorConfig | None = None,
                 actuators: ActuatorConfig | None = None,
                 observe_state: bool = False) -> None:  # fmt: skip
        from geeros.errors import GeerosInputError

        if render_mode not in (None, "rgb_array"):
            raise GeerosInputError(
                _t(
                    "render_mode = {render_mode!r}: use None or 'rgb_array'",
                    render_mode=render_mode
                )
            )  # fmt: skip
        self.task = as_task(task, observe_state)
        self.render_mode = render_mode
        self.config = make_config(params, sensors, actuators, 1)
        self.v_batt = self.config.actuators.v_batt
        lo, hi = self.task.observation_bounds(self.config.sensors.accel_range_g)
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = spaces.Box(-self.v_batt, self.v_batt, shape=(2,), dtype=np.float32)
        self.sim: Simulation | None = None
        self._tick: dict[str, Any] = {}
        self._cmd = np.zeros((1, 2))
        self._view: Any = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode: the tilt (and command) drawn, the robot held still and released.

        Parameters
        ----------
        seed : int, optional
            Seeds the draws and, as the engine's ``seed``, the sensors' noise streams.
        options : dict, optional
            ``"tilt"`` (rad), and for ``track`` ``"vxref"`` (m/s), ``"xiref"`` (rad/s):
            fixed instead of drawn.

        Returns
        -------
        observation : ndarray
            What the robot measures at ``t = 0``.
        info : dict
            ``state`` (the true state), ``t`` (s).
        """
        super().reset(seed=seed)
        engine_seed = seed if seed is not None else int(self.np_random.integers(2**31))
        x0, self._cmd = self.task.draw(self.np_random, 1, options)
        self.sim = Simulation(self.config.with_overrides(x0=x0[0], seed=engine_seed))
        self._tick = self.sim.sense()
        return self.task.observe(self._tick, self._cmd)[0], self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply ``[V_RD, V_RG]`` (V) for one 10 ms period.

        Parameters
        ----------
        action : array_like, shape (2,)
            Voltages ``[V_RD, V_RG]``, V.

        Raises
        ------
        ActionError
            The action is not two finite numbers.
        """
        if self.sim is None:
            from gymnasium.error import ResetNeeded

            from geeros.i18n import _t

            raise ResetNeeded(_t("call reset() before step()"))
        u = check_action(action, (2,))
        rec = self.sim.step(u=u)
        self._tick = self.sim.sense()
        obs = self.task.observe(self._tick, self._cmd)[0]
        applied = {"V_RD": rec["V_RD"], "V_RG": rec["V_RG"]}
        reward = float(self.task.reward({**self._tick, **applied}, self._cmd, self.v_batt)[0])
        terminated = bool(self.task.terminated(self._tick["theta"], self.sim.status)[0])
        return obs, reward, terminated, False, self._info()

    def _info(self) -> dict[str, Any]:
        return {
            "state": np.array([self._tick[k][0] for k in STATE]),
            "t": float(self._tick["t"]),
            "command": self._cmd[0].copy(),
        }

    def render(self) -> np.ndarray | None:
        """The side view of the robot now (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode != "rgb_array" or not self._tick:
            return None
        if self._view is None:
            from geeros.report.animation import SideView

            p = self.config.params
            p0 = p if isinstance(p, ParameterSet) else p[0]
            self._view = SideView(p0.R, p0.a)
        R = self._view.R
        tm = float(self._tick["theta_m"][0])
        return self._view.frame(s=R * tm, theta=float(self._tick["theta"][0]), theta_m=tm)

    def close(self) -> None:
        """Free the renderer."""
        self._view = None
