"""MultiCarEnv: N cars race together on one track, in one World, as racer's own multi-car
training runs them (configs/td3_5cars.toml): a multi-agent environment in the style of
PettingZoo's parallel API, with arrays over cars in place of dicts over agents."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from racer.car.params import CarParams
from racer.config import MAX_CARS
from racer.env.race import (
    TRAIN_START,
    TRAIN_TRACKS,
    ResetNeeded,
    action_space,
    check_arguments,
    lap_info,
    observation_space,
    track_choice,
    whole,
)
from racer.reward import Reward
from racer.track import Track, generate_track
from racer.world import EPISODE_TICKS, TICKS_PER_SECOND, World, as_actions


class MultiCarEnv:
    """N cars on one track, all starting together at the spawn and stepped in one World
    tick: ``step(actions (N, 2)) -> obs (N, 6) float32, rewards (N,) float64,
    terminated (N,), truncated (N,), info``, each info value an (N,) array of RaceEnv's
    keys (``checkpoints_per_lap``, ``tick`` and ``track_seed`` the same for every car).

    The episode is one race: car i's ``terminated[i]`` is True on the tick it crashes and
    ``truncated[i]`` on the tick time runs out while it races, as PettingZoo reports an
    agent's end; after that car i is out (``racing[i]`` False): its actions are ignored and
    its rewards are 0. The race ends when no car is racing, and ``step()`` then raises
    ResetNeeded until ``reset()``, which puts every car back at the spawn of the next track.

    The cars do not collide: each drives as it would alone (a test holds each car to a
    RaceEnv on the same track), and racing together they share the track and the clock.
    Arguments are RaceEnv's (tracks, the training set, reset options and seeding alike),
    plus ``n_cars``; it is not registered with gymnasium, whose Env has one reward a step.
    It draws nothing (the window shows several cars racing).
    """

    metadata = {"render_modes": [], "render_fps": TICKS_PER_SECOND}

    def __init__(self, n_cars: int = 2, reward: str = "checkpoints",
                 track: str | Track | None = None, max_ticks: int = EPISODE_TICKS,
                 car: CarParams | None = None, *, crash_penalty: float = 0.0,
                 num_tracks: int = TRAIN_TRACKS, start_track: int = TRAIN_START) -> None:
        self.n_cars = whole(n_cars, "n_cars", 1, MAX_CARS + 1)
        self.tracks, self.fixed_track, self.car = check_arguments(
            reward, track, max_ticks, None, [], car, crash_penalty, num_tracks, start_track)
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.n_cars)
        self.action_space = batch_space(self.single_action_space, self.n_cars)
        self.reward_kind = reward
        self.max_ticks = int(max_ticks)
        self.world: World | None = None
        self.track_seed: int | None = None
        self.np_random: np.random.Generator = seeding.np_random()[0]
        self._reward = Reward(reward, float(crash_penalty), self.car.top_speed)
        self._racing = np.zeros(self.n_cars, dtype=bool)

    @property
    def track(self) -> Track | None:
        return None if self.world is None else self.world.track

    @property
    def racing(self) -> np.ndarray:
        """(N,) bool: the cars still in the race (reset and neither crashed nor out of time)."""
        return self._racing.copy()

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Every car back at rest at the spawn of the track the options name, else the fixed
        track, else one drawn from the training set (``seed`` seeds the draws)."""
        choice = track_choice(options)
        if seed is not None:
            self.np_random = seeding.np_random(whole(seed, "seed", 0))[0]
        if choice is None:
            choice = self.fixed_track
        if choice is None:
            choice = self.tracks.draw(self.np_random)
        if isinstance(choice, Track):
            track, self.track_seed = choice, choice.seed
        else:
            track, self.track_seed = generate_track(choice), choice
        if self.world is None:
            self.world = World(track, self.n_cars, self.car, max_ticks=self.max_ticks)
            obs = self.world.observe()
        else:
            obs = self.world.reset(track)
        self._reward.start(self.world)
        self._racing[:] = True
        return obs, self._info(np.zeros(self.n_cars, dtype=np.int64))

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        world = self.world
        if world is None:
            raise ResetNeeded("call reset() before step()")
        if not self._racing.any():
            raise ResetNeeded("the race has ended: call reset() before step()")
        result = world.step(as_actions(actions, (self.n_cars, 2), "actions"))
        rewards = np.where(self._racing, self._reward.step(world, result), 0.0)
        terminated = result.crashed & self._racing
        truncated = self._racing & ~terminated & (world.tick >= self.max_ticks)
        self._racing &= ~(terminated | truncated)
        return result.obs, rewards, terminated, truncated, self._info(result.gained)

    def close(self) -> None:
        """Nothing to close (no window); here for the usual loop's sake."""

    def _info(self, gained: np.ndarray) -> dict[str, Any]:
        """RaceEnv's info keys, each an (N,) array over the cars."""
        world, n = self.world, self.n_cars
        score = world.score.copy()
        info: dict[str, Any] = {"score": score, "gained": gained.astype(np.int64),
                                "tick": np.full(n, world.tick)}
        info.update(lap_info(score, gained, len(world.checkpoints)))
        info.update(crashed=~world.alive, x=world.x.copy(), y=world.y.copy(),
                    angle=world.angle.copy(), speed=world.speed.copy(),
                    track_seed=np.full(n, self.track_seed,
                                       dtype=object if self.track_seed is None else np.int64))
        info["checkpoints_per_lap"] = np.full(n, info["checkpoints_per_lap"])
        return info
