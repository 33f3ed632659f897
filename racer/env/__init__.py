"""Gymnasium environments. ``import racer`` registers them (string entry points, so this
module loads only when one is made):

- ``racer/Race-v0``: :class:`RaceEnv`, one car, 1 a checkpoint (the return is the score);
- ``racer/RaceProgress-v0``: the same car with the dense reward (distance along the road);
- ``gymnasium.make_vec(id, num_envs=N)``: :class:`RaceVectorEnv`, N cars, each on its own
  track;
- :class:`MultiCarEnv`: N cars together on one track, in one World (multi-agent style).

::

    import gymnasium
    import racer  # registers racer/Race-v0 and racer/RaceProgress-v0

    env = gymnasium.make("racer/RaceProgress-v0")
    obs, info = env.reset(seed=0)                           # a track of the training set
    obs, info = env.reset(options={"track_seed": 3})        # eval track 3
    envs = gymnasium.make_vec("racer/Race-v0", num_envs=8)  # a RaceVectorEnv

Units as in :mod:`racer.world`: px, ticks (40 a second), degrees counter-clockwise, y up.
Rendering imports pyglet (through :mod:`racer.ui`) only when a ``render_mode`` is used.
"""

from __future__ import annotations

import time
from itertools import combinations
from typing import Any

import gymnasium
import numpy as np

from racer import ENV_ID, PROGRESS_ENV_ID, REWARD_THRESHOLDS
from racer.car.params import CarParams
from racer.env.multi import MultiCarEnv
from racer.env.race import (
    TRAIN_START,
    TRAIN_TRACKS,
    EnvArgumentError,
    ResetNeeded,
    SoloRace,
    action_space,
    check_arguments,
    frame_renderer,
    observation_space,
    track_choice,
)
from racer.env.vector import RaceVectorEnv
from racer.track import Track
from racer.world import EPISODE_TICKS, TICKS_PER_SECOND, World

__all__ = ["ENV_ID", "PROGRESS_ENV_ID", "REWARD_THRESHOLDS", "TRAIN_START", "TRAIN_TRACKS",
           "ARROW_KEYS", "EnvArgumentError", "MultiCarEnv", "RaceEnv", "RaceVectorEnv",
           "ResetNeeded", "action_space", "observation_space"]

