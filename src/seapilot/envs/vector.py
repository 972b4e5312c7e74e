"""``N`` ships in one Gymnasium ``VectorEnv``, stepped by one compiled call.

:class:`HeadingVectorEnv` is ``N`` copies of :class:`~seapilot.envs.heading.HeadingEnv`
advanced together: one call of :func:`seapilot.sim.stepper.step` (the engine's stage
function, for the scenario's plant) steps every ship,
the observations and rewards one more (:func:`~seapilot.envs.outcome.outcome_kernel`),
the same calls as a single environment's on arrays of ``N``.  Each episode's wave
excitation is synthesised once, at its reset, for all the episodes that start at that
step together (:func:`seapilot.studies.runner.realise_disturbance`, the runner's
synthesis), so the per-step cost does not include any wave synthesis.

Autoreset: Gymnasium 1.x ``NEXT_STEP`` mode (``metadata["autoreset_mode"]``), as
``SyncVectorEnv`` does by default.  The step on which sub-environment ``i`` terminates or
is truncated returns its last observation and reward; on the next step its action is
ignored, it is reset (a new episode whose seed is drawn from its own generator, as a
single environment's ``reset()`` draws it), and that step returns the first observation
of the new episode with reward 0, ``terminated = truncated = False`` and
``info["seed"]`` (masked by ``info["_seed"]``).

Seeding: ``reset(seed=k)`` seeds sub-environment ``i`` with ``k + i`` (a list gives one
seed each), as ``SyncVectorEnv`` does; sub-environment ``i`` then equals a
:class:`~seapilot.envs.heading.HeadingEnv` reset with the same seed, step for step, and
its first episode's sea is that of ``seapilot.simulate(..., seed=k + i)``.

Examples
--------
>>> envs = HeadingVectorEnv(4, overrides={"simulation": {"duration_s": 1.0}})
>>> obs, info = envs.reset(seed=0)
>>> obs.shape, info["seed"].tolist()
((4, 5), [0, 1, 2, 3])
>>> obs, reward, terminated, truncated, info = envs.step(np.zeros((4, 1)))
>>> reward.shape, bool(terminated.any())
((4,), False)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..control.policy import PolicyController, check_actions
from ..errors import ConfigError
from .task import HeadingTask, check_seed, episode_seed

__all__ = ["HeadingVectorEnv"]


class HeadingVectorEnv(VectorEnv):
    """``num_envs`` ships of one scenario, stepped together (see the module).

    Parameters
    ----------
    num_envs : int
        Number of sub-environments (ships).
    scenario : str, Path or Scenario
        As :class:`~seapilot.envs.heading.HeadingEnv`.
    task : {"keeping", "changing"}
        Course keeping or course changing.
    overrides, heading_limit_deg, heading_scale_deg, rudder_rate_weight
        As :class:`~seapilot.envs.heading.HeadingEnv`.
    render_mode : None
        Not supported (render a single environment).

    Examples
    --------
    >>> HeadingVectorEnv(8).metadata["autoreset_mode"].name
    'NEXT_STEP'
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, scenario="liu2019", task: str = "keeping",
                 overrides: dict | None = None, heading_limit_deg: float = 30.0,
                 heading_scale_deg: float = 1.0, rudder_rate_weight: float = 1.0,
                 render_mode: str | None = None) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) \
                or not 1 <= num_envs <= 1_000_000:
            raise ConfigError("num_envs", f"must be an integer in [1, 1000000], got "
                                          f"{num_envs!r}")
        if render_mode is not None:
            raise ConfigError("render_mode", "must be None for the vector environment "
                                             "(render a single one)")
        self.task = HeadingTask.build(scenario, task, overrides, heading_limit_deg,
                                      heading_scale_deg, rudder_rate_weight)
        self.num_envs = n = int(num_envs)
        self.render_mode = None
        low, high = self.task.spec.bounds()
        self.single_observation_space = gym.spaces.Box(low, high, dtype=np.float64)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._x = self.task.initial_state(n)
        self._delta = np.zeros(n)
        self._k = np.zeros(n, dtype=np.int64)
        self._seeds = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._moments = None
        self._sensor_h = None
        self._sensor_r = None

    @property
    def observation_spec(self):
        """The :class:`~seapilot.control.policy.ObservationSpec` of the observations."""
        return self.task.spec

    def policy_controller(self, policy, **kwargs) -> PolicyController:
        """``policy`` as a controller with this environment's observation and action.

        Parameters
        ----------
        policy : callable or object with ``predict``
            As :class:`~seapilot.control.policy.PolicyController`.
        **kwargs
            Passed on (``batched``, ``name``).
        """
        return PolicyController(policy, self.task.spec, **kwargs)

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i] = seeding.np_random(None)[0]
        return self._rngs[i]

    def _start(self, idx: np.ndarray, seeds: list[int]) -> None:
        """Start new episodes in sub-environments ``idx`` (their seas realised together)."""
        episodes = self.task.realise(seeds)
        n = self.num_envs
        if self._moments is None:
            self._moments = np.zeros((n, *episodes.moments_Nm.shape[1:]))
            if episodes.heading_error_rad is not None:
                self._sensor_h = np.zeros((n, self.task.n_steps + 1))
                self._sensor_r = np.zeros((n, self.task.n_steps + 1))
        self._moments[idx] = episodes.moments_Nm
        if self._sensor_h is not None:
            self._sensor_h[idx] = episodes.heading_error_rad
            self._sensor_r[idx] = episodes.yaw_rate_error_rad_s
        self._x[:, idx] = self.task.initial_state(idx.size)
        self._delta[idx] = 0.0
        self._k[idx] = 0
        self._seeds[idx] = seeds

    def _observe(self) -> np.ndarray:
        ir, ip = self.task.yaw_rows
        return self.task.outcome(self._x[ir], self._x[ip], self._delta, self._delta, self._k,
                                 self._sensor_h, self._sensor_r, with_reward=False)[0]

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode in every sub-environment.

        Parameters
        ----------
        seed : int or list, optional
            ``k`` seeds sub-environment ``i`` with ``k + i``; a list gives each its seed
            (None: drawn from its generator).  Seeds are integers in
            ``[0, MAX_EPISODE_SEED]`` (:func:`~seapilot.envs.task.check_seed`).
        options : dict, optional
            Not used.

        Returns
        -------
        observations : ndarray, shape (num_envs, 5)
        infos : dict
            ``seed``: each episode's seed (with the mask ``_seed``).
        """
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, list | tuple | np.ndarray):
            if len(seed) != n:
                raise ConfigError("seed", f"must be an integer or a list of {n} seeds, got "
                                          f"{len(seed)}")
            seeds = [check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]
        else:
            first = check_seed(seed, "seed", n)
            seeds = [first + i for i in range(n)]
            self._np_random, self._np_random_seed = seeding.np_random(first)
        chosen = []
        for i, s in enumerate(seeds):
            if s is not None:
                self._rngs[i] = seeding.np_random(s)[0]
                chosen.append(s)
            else:
                chosen.append(episode_seed(self._rng(i)))
        self._start(np.arange(n), chosen)
        self._autoreset[:] = False
        return self._observe(), {"seed": self._seeds.copy(), "_seed": np.ones(n, dtype=bool)}

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every ship one step (autoreset ``NEXT_STEP``; see the module).

        Parameters
        ----------
        actions : array_like, shape (num_envs, 1)
            Rudder commands as fractions of the rudder limit, in ``[-1, 1]`` (those of
            sub-environments being reset are ignored).

        Returns
        -------
        observations, rewards, terminations, truncations, infos

        Raises
        ------
        ConfigError
            For actions of the wrong shape, not finite or outside ``[-1, 1]``.
        """
        if self._moments is None:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        resetting = self._autoreset
        active = ~resetting
        # An element of action_space, as Gymnasium asks: real numbers of shape (n, 1).
        a = check_actions(actions, (n, 1), "actions", strict=True, ignore=resetting)
        before = self._delta.copy()
        self.task.step(self._x, self._delta, self.task.spec.command(a[:, 0]), self._moments,
                       self._k, active)
        infos: dict[str, Any] = {}
        if resetting.any():
            # New episodes start at rest (delta = before = 0): their outcome is the first
            # observation; reward and ends are set below.
            idx = np.flatnonzero(resetting)
            self._start(idx, [episode_seed(self._rng(int(i))) for i in idx])
            before[idx] = 0.0
            infos = {"seed": self._seeds.copy(), "_seed": resetting.copy()}
        ir, ip = self.task.yaw_rows
        obs, reward, terminated, truncated = self.task.outcome(
            self._x[ir], self._x[ip], self._delta, before, self._k, self._sensor_h,
            self._sensor_r)
        if resetting.any():
            reward[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, infos
