"""Gymnasium environments: one car on a track (:class:`RaceEnv`) and N cars, each on its own
track, stepped together (:class:`RaceVectorEnv`).

Importing this module registers ``"racer/Race-v0"`` (``import racer`` alone does not import
gymnasium), so import it before ``gymnasium.make``::

    import gymnasium
    import racer.env  # noqa: F401  (registers racer/Race-v0)

    env = gymnasium.make("racer/Race-v0", reward="progress")
    envs = gymnasium.make_vec("racer/Race-v0", num_envs=8)  # a RaceVectorEnv

Units as in :mod:`racer.world`: px, ticks (40 a second), degrees counter-clockwise, y up.
Rendering imports pyglet (through :mod:`racer.ui`) only when a ``render_mode`` is used.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from racer.car.params import OBS_SIZE, CarParams
from racer.errors import ActionError, ConfigError, RacerError
from racer.reward import REWARDS, Reward
from racer.track import Track, generate_track
from racer.world import EPISODE_TICKS, TICKS_PER_SECOND, World, as_actions

ENV_ID = "racer/Race-v0"
TRACK_SEEDS = 2**30
"""A reset without a seed races the track of a seed drawn from [0, TRACK_SEEDS)."""


class ResetNeeded(RacerError, gymnasium.error.ResetNeeded):
    """step() before the first reset() or after the episode ended, with no reset() since."""


def observation_space() -> spaces.Box:
    """The 5 ray readings, left to right, and speed / max_speed: each in [0, 1]."""
    return spaces.Box(0.0, 1.0, (OBS_SIZE,), dtype=np.float32)


def action_space() -> spaces.Box:
    """Steer in [-1, 1] (positive turns left), throttle in [0, 1]."""
    return spaces.Box(np.array([-1.0, 0.0], dtype=np.float32),
                      np.array([1.0, 1.0], dtype=np.float32), dtype=np.float32)


class _Race:
    """One car on one track: the World, the choice of track and the reward. RaceEnv is one
    of these; RaceVectorEnv holds N."""

    def __init__(self, reward: str, track: Track | None, max_ticks: int, car: CarParams,
                 crash_penalty: float) -> None:
        self.reward = Reward(reward, crash_penalty, car.top_speed)
        self.fixed_track = track
        self.max_ticks = max_ticks
        self.car = car
        self.world: World | None = None
        self._track_seed: int | None = None  # the seed of the generated track in the world
        self.ended = False  # the episode terminated or truncated: step() needs a reset()

    @property
    def track(self) -> Track | None:
        return None if self.world is None else self.world.track

    def reset(self, seed: int | None, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
        """Back to the spawn of the fixed track, of the track of ``seed``, or of a track
        drawn from ``rng``. Returns obs (6,) float32 and the info."""
        track = self.fixed_track
        if track is None:
            if seed is None:
                seed = int(rng.integers(0, TRACK_SEEDS))
            if self.world is not None and seed == self._track_seed:
                track = self.world.track  # the same seed gives the same track
            else:
                track = generate_track(seed)
            self._track_seed = seed
        if self.world is None:
            self.world = World(track, 1, self.car, max_ticks=self.max_ticks)
            obs = self.world.observe()
        else:
            obs = self.world.reset(None if track is self.world.track else track)
        self.reward.start(self.world)
        self.ended = False
        info = {"track_seed": self._track_seed if self.fixed_track is None else track.seed,
                "score": 0}
        return obs[0], info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One tick under ``action`` (2,): obs (6,), reward, terminated, truncated, info."""
        world = self.world
        if world is None:
            raise ResetNeeded("call reset() before step()")
        if self.ended:
            raise ResetNeeded("the episode has ended: call reset() before step()")
        result = world.step(as_actions(action, (2,), "action").reshape(1, 2))
        reward = self.reward.step(world, result)
        terminated = bool(result.crashed[0])
        truncated = world.tick >= self.max_ticks and not terminated
        self.ended = terminated or truncated
        info = {"score": int(world.score[0]), "gained": int(result.gained[0]),
                "tick": world.tick}
        return result.obs[0], float(reward[0]), terminated, truncated, info


