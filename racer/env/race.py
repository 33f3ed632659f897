"""One car's race, the part every environment of :mod:`racer.env` shares: the spaces, the
training set of tracks, the reset options, the argument checks, the World and the reward of
one car, and the info a reset or a step reports.

Track seeds (DESIGN.md): eval tracks are 0..29 (``racer eval``), validation tracks 2**29 and
up, training tracks 2**30 .. 2**31 - 1. The environments' default training set is that same
range (Procgen's ``start_level`` / ``num_levels`` are ``start_track`` / ``num_tracks``), so a
``reset()``, seeded or not, never races an eval or a validation track.
"""

from __future__ import annotations

import math
import os
import reprlib
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from racer.car.params import OBS_SIZE, CarParams
from racer.car.score import laps
from racer.errors import ConfigError, RacerError
from racer.reward import REWARDS, Reward
from racer.track import Track, generate_track
from racer.training.session import TRAIN_SEED_BASE
from racer.world import World, as_actions

TRAIN_START = TRAIN_SEED_BASE
"""The first seed of the default training set: 2**30, as racer's own training tracks."""
TRAIN_TRACKS = TRAIN_SEED_BASE
"""The default training set's size: 2**30 tracks, seeds 2**30 .. 2**31 - 1."""
SEED_LIMIT = 2**63
"""Track seeds and training sets lie below this (numpy's int64)."""
TRACK_OPTIONS = ("track_seed", "track")
"""The keys ``reset(options=...)`` takes (the vector env takes ``reset_mask`` as well)."""


class ResetNeeded(RacerError, gymnasium.error.ResetNeeded):
    """step() before the first reset() or after the episode ended, with no reset() since."""


class EnvArgumentError(ConfigError, ValueError):
    """A bad environment argument or reset option: a racer ConfigError (one line naming the
    key and what is allowed) and a ValueError, as Python code expects of bad arguments."""


def observation_space() -> spaces.Box:
    """The 5 ray readings, left to right, and speed / max_speed: each in [0, 1]."""
    return spaces.Box(0.0, 1.0, (OBS_SIZE,), dtype=np.float32)


def action_space() -> spaces.Box:
    """Steer in [-1, 1] (positive turns left), throttle in [0, 1]."""
    return spaces.Box(np.array([-1.0, 0.0], dtype=np.float32),
                      np.array([1.0, 1.0], dtype=np.float32), dtype=np.float32)


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 2, 40, 40, 40
for _kind in ("maxlist", "maxtuple", "maxdict", "maxset", "maxfrozenset", "maxdeque"):
    setattr(_SHORT, _kind, 4)


def shown(value: Any) -> str:
    """A value as an error message shows it: one short line whatever was passed (a list of
    millions of points by its first few, an array by its shape, a whole number of 5,000
    digits by its size: Python refuses to write one of more than 4,300), never the time and
    memory the whole repr would take."""
    if isinstance(value, np.ndarray) and value.size != 1:
        return f"an array of shape {value.shape}, {value.dtype}"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        digits = math.floor(value.bit_length() * math.log10(2)) + 1
        return f"a whole number of about {digits:,} digits"
    return " ".join(_SHORT.repr(value).split())  # numpy's reprs span lines


def whole(value: Any, name: str, low: int, high: int = SEED_LIMIT) -> int:
    """``value`` as an int in [low, high); EnvArgumentError naming ``name`` otherwise."""
    if (isinstance(value, bool) or not isinstance(value, int | np.integer)
            or not low <= value < high):
        upper = " and < 2**63" if high == SEED_LIMIT else f" and < {high}"
        raise EnvArgumentError(f"{name} = {shown(value)}; allowed: a whole number >= "
                               f"{low}{upper}")
    return int(value)


class TrackSet:
    """The training set: the tracks of seeds ``start`` .. ``start + count - 1``, drawn
    uniformly by each reset that names no track."""

    def __init__(self, num_tracks: int, start_track: int) -> None:
        self.count = whole(num_tracks, "num_tracks", 1)
        self.start = whole(start_track, "start_track", 0, SEED_LIMIT - self.count + 1)

    def draw(self, rng: np.random.Generator) -> int:
        return self.start + int(rng.integers(self.count))

    def __contains__(self, seed: int) -> bool:
        return self.start <= seed < self.start + self.count


def load_track(value: Any, name: str) -> Track:
    """A Track as given, or the track file (JSON or gates CSV) at a path."""
    if isinstance(value, Track):
        return value
    if isinstance(value, str | os.PathLike):
        return Track.from_file(value)
    raise EnvArgumentError(f"{name} = {shown(value)}; allowed: a racer.track.Track or the path "
                           "of a track file (JSON or gates CSV)")


def track_choice(options: Mapping[str, Any] | None) -> Track | int | None:
    """The track ``reset(options=...)`` names: a Track, a seed, or None (none named)."""
    if not options:
        return None
    unknown = [key for key in options if key not in TRACK_OPTIONS]
    if unknown:
        raise EnvArgumentError(f"reset options: unknown key {shown(unknown[0])}; allowed: "
                               f"{', '.join(TRACK_OPTIONS)}")
    if len(options) > 1:
        raise EnvArgumentError("reset options: track_seed and track both given; allowed: "
                               "one of them")
    if "track_seed" in options:
        return whole(options["track_seed"], "reset options: track_seed", 0)
    return load_track(options["track"], "reset options: track")