ARROW_KEYS = {"up": 1073741906, "left": 1073741904, "right": 1073741903}
"""pygame 2's codes of the arrow keys (``pygame.K_UP``, ``K_LEFT``, ``K_RIGHT``: SDL2 key
codes), which ``gymnasium.utils.play`` reads; spelled here so the env needs no pygame."""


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
    ``get_keys_to_action()`` maps the arrow keys for ``gymnasium.utils.play.play`` (Up:
    full throttle, Left / Right: full lock); give it ``noop=np.zeros(2, np.float32)``, as
    any Box env needs (play's default no-op is the Discrete action 0).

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

    - ``"checkpoints"`` (``racer/Race-v0``): 1 for each checkpoint reached this tick (40 to
      50 a lap on a generated track), so an episode's rewards sum to its final score; minus
      ``crash_penalty`` (default 0) on the crash.
    - ``"progress"`` (``racer/RaceProgress-v0``): the distance gained along the centre line
      this tick in units of the car's top speed (about 1.0 a tick at full speed along the
      road, negative going backwards); minus ``crash_penalty`` on the crash.
    - ``"paper"``: the paper's shaped reward: +5 when every reading is above 0.4 and the
      normalized speed above 0.1, else -0.5; plus 0.1, 0.5, 1 or 2 as the normalized speed
      passes 0.01, 0.1, 0.2 and 0.4.

    ``spec.reward_threshold`` means laps like the reference driver: the pursuit driver's
    mean return on the eval tracks 0..29, 117.6 checkpoints (2.6 laps in 30 s, no crash)
    for ``racer/Race-v0`` and 1145.2 for ``racer/RaceProgress-v0``; on the training set it
    averages 119.9 and 1155.7 (``racer.REWARD_THRESHOLDS``; docs/env_thresholds.py).

    ## Starting State

    The car starts at rest at the track's spawn (checkpoint 0, on a straight where the
    track has one), facing checkpoint 1. Which track:

    - ``reset(options={"track_seed": s})``: ``racer.track.generate_track(s)``; the eval
      tracks of ``racer eval`` are seeds 0..29;
    - ``reset(options={"track": t})``: a ``racer.track.Track`` or a track file's path;
    - else the constructor's ``track``, if given;
    - else a track drawn from the training set, seeds ``start_track`` ..
      ``start_track + num_tracks - 1`` (Procgen's ``start_level`` / ``num_levels``), with
      the env's generator: ``reset(seed=s)`` seeds it (the same seed, the same tracks).
      The default set is seeds 2**30 .. 2**31 - 1, racer's own training tracks: never an
      eval track (0..29) nor a validation track (2**29 and up).

    An option holds for that episode only; an unknown key, both keys, or a bad value
    raises ``racer.env.EnvArgumentError`` (a ValueError) naming the key; a track file that
    does not load raises ``racer.errors.TrackError`` naming the file.

    ## Episode Termination

    - Termination: the car crashes, its centre closer than 30 px to a wall (it would stop
      there and stay out until the next reset).
    - Truncation: ``max_ticks`` ticks have passed without a crash (1200 = 30 s by default,
      as in the paper). ``spec.max_episode_steps`` is 1200 too, so ``gymnasium.make`` adds a
      TimeLimit of 1200 steps: for longer episodes give both, ``gymnasium.make(id,
      max_ticks=2400, max_episode_steps=2400)``.

    After either, ``step()`` raises ``racer.env.ResetNeeded`` (a gymnasium ResetNeeded and a
    RacerError) until ``reset()``, as it does before the first ``reset()``.

    ## Arguments

    ```python
    env = gymnasium.make("racer/Race-v0", reward="checkpoints", track=None, max_ticks=1200,
                         render_mode=None, car=None, crash_penalty=0.0,
                         num_tracks=2**30, start_track=2**30)
    ```

    - ``reward``: ``"checkpoints"``, ``"progress"`` or ``"paper"`` (see Rewards).
    - ``track``: a Track or a track file, JSON (``Track.save``) or the original game's gates
      CSV, to race every episode; None: tracks from the training set.
    - ``max_ticks``: the time limit, ticks (40 a second).
    - ``render_mode``: None, ``"rgb_array"`` (``render()`` returns a (400, 640, 3) uint8
      frame following the car, drawn in a hidden pyglet window in headless mode unless
      ``pyglet.window`` was already imported) or ``"human"`` (a window drawn on every
      step, at most 40 frames a second; needs a display unless pyglet runs headless).
    - ``car``: the car's dynamics (``racer.car.params.CarParams``), the paper's by default.
    - ``crash_penalty`` (keyword): subtracted on the crash by the checkpoints and progress
      rewards.
    - ``num_tracks``, ``start_track`` (keyword): the training set (see Starting State), e.g.
      ``num_tracks=100`` to train on 100 tracks and test on others.

    ## Info

    ``reset`` and every ``step`` give the same keys, Python numbers:

    | Key                   | Meaning                                                    |
    |-----------------------|------------------------------------------------------------|
    | `score`               | checkpoints reached so far, in order (the paper's measure; |
    |                       | the spawn's own counts first, on tick 1, as the original)  |
    | `gained`              | checkpoints reached this tick (0 on reset)                 |
    | `tick`                | ticks since the reset                                      |
    | `lap`                 | laps completed                                             |
    | `lap_finished`        | True on the tick a lap completes (CarRacing's flag)       |
    | `checkpoint`          | index of the next checkpoint in `track.checkpoints`        |
    | `checkpoints_per_lap` | K, the track's checkpoints                                 |
    | `progress`            | fraction of the lap's checkpoints reached, in [0, 1)       |
    | `crashed`             | the car has crashed                                        |
    | `x`, `y`              | the car's centre, px (y up)                                |
    | `angle`               | heading, degrees counter-clockwise from +x, in [0, 360)    |
    | `speed`               | px per tick                                                |
    | `track_seed`          | the seed of the track raced (a file's own seed, or None)   |

    ## Version History

    - v0: first version. Since then, in v0: ``import racer`` registers it; the training
      set (``reset(seed=0)`` no longer races eval track 0); the track options; the info
      keys; ``max_episode_steps=1200`` and ``reward_threshold`` in the spec; the spawn's
      checkpoint counts (a return one higher than before, as the original game scores).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": TICKS_PER_SECOND}

    def __init__(self, reward: str = "checkpoints", track: str | Track | None = None,
                 max_ticks: int = EPISODE_TICKS, render_mode: str | None = None,
                 car: CarParams | None = None, *, crash_penalty: float = 0.0,
                 num_tracks: int = TRAIN_TRACKS, start_track: int = TRAIN_START) -> None:
        tracks, fixed, params = check_arguments(
            reward, track, max_ticks, render_mode, self.metadata["render_modes"], car,
            crash_penalty, num_tracks, start_track)
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.render_mode = render_mode
        self.reward_kind = reward
        self.max_ticks = int(max_ticks)
        self.car = params
        self.tracks = tracks
        self._race = SoloRace(reward, tracks, fixed, self.max_ticks, params, float(crash_penalty))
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
        choice = track_choice(options)
        super().reset(seed=seed)
        obs, info = self._race.reset(self.np_random, choice)
        if self.render_mode == "human":
            self._show()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        result = self._race.step(action)
        if self.render_mode == "human":
            self._show()
        return result

    def get_keys_to_action(self) -> dict[tuple[int, ...], np.ndarray]:
        """For ``gymnasium.utils.play.play``: every combination of the arrow keys Up, Left
        and Right (pygame's key codes) -> (steer, throttle): Up full throttle, Left +1,
        Right -1, both 0. No key: play's ``noop``, which must be given (see Action Space)."""
        table = {}
        names = ("up", "left", "right")
        for n in (1, 2, 3):
            for keys in combinations(names, n):
                steer = ("left" in keys) - ("right" in keys)
                action = np.array([steer, "up" in keys], dtype=np.float32)
                table[tuple(sorted(ARROW_KEYS[k] for k in keys))] = action
        return table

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
            self._renderer = frame_renderer(visible=self.render_mode == "human")
        return self._renderer

    def _show(self) -> None:
        """Draw the window at most render_fps times a second (sleeping for the rest)."""
        renderer = self._renderer_for()
        wait = self._last_frame + 1.0 / self.metadata["render_fps"] - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        renderer.show(self.world)
        self._last_frame = time.perf_counter()