def _check_arguments(reward: str, track: str | None, max_ticks: int,
                     render_mode: str | None, render_modes: Sequence[str],
                     car: CarParams | None, crash_penalty: float,
                     ) -> tuple[Track | None, CarParams]:
    """The track of file ``track`` (None: generated ones) and the car; ConfigError naming
    the argument and what is allowed for anything else."""
    if reward not in REWARDS:
        raise ConfigError(f"reward = {reward!r}; allowed: {', '.join(REWARDS)}")
    whole = isinstance(max_ticks, int | np.integer) and not isinstance(max_ticks, bool)
    if not whole or max_ticks < 1:
        raise ConfigError(f"max_ticks = {max_ticks!r}; allowed: a whole number >= 1")
    if render_mode is not None and render_mode not in render_modes:
        raise ConfigError(f"render_mode = {render_mode!r}; allowed: None, "
                          f"{', '.join(render_modes)}")
    if car is not None and not isinstance(car, CarParams):
        raise ConfigError(f"car = {car!r}; allowed: None or a racer.car.params.CarParams")
    if not (isinstance(crash_penalty, int | float) and np.isfinite(crash_penalty)
            and crash_penalty >= 0):
        raise ConfigError(f"crash_penalty = {crash_penalty!r}; allowed: a number >= 0")
    return (None if track is None else Track.from_file(track)), (car or CarParams())


class RaceEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """
    ## Description

    One car races a closed road between two walls, seen through five distance sensors.
    Tracks are random loops of tile pieces through a 5 x 3 grid of 768 px tiles, the road
    192 px wide, reproducible from a seed; or a fixed track from a file. This is the
    environment of "Learning to Race: solving with Evolutionary Algorithm and
    Reinforcement Learning": the car must learn to drive round tracks it has never seen.

    Each step is one tick of 1/40 s. The car's speed follows
    ``speed = min(speed + acceleration * throttle, max_speed) * friction`` (px per tick;
    19 px a tick at full throttle with the defaults) and it turns
    ``rotation_speed * steer`` degrees a tick.

    ## Action Space

    ``Box([-1, 0], [1, 1], (2,), float32)``:

    | Num | Action   | Min | Max | Meaning                                    |
    |-----|----------|-----|-----|--------------------------------------------|
    | 0   | steer    | -1  | 1   | full lock right (-1) to full lock left (1) |
    | 1   | throttle | 0   | 1   | coast (0) to full throttle (1)             |

    Finite values outside are clipped; NaN, infinity or anything but numbers of shape (2,)
    (a string, a dict, a (2, 2) array) raises ``racer.errors.ActionError``.

    ## Observation Space

    ``Box(0, 1, (6,), float32)``:

    | Num | Observation                                                      | Min | Max |
    |-----|------------------------------------------------------------------|-----|-----|
    | 0-4 | the 5 rays, left to right: distance to the nearest wall / length | 0   | 1   |
    | 5   | speed / max_speed (always below 1: friction follows the cap)     | 0   | 1   |

    The rays' ends in the car's frame, (forward, left) px: (25, 140), (190, 100), (300, 0),
    (190, -100), (25, -140). A reading of 1 sees no wall along the whole ray.

    ## Rewards

    Chosen by ``reward`` (see :mod:`racer.reward`), per step:

    - ``"checkpoints"`` (default): 1 for each checkpoint reached this tick (40 to 50 a lap
      on a generated track), so an episode's rewards sum to its final score; minus
      ``crash_penalty`` (default 0) on the crash.
    - ``"progress"``: the distance gained along the centre line this tick in units of the
      car's top speed (about 1.0 a tick at full speed along the road, negative going
      backwards); minus ``crash_penalty`` on the crash.
    - ``"paper"``: the paper's shaped reward: +5 when every reading is above 0.4 and the
      normalized speed above 0.1, else -0.5; plus 0.1, 0.5, 1 or 2 as the normalized speed
      passes 0.01, 0.1, 0.2 and 0.4.

    ## Starting State

    The car starts at rest at the track's spawn (checkpoint 0, on a straight where the
    track has one), facing checkpoint 1. ``reset(seed=s)`` races the track of
    ``racer.track.generate_track(s)``; ``reset()`` a track whose seed is drawn from the
    environment's generator (seeded by the last seeded reset); with ``track`` set, every
    episode races that track.

    ## Episode Termination

    - Termination: the car crashes, its centre closer than 30 px to a wall (it would stop
      there and stay out until the next reset).
    - Truncation: ``max_ticks`` ticks have passed without a crash (1200 = 30 s by default,
      as in the paper). The environment truncates itself: it is registered with
      ``max_episode_steps=None``.

    After either, ``step()`` raises ``racer.env.ResetNeeded`` (a gymnasium ResetNeeded and a
    RacerError) until ``reset()``, as it does before the first ``reset()``.

    ## Arguments

    ```python
    import gymnasium
    import racer.env  # noqa: F401  (registers racer/Race-v0)

    env = gymnasium.make("racer/Race-v0", reward="checkpoints", track=None, max_ticks=1200,
                         render_mode=None, car=None)
    ```

    - ``reward``: ``"checkpoints"``, ``"progress"`` or ``"paper"`` (see Rewards).
    - ``track``: a track file, JSON (``Track.save``) or the original game's gates CSV, to
      race every episode; None: a generated track per episode.
    - ``max_ticks``: the time limit, ticks (40 a second).
    - ``render_mode``: None, ``"rgb_array"`` (``render()`` returns a (400, 640, 3) uint8
      frame following the car, drawn in a hidden pyglet window in headless mode unless
      ``pyglet.window`` was already imported) or ``"human"`` (a window drawn on every
      step, at most 40 frames a second; needs a display unless pyglet runs headless).
    - ``car``: the car's dynamics (``racer.car.params.CarParams``), the paper's by default.
    - ``crash_penalty`` (keyword): subtracted on the crash by the checkpoints and progress
      rewards.

    Info: ``reset`` gives ``track_seed`` (the seed of the track raced; a file track's own
    seed, often None) and ``score`` (0); ``step`` gives ``score`` (checkpoints reached so
    far, the paper's measure), ``gained`` (this tick) and ``tick``.

    ## Version History

    - v0: first version.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": TICKS_PER_SECOND}

    def __init__(self, reward: str = "checkpoints", track: str | None = None,
                 max_ticks: int = EPISODE_TICKS, render_mode: str | None = None,
                 car: CarParams | None = None, *, crash_penalty: float = 0.0) -> None:
        fixed, params = _check_arguments(reward, track, max_ticks, render_mode,
                                         self.metadata["render_modes"], car, crash_penalty)
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.render_mode = render_mode
        self.reward_kind = reward
        self.max_ticks = int(max_ticks)
        self.car = params
        self._race = _Race(reward, fixed, self.max_ticks, params, float(crash_penalty))
        self._renderer: Any = None
        self._last_frame = 0.0

    @property
    def world(self) -> World | None:
        """The World of the current episode (None before the first reset)."""
        return self._race.world

    @property
    def track(self) -> Track | None:
        """The track of the current episode (None before the first reset)."""
        return self._race.track

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self._race.reset(seed, self.np_random)
        if self.render_mode == "human":
            self._show()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        result = self._race.step(action)
        if self.render_mode == "human":
            self._show()
        return result

    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: the frame (400, 640, 3) uint8, row 0 at the top, centred on the
        car; ``"human"``: draws the window (it is also drawn on every step) and returns None;
        no render_mode: None."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called with no render_mode: set render_mode")
            return None
        if self.world is None:
            raise ResetNeeded("call reset() before render()")
        if self.render_mode == "human":
            self._show()
            return None
        return self._renderer_for().frame(self.world)

    def close(self) -> None:
        """Close the window, if one is open; calling it again does nothing."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _renderer_for(self) -> Any:
        if self._renderer is None:
            self._renderer = _frame_renderer(visible=self.render_mode == "human")
        return self._renderer

    def _show(self) -> None:
        """Draw the window at most render_fps times a second (sleeping for the rest)."""
        renderer = self._renderer_for()
        wait = self._last_frame + 1.0 / self.metadata["render_fps"] - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        renderer.show(self.world)
        self._last_frame = time.perf_counter()


