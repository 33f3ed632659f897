"""RaceVectorEnv: N cars, each on its own track, stepped in one call; what
``gymnasium.make_vec("racer/Race-v0", num_envs=N)`` returns. It behaves as gymnasium's
``SyncVectorEnv`` of N RaceEnvs does (a test holds the two equal in every autoreset mode),
without the N Env objects and their wrappers."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from racer.car.params import OBS_SIZE, CarParams
from racer.env.race import (
    TRAIN_START,
    TRAIN_TRACKS,
    EnvArgumentError,
    Race,
    ResetNeeded,
    action_space,
    check_arguments,
    frame_renderer,
    observation_space,
    track_choice,
    whole,
)
from racer.errors import ActionError
from racer.track import Track
from racer.world import EPISODE_TICKS, TICKS_PER_SECOND, World, as_actions

AUTORESET_MODES = {**{mode.value: mode for mode in AutoresetMode},
                   **{mode.name.lower(): mode for mode in AutoresetMode}}
"""What autoreset_mode takes: an AutoresetMode, its value (SyncVectorEnv's "NextStep") or its
name in lower case ("next_step")."""


class RaceVectorEnv(VectorEnv):
    """N independent :class:`racer.env.RaceEnv` races, each car on its own track, stepped
    in one call: actions (N, 2) -> observations (N, 6) float32, rewards (N,) float64,
    terminations and truncations (N,) bool, infos (RaceEnv's keys as (N,) arrays, each
    with its ``_key`` mask).

    Arguments are RaceEnv's, plus:

    - ``num_envs``: N.
    - ``autoreset_mode``: an ``AutoresetMode`` or its value, as SyncVectorEnv takes it
      (``gymnasium.make_vec`` passes it as a plain keyword here: gymnasium refuses
      ``vector_kwargs`` for a vector entry point), in ``metadata["autoreset_mode"]``.
      ``NEXT_STEP`` (default): the step after sub-env i ends resets it (a track from the
      training set unless ``track`` is fixed) and returns its first observation with reward
      0 and terminated, truncated False; its action is ignored. ``SAME_STEP``: the step
      that ends it resets it and returns the new first observation, the last one in
      ``infos["final_obs"][i]`` and its info in ``infos["final_info"]``. ``DISABLED``: a
      step with an ended sub-env raises ResetNeeded: reset it with ``reset_mask``.
    - ``max_episode_steps``: what ``make_vec`` passes from the spec (1200); a ``max_ticks``
      longer than it raises (``gymnasium.make`` would cut such an episode at the TimeLimit
      silently): give both.

    ``wrappers=`` wraps Env objects, and these sub-envs are rows of arrays, not Envs:
    gymnasium refuses it here; for per-env wrappers use ``vectorization_mode="sync"``
    (a SyncVectorEnv of RaceEnvs), or wrap this env with ``gymnasium.wrappers.vector``.

    ``reset(seed=s)`` seeds sub-env i with ``s + i`` (a list: one seed each), as
    SyncVectorEnv does; ``options``: RaceEnv's track options (every reset sub-env races
    that track) and ``reset_mask`` (N,) bool, to reset only those sub-envs.
    ``render_mode="rgb_array"``: ``render()`` returns N frames (400, 640, 3) uint8.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": TICKS_PER_SECOND,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, reward: str = "checkpoints",
                 track: str | Track | None = None, max_ticks: int = EPISODE_TICKS,
                 render_mode: str | None = None, car: CarParams | None = None, *,
                 crash_penalty: float = 0.0, num_tracks: int = TRAIN_TRACKS,
                 start_track: int = TRAIN_START,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None) -> None:
        self.num_envs = whole(num_envs, "num_envs", 1)
        tracks, fixed, params = check_arguments(
            reward, track, max_ticks, render_mode, self.metadata["render_modes"], car,
            crash_penalty, num_tracks, start_track)
        mode = AUTORESET_MODES.get(getattr(autoreset_mode, "value", str(autoreset_mode)))
        if mode is None:
            raise EnvArgumentError(f"autoreset_mode = {autoreset_mode!r}; allowed: an "
                                   f"AutoresetMode or one of {', '.join(AUTORESET_MODES)}")
        if max_episode_steps is not None:
            whole(max_episode_steps, "max_episode_steps", 1)
            if max_ticks > max_episode_steps:
                raise EnvArgumentError(
                    f"max_ticks = {max_ticks} is longer than max_episode_steps = "
                    f"{max_episode_steps}, the time limit make_vec passes from the spec; "
                    f"allowed: give max_episode_steps={max_ticks} as well")
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.reward_kind = reward
        self.max_ticks = int(max_ticks)
        self.car = params
        self.tracks = tracks
        self.races = [Race(reward, tracks, fixed, self.max_ticks, params, float(crash_penalty))
                      for _ in range(self.num_envs)]
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._obs = np.zeros((self.num_envs, OBS_SIZE), dtype=np.float32)  # (N, 6)
        self._ended = np.zeros(self.num_envs, dtype=bool)  # (N,) ended, not reset since
        self._renderer: Any = None

    @property
    def worlds(self) -> list[World | None]:
        """The World of each sub-env (None before the first reset)."""
        return [race.world for race in self.races]

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        options = dict(options or {})
        mask = np.ones(n, dtype=bool)
        if "reset_mask" in options:
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (n,) or mask.dtype != bool:
                raise EnvArgumentError(f"reset options: reset_mask of shape {mask.shape} and "
                                       f"dtype {mask.dtype}; allowed: ({n},) bool")
        choice = track_choice(options)
        if seed is None or isinstance(seed, int | np.integer):
            super().reset(seed=None if seed is None else int(seed))
            seeds = [None] * n if seed is None else [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise EnvArgumentError(f"seed: {len(seeds)} seeds; allowed: None, an int or "
                                       f"{n} seeds, one a sub-env")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask).tolist():
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
            self._obs[i], info = self.races[i].reset(self._rng(i), choice)
            infos = self._add_info(infos, info, i)
        self._ended[mask] = False
        return self._obs.copy(), infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        n, mode = self.num_envs, self.autoreset_mode
        actions = as_actions(actions, (n, 2), "actions")
        finite = np.isfinite(actions).all(axis=1)
        if not finite.all():
            row = int(np.argmin(finite))
            raise ActionError(f"actions: row {row} is {actions[row].tolist()}; steer and "
                              "throttle must be finite numbers")
        if mode == AutoresetMode.DISABLED and self._ended.any():
            raise ResetNeeded(f"sub-envs {np.flatnonzero(self._ended).tolist()} have ended "
                              "and autoreset_mode is disabled: reset them "
                              "(reset(options={'reset_mask': mask})) before step()")
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: dict[str, Any] = {}
        for i, race in enumerate(self.races):
            if mode == AutoresetMode.NEXT_STEP and self._ended[i]:
                self._obs[i], info = race.reset(self._rng(i))
            else:
                self._obs[i], rewards[i], terminated[i], truncated[i], info = race.step(
                    actions[i])
                if mode == AutoresetMode.SAME_STEP and (terminated[i] or truncated[i]):
                    final = {"final_obs": self._obs[i].copy(), "final_info": info}
                    infos = self._add_info(infos, final, i)
                    self._obs[i], info = race.reset(self._rng(i))
            infos = self._add_info(infos, info, i)
        if mode != AutoresetMode.SAME_STEP:
            self._ended = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """``"rgb_array"``: one frame (400, 640, 3) uint8 per sub-env; else None."""
        if self.render_mode is None:
            return None
        if any(world is None for world in self.worlds):
            raise ResetNeeded("call reset() before render()")
        if self._renderer is None:
            self._renderer = frame_renderer(visible=False, slots=self.num_envs)
        return tuple(self._renderer.frame(world, slot=i)
                     for i, world in enumerate(self.worlds))

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i] = seeding.np_random()[0]
        return self._rngs[i]
