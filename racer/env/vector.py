"""RaceVectorEnv: N cars, each on its own track, all in one World over the N tracks and
stepped in one compiled call; what ``gymnasium.make_vec("racer/Race-v0", num_envs=N)``
returns. It behaves as gymnasium's ``SyncVectorEnv`` of N RaceEnvs does (a test holds the
two equal in every autoreset mode), without the N Env objects, their wrappers and their N
Worlds: a sub-env's reset puts its car back on the start of its own track, or of a new one,
while the others race on (``World.reset_tracks``). A step's rewards, ends and infos come
from one compiled pass over the sub-envs (racer.env.batch), in fresh arrays every step."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from racer.car.params import CarParams
from racer.config import MAX_CARS
from racer.env import batch
from racer.env.batch import CentreLines, batched, car_infos, new_rows, step_infos
from racer.env.race import (
    TRAIN_START,
    TRAIN_TRACKS,
    EnvArgumentError,
    ResetNeeded,
    action_space,
    check_arguments,
    frame_renderer,
    observation_space,
    shown,
    track_choice,
    whole,
)
from racer.errors import ActionError
from racer.reward import REWARDS
from racer.track import Track, generate_track
from racer.world import EPISODE_TICKS, TICKS_PER_SECOND, TrackView, World, as_actions

AUTORESET_MODES = {**{mode.value: mode for mode in AutoresetMode},
                   **{mode.name.lower(): mode for mode in AutoresetMode}}
"""What autoreset_mode takes: an AutoresetMode, its value (SyncVectorEnv's "NextStep") or its
name in lower case ("next_step")."""
MAX_ENVS = MAX_CARS
"""The most sub-envs (num_envs) one RaceVectorEnv holds, as many cars as a multi-car env
drives: 10,000 took 2.2 GB and 18 s to reset and step once on a busy core; 100,000 took
over 12 GB before their first reset ended (and end in numba's SystemError where memory
allows)."""
_MODES = {AutoresetMode.NEXT_STEP: batch.NEXT_STEP, AutoresetMode.SAME_STEP: batch.SAME_STEP,
          AutoresetMode.DISABLED: batch.DISABLED}


class RaceVectorEnv(VectorEnv):
    """N independent :class:`racer.env.RaceEnv` races, each car on its own track, stepped
    in one call: actions (N, 2) -> observations (N, 6) float32, rewards (N,) float64,
    terminations and truncations (N,) bool, infos (RaceEnv's keys as (N,) arrays, each
    with its ``_key`` mask). The N cars are car i of one World over the N tracks
    (``world``; ``worlds[i]``: sub-env i's race as a World of its own track shows it).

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
    that track) and ``reset_mask`` (N,) bool, to reset only those sub-envs; an all-False
    mask resets none and returns the observations as they are (after a first reset;
    gymnasium's SyncVectorEnv raises ValueError instead), so a loop may pass
    ``terminated | truncated`` every step.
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
        if self.num_envs > MAX_ENVS:  # before anything is built
            raise EnvArgumentError(f"num_envs = {self.num_envs:,}; allowed: a whole number "
                                   f"from 1 to {MAX_ENVS:,}")
        tracks, fixed, params = check_arguments(
            reward, track, max_ticks, render_mode, self.metadata["render_modes"], car,
            crash_penalty, num_tracks, start_track)
        key = getattr(autoreset_mode, "value", autoreset_mode)
        mode = AUTORESET_MODES.get(key) if isinstance(key, str) else None
        if mode is None:
            raise EnvArgumentError(f"autoreset_mode = {shown(autoreset_mode)}; allowed: an "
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
        self.fixed_track = fixed
        self.crash_penalty = float(crash_penalty)
        self.world: World | None = None
        """The World of every sub-env's car (car i, alone on track i); None before the first
        reset."""
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds = np.zeros(self.num_envs, dtype=np.int64)  # (N,) of each one's track
        """The seed of the track each sub-env races: int64, or object where one has none."""
        self._generated: list[int | None] = [None] * self.num_envs  # its seed, if generated
        self._kernels = batch.KERNELS  # the step pass: compiled, or numpy without numba
        self._lines = (CentreLines(self.num_envs, self._kernels) if reward == "progress"
                       else None)
        self._position = np.zeros(self.num_envs)  # (N,) px along the line (progress)
        self._progress = np.zeros(self.num_envs)  # (N,) px gained this step (progress)
        self._started = np.zeros(self.num_envs, dtype=bool)  # (N,) reset at least once
        self._ended = np.zeros(self.num_envs, dtype=bool)  # (N,) ended, not reset since
        # What step() reads from the World only at resets: (batch.K, batch.BEGUN) rows.
        self._per_env = np.ones((2, self.num_envs), dtype=np.int64)
        self._restarts = np.zeros(self.num_envs, dtype=np.int64)  # the step pass's list
        self._ready = False  # every sub-env reset at least once
        self._any_ended = False  # some sub-env ended, not reset since (DISABLED's check)
        self._shape = (self.num_envs, 2)
        self._mode = _MODES[mode]
        self._kind = REWARDS.index(reward)
        self._top_speed = float(params.top_speed)
        self._renderer: Any = None

    @property
    def worlds(self) -> list[TrackView | None]:
        """Each sub-env's race as a World of its own track would show it (None before its
        first reset): ``world.track_view(i)``."""
        return [self.world.track_view(i) if started else None
                for i, started in enumerate(self._started.tolist())]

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
        envs = np.flatnonzero(mask)
        if len(envs) == 0:  # nothing to reset: where every sub-env is now
            if self.world is None:
                raise ResetNeeded("reset options: reset_mask is all False before the first "
                                  "reset(), so there is no observation to return; allowed: "
                                  "at least one True the first time")
            return self.world.observe(), batched(
                self._infos(envs, np.zeros(0, dtype=np.int64)), envs, n)
        for i in envs.tolist():
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        obs = self._restart(envs, choice)
        self._ended[mask] = False
        self._any_ended = bool(self._ended.any())
        infos = self._infos(envs, np.zeros(len(envs), dtype=np.int64))
        return obs, batched(infos, None if len(envs) == n else envs, n)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        n, kernels = self.num_envs, self._kernels
        if not (type(actions) is np.ndarray and actions.shape == self._shape
                and actions.dtype.kind in "biuf"):  # else what as_actions takes, or raises
            actions = as_actions(actions, self._shape, "actions")
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        row = kernels.first_bad_row(actions)
        if row >= 0:
            raise ActionError(f"actions: row {row} is {actions[row].tolist()}; steer and "
                              "throttle must be finite numbers")
        if self._any_ended and self._mode == batch.DISABLED:
            raise ResetNeeded(f"sub-envs {np.flatnonzero(self._ended).tolist()} have ended "
                              "and autoreset_mode is disabled: reset them "
                              "(reset(options={'reset_mask': mask})) before step()")
        if not self._ready:
            raise ResetNeeded("call reset() before step()")
        # NEXT_STEP: an ended sub-env resets now instead of stepping (its action ignored);
        # its car steps with the others (one call for all), and that step is thrown away.
        w = self.world
        result = w.step(actions)
        if self._lines is not None:
            self._lines.step(w.x, w.y, self._position, self._progress)
        ints, floats, flags = new_rows(n)
        restarts, ended, finished = kernels.step_rows(
            result.gained, result.crashed, result.obs, w.alive, w.score, w.x, w.y, w.angle,
            w.speed, w.tick, self._per_env, self._ended, self._progress, self._mode,
            self._kind, self.max_ticks, self.crash_penalty, self._top_speed, self._restarts,
            ints, floats, flags)
        self._any_ended = ended > 0
        obs, finals = result.obs, None
        if restarts:
            restart = self._restarts[:restarts].copy()
            if self._mode == batch.SAME_STEP:
                last = step_infos(ints, floats, flags, self._seeds, finished)
                finals = self._finals(restart, obs, last)
            obs = self._restart(restart, None)
            kernels.restart_rows(restart, w.tick, w.alive, w.score, w.x, w.y, w.angle,
                                 w.speed, self._per_env, ints, floats, flags)
        infos = step_infos(ints, floats, flags, self._seeds, finished)
        if finals is not None:
            infos = {**finals, **infos}
        return (obs, floats[batch.REWARD], flags[batch.TERMINATED], flags[batch.TRUNCATED],
                infos)

    def _finals(self, restart: np.ndarray, obs: np.ndarray,
                infos: dict[str, Any]) -> dict[str, Any]:
        """SAME_STEP's infos of the sub-envs ``restart`` that ended this step: their last
        observations and infos (``infos``: this step's before they reset)."""
        n = self.num_envs
        final_obs = np.full(n, None, dtype=object)
        final_obs[restart] = list(obs[restart])
        ended = np.zeros(n, dtype=bool)
        ended[restart] = True
        final = batched({key: infos[key][restart] for key in batch.INFO_KEYS}, restart, n)
        return {"final_obs": final_obs, "_final_obs": ended, "final_info": final,
                "_final_info": ended.copy()}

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

    def _choose(self, i: int, choice: Track | int | None) -> tuple[Track, int | None]:
        """Sub-env i's next track and its seed, as RaceEnv chooses them: the one ``choice``
        names (a Track or a seed), else the fixed track, else one drawn from the training
        set with the sub-env's generator; a seed drawn again reuses its track."""
        if choice is None and self.fixed_track is not None:
            choice = self.fixed_track
        if isinstance(choice, Track):
            self._generated[i] = None
            return choice, choice.seed
        seed = self.tracks.draw(self._rng(i)) if choice is None else choice
        same = self.world is not None and seed == self._generated[i]
        self._generated[i] = seed
        return (self.world.tracks[i] if same else generate_track(seed)), seed

    def _restart(self, envs: np.ndarray, choice: Track | int | None) -> np.ndarray:
        """Put the cars of sub-envs ``envs`` on the start of their next tracks; the
        observation (N, 6)."""
        chosen = [self._choose(i, choice) for i in envs.tolist()]
        tracks = [track for track, _ in chosen]
        for i, (_, seed) in zip(envs.tolist(), chosen, strict=True):
            if seed is None and self._seeds.dtype != object:
                self._seeds = self._seeds.astype(object)
            self._seeds[i] = seed
        if self.world is None:  # the first reset: sub-envs not reset yet wait on a track
            every = [tracks[0]] * self.num_envs
            for i, track in zip(envs.tolist(), tracks, strict=True):
                every[i] = track
            self.world = World(every, self.num_envs, self.car, max_ticks=self.max_ticks)
            obs = self.world.observe()
        else:
            obs = self.world.reset_tracks(envs, tracks)
        self._started[envs] = True
        self._ready = bool(self._started.all())
        w = self.world
        self._per_env[batch.K] = w.checkpoint_count
        self._per_env[batch.BEGUN] = w.tick - w.track_ticks
        if self._lines is not None:
            for i, track in zip(envs.tolist(), tracks, strict=True):
                self._lines.set(i, track)
            self._position[envs] = self._lines.position(envs, w.x[envs], w.y[envs])
        return obs

    def _infos(self, envs: np.ndarray | None, gained: np.ndarray) -> dict[str, np.ndarray]:
        """RaceEnv's infos of sub-envs ``envs`` (None: all), racer.env.batch.car_infos."""
        every = slice(None) if envs is None else envs
        return car_infos(self.world, envs, gained, self.world.track_ticks[every],
                         self._seeds[every].copy())