class RaceVectorEnv(VectorEnv):
    """N independent :class:`RaceEnv` races, each car on its own track, stepped in one call:
    actions (N, 2) -> observations (N, 6) float32, rewards (N,) float64, terminations and
    truncations (N,) bool, infos (dicts of (N,) arrays with ``_key`` masks).

    Arguments are RaceEnv's, plus ``num_envs``. Autoreset: next step
    (``AutoresetMode.NEXT_STEP``, in ``metadata["autoreset_mode"]``): the step after sub-env
    i ends resets it (a new track unless ``track`` is fixed) and returns its first
    observation with reward 0 and terminated, truncated False; its other actions are
    ignored. ``reset(seed=s)`` seeds sub-env i with ``s + i`` (a list: one seed each);
    ``options={"reset_mask": mask}`` resets only the sub-envs where ``mask`` (N,) is True.
    ``render_mode="rgb_array"``: ``render()`` returns N frames (400, 640, 3) uint8.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": TICKS_PER_SECOND,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, reward: str = "checkpoints", track: str | None = None,
                 max_ticks: int = EPISODE_TICKS, render_mode: str | None = None,
                 car: CarParams | None = None, *, crash_penalty: float = 0.0) -> None:
        whole = isinstance(num_envs, int | np.integer) and not isinstance(num_envs, bool)
        if not whole or num_envs < 1:
            raise ConfigError(f"num_envs = {num_envs!r}; allowed: a whole number >= 1")
        fixed, params = _check_arguments(reward, track, max_ticks, render_mode,
                                         self.metadata["render_modes"], car, crash_penalty)
        self.num_envs = int(num_envs)
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.reward_kind = reward
        self.max_ticks = int(max_ticks)
        self.car = params
        self.races = [_Race(reward, fixed, self.max_ticks, params, float(crash_penalty))
                      for _ in range(self.num_envs)]
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._obs = np.zeros((self.num_envs, OBS_SIZE), dtype=np.float32)  # (N, 6)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)  # (N,) ended last step
        self._renderer: Any = None

    @property
    def worlds(self) -> list[World | None]:
        """The World of each sub-env (None before the first reset)."""
        return [race.world for race in self.races]

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if seed is None or isinstance(seed, int | np.integer):
            super().reset(seed=None if seed is None else int(seed))
            seeds = [None] * n if seed is None else [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: {len(seeds)} seeds for {n} sub-envs")
        mask = np.ones(n, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (n,):
                raise ValueError(f"reset_mask: shape {mask.shape}; expected ({n},) bool")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask).tolist():
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
            self._obs[i], info = self.races[i].reset(seeds[i], self._rng(i))
            infos = self._add_info(infos, info, i)
        self._autoreset[mask] = False
        return self._obs.copy(), infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        n = self.num_envs
        actions = as_actions(actions, (n, 2), "actions")
        finite = np.isfinite(actions).all(axis=1)
        if not finite.all():
            row = int(np.argmin(finite))
            raise ActionError(f"actions: row {row} is {actions[row].tolist()}; steer and "
                              "throttle must be finite numbers")
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: dict[str, Any] = {}
        for i, race in enumerate(self.races):
            if self._autoreset[i]:
                self._obs[i], info = race.reset(None, self._rng(i))
            else:
                self._obs[i], rewards[i], terminated[i], truncated[i], info = race.step(
                    actions[i])
            infos = self._add_info(infos, info, i)
        self._autoreset = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """``"rgb_array"``: one frame (400, 640, 3) uint8 per sub-env; else None."""
        if self.render_mode is None:
            return None
        if any(world is None for world in self.worlds):
            raise ResetNeeded("call reset() before render()")
        if self._renderer is None:
            self._renderer = _frame_renderer(visible=False, slots=self.num_envs)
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


def _frame_renderer(visible: bool, slots: int = 1) -> Any:
    """The window renderer (racer.ui.frames), imported only when a render mode is used."""
    from racer.ui.frames import FrameRenderer

    return FrameRenderer(visible, slots)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="racer.env:RaceEnv",
                       vector_entry_point="racer.env:RaceVectorEnv", max_episode_steps=None)
