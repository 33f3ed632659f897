"""World: N cars on one Track, advanced one fixed tick at a time, with checkpoint scoring.

Units and frames: positions in px, x right and y up; angles in degrees counter-clockwise
from +x; speed in px per tick; 1 tick = 1/40 s; an episode lasts at most 1200 ticks (30 s).

State, arrays over cars (N,): ``x``, ``y``, ``angle``, ``speed`` float64, ``alive`` bool,
``score`` int64 (checkpoints reached, in order, counted round lap after lap, as the
original game counts them: the spawn's own checkpoint first, on the first tick); ints
``tick`` and ``n_alive``.
Actions (N, 2): steer in [-1, 1] (positive turns left), throttle in [0, 1]; finite values
outside are clipped, NaN or infinity raises ActionError. Observation (N, 6) float32: the 5
ray readings, left to right, and speed / max_speed.

Each car starts at the track's spawn (checkpoint 0) facing checkpoint 1; its next
checkpoint is ``score % K`` (``next_checkpoint``): checkpoint 0 at the start, reached on the
first tick, so a car scores 1 before it has driven anywhere and a lap closes at K + 1,
2K + 1, ... (``laps``). A car closer than 30 px to a wall has crashed: it stops
and stays out until ``reset``. Same track, same actions: same rollout, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from racer.car import fast
from racer.car.params import (
    CAR_RADIUS,
    CHECKPOINT_RADIUS,
    MAX_SPEED,
    OBS_SIZE,
    CarParams,
    params_array,
)
from racer.car.physics import move_cars
from racer.car.sensors import read_sensors, wall_clearance
from racer.car.wallgrid import WallGrid
from racer.errors import ActionError

TICKS_PER_SECOND = 40
EPISODE_TICKS = 1200


class StepResult(NamedTuple):
    """What one tick did. obs (N, 6) float32; gained (N,) int64 checkpoints reached this
    tick; crashed (N,) bool, cars that crashed this tick; done: all crashed or time is up."""

    obs: np.ndarray
    gained: np.ndarray
    crashed: np.ndarray
    done: bool


class World:
    """N cars on one track. ``backend``: "numba" (compiled tick), "numpy", or "auto"."""

    def __init__(self, track, n_cars: int, params: CarParams | Sequence[CarParams] | None = None,
                 *, max_ticks: int = EPISODE_TICKS, backend: str = "auto") -> None:
        if n_cars < 1:
            raise ValueError(f"n_cars must be at least 1, got {n_cars}")
        if backend == "auto":
            backend = "numba" if fast.AVAILABLE else "numpy"
        if backend not in ("numba", "numpy") or (backend == "numba" and not fast.AVAILABLE):
            raise ValueError(f"backend {backend!r} is not available")
        self.backend = backend
        self.n_cars = n_cars
        self.max_ticks = max_ticks
        self.params = params_array(params, n_cars)
        self._state = np.zeros((4, n_cars))
        self.x, self.y, self.angle, self.speed = self._state
        self.alive = np.ones(n_cars, dtype=bool)
        self.score = np.zeros(n_cars, dtype=np.int64)
        self.tick = 0
        self.n_alive = n_cars
        self.reset(track)

    def reset(self, track=None) -> np.ndarray:
        """Every car back to the spawn at rest, alive, score 0; optionally on a new track.
        Returns the first observation (N, 6)."""
        if track is not None:
            self.track = track
            self.grid = WallGrid.build(track.walls)
            self.checkpoints = np.ascontiguousarray(track.checkpoints, dtype=np.float64)
        sx, sy, sa = self.track.spawn
        self._state[:] = np.array([sx, sy, sa % 360.0, 0.0])[:, None]
        self.alive[:] = True
        self.score[:] = 0
        self.tick = 0
        self.n_alive = self.n_cars
        self._obs = np.zeros((self.n_cars, OBS_SIZE), dtype=np.float32)
        if self.backend == "numba":
            g = self.grid
            fast.sense(self._state, self.params, g.segments, g.cell_start, g.cell_segs,
                       g.meta, self._obs)
        else:
            self._obs[:, :5] = read_sensors(self.grid, self.x, self.y, self.angle)
        return self._obs.copy()

    def observe(self) -> np.ndarray:
        """(N, 6) float32: the 5 readings in [0, 1], left to right, and speed / max_speed."""
        return self._obs.copy()

    @property
    def next_checkpoint(self) -> np.ndarray:
        """(N,) int: the index of the checkpoint each car must reach next, ``score % K``."""
        return self.score % len(self.checkpoints)

    @property
    def next_checkpoint_distance(self) -> np.ndarray:
        """(N,) px from each car to the checkpoint it must reach next: the score's tie-break."""
        nxt = self.checkpoints[self.next_checkpoint]
        return np.hypot(nxt[:, 0] - self.x, nxt[:, 1] - self.y)

    @property
    def leader(self) -> int:
        """The car in front: alive cars first, then checkpoints, then closest to the next."""
        return int(rank(self.score + self.alive * (10**9), self.next_checkpoint_distance)[0])

    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every car one tick under actions (N, 2): steer, throttle."""
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        if actions.shape != (self.n_cars, 2):
            raise ActionError(
                f"actions: shape {actions.shape}; expected ({self.n_cars}, 2): steer, throttle"
            )
        obs = self._obs  # rows of dead cars keep their last reading
        gained = np.empty(self.n_cars, dtype=np.int64)
        crashed = np.empty(self.n_cars, dtype=bool)
        if self.backend == "numba":
            g = self.grid
            n_alive = fast.tick(self._state, self.alive, self.score, self.params,
                                actions, g.segments, g.cell_start,
                                g.cell_segs, g.meta, self.checkpoints, obs, gained,
                                crashed)
            if n_alive < 0:
                _raise_bad_action(actions, -n_alive - 1)
        else:
            n_alive = self._tick_numpy(actions, obs, gained, crashed)
        self.n_alive = n_alive
        self.tick += 1
        done = n_alive == 0 or self.tick >= self.max_ticks
        return StepResult(obs.copy(), gained, crashed, done)

    def _tick_numpy(self, actions: np.ndarray, obs: np.ndarray, gained: np.ndarray,
                    crashed: np.ndarray) -> int:
        finite = np.isfinite(actions).all(axis=1)
        if not finite.all():
            _raise_bad_action(actions, int(np.argmin(finite)))
        live = np.flatnonzero(self.alive)  # the cars that move this tick
        steer = np.clip(actions[:, 0], -1.0, 1.0)
        throttle = np.clip(actions[:, 1], 0.0, 1.0)
        move_cars(self.x, self.y, self.angle, self.speed, self.alive, steer, throttle,
                  self.params)
        x, y = self.x[live], self.y[live]
        crashed[:] = False
        crashed[live] = wall_clearance(self.grid, x, y) < CAR_RADIUS
        self.alive &= ~crashed
        self.speed[crashed] = 0.0
        reached = self.alive & (self.next_checkpoint_distance < CHECKPOINT_RADIUS)
        self.score += reached
        gained[:] = reached
        obs[live, :5] = read_sensors(self.grid, x, y, self.angle[live])
        obs[live, 5] = self.speed[live] / self.params[MAX_SPEED, live]
        return int(self.alive.sum())


def laps(score, k: int):
    """Laps completed at a score (an int or an array) on a track of k checkpoints: the first
    checkpoint counted is the spawn's own, so the first lap closes at k + 1."""
    return np.maximum(np.asarray(score) - 1, 0) // k


