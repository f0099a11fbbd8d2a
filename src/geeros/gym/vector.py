"""N simulated robots in one batch :class:`~geeros.sim.engine.Simulation`, as a Gymnasium
vector environment (one engine step advances every robot: no process per robot)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from geeros.errors import GeerosInputError
from geeros.gym.envs import make_config
from geeros.gym.tasks import STATE, Task, as_task, check_action
from geeros.i18n import _t
from geeros.params import ParameterSet
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.engine import Simulation
from geeros.sim.sensors import SensorConfig


class GeerosVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` robots stepped together by the batch engine.

    Autoreset is Gymnasium's default, next-step: the step after a robot's episode ends,
    its action is ignored, it is put down by hand at a new drawn state
    (:meth:`Simulation.place`, its program restarted) and that step returns its first
    observation with reward 0. Each robot keeps its noise stream across episodes;
    :meth:`reset` with a seed starts them all again (robot ``i`` uses the engine's child
    stream ``i`` of that seed).

    Parameters
    ----------
    num_envs : int
        Number of robots.
    task : Task or {"balance", "track"}
        As :class:`~geeros.gym.envs.GeerosEnv`.
    max_episode_steps : int
        Episodes are truncated after this many 10 ms steps.
    params : ParameterSet, optional
        The robot (shared).
    sensors, actuators : SensorConfig, ActuatorConfig, optional
        Sensor and actuator effects.
    observe_state : bool
        Append the true state to the observation.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012  (Gymnasium declares it so)
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(self, num_envs: int = 1, task: Task | str = "balance",
                 max_episode_steps: int = 500, params: ParameterSet | None = None,
                 sensors: SensorConfig | None = None, actuators: ActuatorConfig | None = None,
                 observe_state: bool = False) -> None:  # fmt: skip
        for key, value in (("num_envs", num_envs), ("max_episode_steps", max_episode_steps)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise GeerosInputError(
                    _t("{key} = {value!r} must be a positive integer", key=key, value=value)
                )  # fmt: skip
        self.num_envs = num_envs
        self.task = as_task(task, observe_state)
        self.max_episode_steps = max_episode_steps
        self.config = make_config(params, sensors, actuators, num_envs)
        self.v_batt = self.config.actuators.v_batt
        lo, hi = self.task.observation_bounds(self.config.sensors.accel_range_g)
        self.single_observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.single_action_space = spaces.Box(-self.v_batt, self.v_batt, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.sim: Simulation | None = None
        self._cmd = np.zeros((num_envs, 2))
        self._steps = np.zeros(num_envs, int)
        self._autoreset = np.zeros(num_envs, bool)
        self._tick: dict[str, Any] = {}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Every robot at a new drawn state; ``seed`` seeds the draws and the noise.

        Parameters
        ----------
        seed : int, optional
            Seeds the draws and the engine's noise streams.
        options : dict, optional
            As :meth:`GeerosEnv.reset`, for every robot.
        """
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        rng = self.np_random
        engine_seed = seed if seed is not None else int(rng.integers(2**31))
        x0, self._cmd = self.task.draw(rng, self.num_envs, options)
        self.sim = Simulation(self.config.with_overrides(x0=x0, seed=engine_seed))
        self._steps[:] = 0
        self._autoreset[:] = False
        self._tick = self.sim.sense()
        return self.task.observe(self._tick, self._cmd), self._info()

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:  # fmt: skip
        """Apply ``actions`` ``(num_envs, 2)`` (V) for one period (robots being reset: 0 V).

        Parameters
        ----------
        actions : array_like, shape (num_envs, 2)
            Voltages ``[V_RD, V_RG]`` per robot, V.

        Raises
        ------
        ActionError
            Actions of another shape, or not finite.
        """
        if self.sim is None:
            from gymnasium.error import ResetNeeded

            raise ResetNeeded(_t("call reset() before step()"))
        u = check_action(actions, (self.num_envs, 2))
        again = self._autoreset.copy()
        u[again] = 0.0
        rec = self.sim.step(u=u)
        if again.any():
            x0, cmd = self.task.draw(self.np_random, self.num_envs)
            self.sim.place(again, x0)
            self._cmd[again] = cmd[again]
            self._steps[again] = 0
        self._tick = self.sim.sense()
        self._steps[~again] += 1
        obs = self.task.observe(self._tick, self._cmd)
        applied = {"V_RD": rec["V_RD"], "V_RG": rec["V_RG"]}
        rewards = self.task.reward({**self._tick, **applied}, self._cmd, self.v_batt)
        terminated = self.task.terminated(self._tick["theta"], self.sim.status)
        truncated = (self._steps >= self.max_episode_steps) & ~terminated
        rewards[again] = 0.0
        terminated[again] = False
        truncated[again] = False
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, self._info()

    def _info(self) -> dict[str, Any]:
        return {
            "state": np.column_stack([self._tick[k] for k in STATE]),
            "t": np.full(self.num_envs, float(self._tick["t"])),
            "command": self._cmd.copy(),
        }