def check_arguments(reward: str, track: Any, max_ticks: int, render_mode: str | None,
                    render_modes: Sequence[str], car: CarParams | None, crash_penalty: float,
                    num_tracks: int, start_track: int,
                    ) -> tuple[TrackSet, Track | None, CarParams]:
    """The training set, the fixed track (None: tracks from the set) and the car;
    EnvArgumentError naming the argument and what is allowed for anything else."""
    if not (isinstance(reward, str) and reward in REWARDS):
        raise EnvArgumentError(f"reward = {shown(reward)}; allowed: {', '.join(REWARDS)}")
    whole(max_ticks, "max_ticks", 1)
    if render_mode is not None and not (isinstance(render_mode, str)
                                        and render_mode in render_modes):
        allowed = ", ".join(["None", *render_modes])
        raise EnvArgumentError(f"render_mode = {shown(render_mode)}; allowed: {allowed}")
    if car is not None and not isinstance(car, CarParams):
        raise EnvArgumentError(f"car = {shown(car)}; allowed: None or a racer.car.params.CarParams")
    if not (isinstance(crash_penalty, int | float) and not isinstance(crash_penalty, bool)
            and np.isfinite(crash_penalty) and crash_penalty >= 0):
        raise EnvArgumentError(f"crash_penalty = {shown(crash_penalty)}; allowed: a number >= 0")
    tracks = TrackSet(num_tracks, start_track)
    fixed = None if track is None else load_track(track, "track")
    return tracks, fixed, car or CarParams()


def lap_info(score: Any, gained: Any, k: int) -> dict[str, Any]:
    """Where the car is in the lap, from its score (checkpoints reached, the spawn's first,
    as the original game counts) and this tick's gain: ints, or (N,) int arrays for N cars.
    The next checkpoint is ``score % k`` (:attr:`racer.world.World.next_checkpoint`), and
    a lap closes when the car is back at the spawn's: at k + 1, 2k + 1, ... (``laps``)."""
    lap = laps(score, k)
    done_in_lap = np.maximum(np.asarray(score) - 1, 0) % k
    if np.ndim(score) == 0:
        lap, done_in_lap = int(lap), int(done_in_lap)
    return {"lap": lap, "lap_finished": (gained > 0) & (lap > laps(score - gained, k)),
            "checkpoint": score % k, "checkpoints_per_lap": k,
            "progress": done_in_lap / k}


def car_info(world: World, gained: int, tick: int, track_seed: int | None) -> dict[str, Any]:
    """The info of the World's car 0, in Python numbers (a vector env batches them)."""
    score = int(world.score[0])
    info = {"score": score, "gained": gained, "tick": tick}
    info.update(lap_info(score, gained, len(world.checkpoints)))
    info.update(crashed=not world.alive[0], x=float(world.x[0]), y=float(world.y[0]),
                angle=float(world.angle[0]), speed=float(world.speed[0]),
                track_seed=track_seed)
    return info


class SoloRace:
    """One car on one track: the choice of track, the World and the reward. RaceEnv is one
    of these; RaceVectorEnv holds N."""

    def __init__(self, reward: str, tracks: TrackSet, fixed: Track | None, max_ticks: int,
                 car: CarParams, crash_penalty: float) -> None:
        self.reward = Reward(reward, crash_penalty, car.top_speed)
        self.tracks = tracks
        self.fixed_track = fixed
        self.max_ticks = max_ticks
        self.car = car
        self.world: World | None = None
        self.track_seed: int | None = None  # the seed of the track raced (a file's: its own)
        self._generated: int | None = None  # the seed of the world's track, if generated
        self.ended = False  # the episode terminated or truncated: step() needs a reset()

    @property
    def track(self) -> Track | None:
        return None if self.world is None else self.world.track

    def reset(self, rng: np.random.Generator,
              choice: Track | int | None = None) -> tuple[np.ndarray, dict]:
        """Back to the spawn of the track ``choice`` names (a Track or a seed), else of the
        fixed track, else of a track drawn from the training set with ``rng``. Returns obs
        (6,) float32 and the info."""
        if choice is None and self.fixed_track is not None:
            choice = self.fixed_track
        if isinstance(choice, Track):
            track, seed, self._generated = choice, choice.seed, None
        else:
            seed = self.tracks.draw(rng) if choice is None else choice
            same = self.world is not None and seed == self._generated
            track = self.world.track if same else generate_track(seed)  # same seed, same track
            self._generated = seed
        if self.world is None:
            self.world = World(track, 1, self.car, max_ticks=self.max_ticks)
            obs = self.world.observe()
        else:
            obs = self.world.reset(None if track is self.world.track else track)
        self.track_seed = seed
        self.reward.start(self.world)
        self.ended = False
        return obs[0], car_info(self.world, 0, 0, seed)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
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
        info = car_info(world, int(result.gained[0]), world.tick, self.track_seed)
        return result.obs[0], float(reward[0]), terminated, truncated, info


def frame_renderer(visible: bool, slots: int = 1) -> Any:
    """The window renderer (racer.ui.frames), imported only when a render mode is used."""
    from racer.ui.frames import FrameRenderer

    return FrameRenderer(visible, slots)
