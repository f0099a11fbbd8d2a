"""Augmented random search over linear policies, NumPy only (Mania, Guy and Recht 2018).

A small, honest learner for the environments of :mod:`geeros.gym`: the policy is
``u = M (obs / scale)``, ``M`` of shape ``(2, n_obs)`` in volts, each observation divided
by a fixed typical size (:data:`~geeros.gym.tasks.SCALES`; ARS V1: the paper's V2 running
normalisation drifts here, as the states a falling robot visits dominate the early
statistics). Each iteration draws ``directions`` Gaussian
perturbations ``delta``, runs ``M + nu delta`` and ``M - nu delta`` for one episode each
(all ``2 directions`` episodes at once, in one :class:`GeerosVectorEnv`: one batch engine),
keeps the ``top`` best directions by ``max(r+, r-)`` and steps
``M += alpha / (top sigma_R) sum (r+ - r-) delta`` (``sigma_R`` the standard deviation of
the kept returns). Paper: https://arxiv.org/abs/1803.07055.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from geeros.errors import GeerosInputError
from geeros.gym.tasks import SCALES, Task
from geeros.gym.vector import GeerosVectorEnv
from geeros.i18n import _t


@dataclass
class LinearPolicy:
    """``u = M (obs / scale)``, clipped to ``+-v_max`` (V).

    Attributes
    ----------
    M : ndarray, shape (2, n_obs)
        Gains, V per unit of scaled observation.
    scale : ndarray, shape (n_obs,)
        Each observation's typical size (:data:`geeros.gym.tasks.SCALES`).
    v_max : float
        Output limit, V (the battery).
    """

    M: np.ndarray
    scale: np.ndarray
    v_max: float = 7.4

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Voltages ``(..., 2)`` for observations ``(..., n_obs)``."""
        z = np.asarray(obs, float) / self.scale
        return np.clip(z @ self.M.T, -self.v_max, self.v_max)


@dataclass
class SearchResult:
    """What :func:`search` found.

    Attributes
    ----------
    policy : LinearPolicy
        The last policy.
    episodes : int
        Episodes run (``2 directions`` per iteration).
    returns : list of float
        Mean return of each iteration's episodes.
    """

    policy: LinearPolicy
    episodes: int
    returns: list[float]


def rollout(env: GeerosVectorEnv, policies: list[LinearPolicy], seed: int) -> np.ndarray:
    """One episode per robot, robot ``i`` driven by ``policies[i]``; their returns.

    A robot's return stops at its first termination or truncation (the vector env then
    resets it, which this ignores).

    Parameters
    ----------
    env : GeerosVectorEnv
        The batch environment, one robot per policy.
    policies : list of LinearPolicy
        Robot ``i`` is driven by ``policies[i]``.
    seed : int
        Seed of the episodes (draws and noise).
    """
    obs, _ = env.reset(seed=seed)
    n = env.num_envs
    total = np.zeros(n)
    alive = np.ones(n, bool)
    gains = np.stack([p.M for p in policies])
    scales = np.stack([p.scale for p in policies])
    v_max = np.array([p.v_max for p in policies])[:, None]
    for _ in range(env.max_episode_steps):
        z = np.asarray(obs, float) / scales
        u = np.clip(np.einsum("nij,nj->ni", gains, z), -v_max, v_max)
        obs, reward, term, trunc, _ = env.step(u)
        total += np.where(alive, reward, 0.0)
        alive &= ~(term | trunc)
        if not alive.any():
            break
    return total


def search(task: Task | str = "balance", iterations: int = 30, directions: int = 8,
           top: int = 4, alpha: float = 1.0, nu: float = 0.5, episode_steps: int = 500,
           seed: int = 0, target: float | None = None,
           **env_options: Any) -> SearchResult:  # fmt: skip
    """Augmented random search (V2-t) of a linear policy for one task.

    Parameters
    ----------
    task : Task or {"balance", "track"}
        The problem.
    iterations : int
        Most iterations (each runs ``2 directions`` episodes).
    directions, top : int
        Perturbations drawn per iteration, and how many of the best are kept.
    alpha, nu : float
        Step size and perturbation size (V per standard deviation).
    episode_steps : int
        Episode length, steps of 10 ms.
    seed : int
        Seeds the perturbations and the episodes (reproducible).
    target : float, optional
        Stop once an iteration's mean return reaches it.
    **env_options : Any
        Passed to :class:`GeerosVectorEnv` (``params``, ``sensors``...).

    Returns
    -------
    SearchResult
        The policy, the episodes run and the returns.

    Raises
    ------
    GeerosInputError
        A non-positive count or size, or ``top > directions``.
    """
    for key, value in (("iterations", iterations), ("directions", directions), ("top", top),
                       ("episode_steps", episode_steps)):  # fmt: skip
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise GeerosInputError(
                _t("{key} = {value!r} must be a positive integer", key=key, value=value)
            )  # fmt: skip
    if top > directions:
        raise GeerosInputError(
            _t(
                "top = {top} must not exceed directions = {directions}",
                top=top,
                directions=directions
            )
        )  # fmt: skip
    for key, fvalue in (("alpha", alpha), ("nu", nu)):
        if not (math.isfinite(fvalue) and fvalue > 0):
            raise GeerosInputError(
                _t("{key} = {fvalue!r} must be a positive number", key=key, fvalue=fvalue)
            )  # fmt: skip
    env = GeerosVectorEnv(2 * directions, task, max_episode_steps=episode_steps, **env_options)
    scale = np.array([SCALES[name] for name in env.task.observation_names])
    rng = np.random.default_rng(seed)
    M = np.zeros((2, len(scale)))
    returns: list[float] = []
    episodes = 0
    for it in range(iterations):
        deltas = rng.standard_normal((directions, 2, len(scale)))
        policies = [LinearPolicy(M + sign * nu * d, scale, env.v_batt)
                    for d in deltas for sign in (1.0, -1.0)]  # fmt: skip
        r = rollout(env, policies, seed=seed * 100_003 + it)
        episodes += 2 * directions
        r_plus, r_minus = r[0::2], r[1::2]
        returns.append(float(r.mean()))
        best = np.argsort(-np.maximum(r_plus, r_minus))[:top]
        sigma = float(np.std(np.concatenate([r_plus[best], r_minus[best]]))) or 1.0
        step = np.tensordot(r_plus[best] - r_minus[best], deltas[best], axes=1)
        M = M + alpha / (top * sigma) * step
        if target is not None and returns[-1] >= target:
            break
    return SearchResult(LinearPolicy(M, scale, env.v_batt), episodes, returns)