def rank(score: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """Indices of cars, best first: more checkpoints first; ties go to the car closer to
    its next checkpoint; remaining ties to the lower index."""
    return np.lexsort((np.arange(len(score)), distance, -np.asarray(score)))


def as_actions(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """Actions a user passed (the gymnasium env's) as float64 numbers of ``shape``;
    ActionError for a string, a dict, an object, a ragged list or another shape, the message
    giving the shape as passed. (World.step, on the hot path, only converts and checks the
    shape.)"""
    expected = f"expected numbers of shape {shape}: steer, throttle"
    try:
        array = None if isinstance(value, str | bytes | dict) else np.asarray(value)
    except (TypeError, ValueError):  # a ragged list, say
        array = None
    if array is None or array.dtype.kind not in "biuf":
        given = "" if array is None or array.ndim == 0 else f" of shape {array.shape}"
        raise ActionError(f"{name}: {type(value).__name__} value{given}, not numbers; "
                          f"{expected}")
    if array.shape != shape:
        raise ActionError(f"{name}: shape {array.shape}; {expected}")
    return array.astype(np.float64)


def _raise_bad_action(actions: np.ndarray, row: int) -> None:
    raise ActionError(
        f"actions: row {row} is {actions[row].tolist()}; steer and throttle must be finite "
        "numbers (steer in [-1, 1], throttle in [0, 1]; finite values outside are clipped)"
    )
