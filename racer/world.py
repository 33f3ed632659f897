"""World: N cars on one Track or on several, advanced one fixed tick at a time, with
checkpoint scoring.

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

Several tracks (``World([t0, t1, ...], n_cars)``): car i races track ``track_index[i]``
(contiguous blocks by default), K is its track's, and one compiled call advances every car
of every track; cars never interact, so each drives exactly as it would in a World of its
own track. ``reset_tracks`` puts the cars of some tracks back on the start, on new tracks if
given; ``track_view(t)`` reads the cars of track t as a one-track World would show them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from racer.car import fast
from racer.car.pack import TrackPack
from racer.car.params import (
    CAR_RADIUS,
    CHECKPOINT_RADIUS,
    MAX_SPEED,
    OBS_SIZE,
    CarParams,
    params_array,
)
from racer.car.physics import move_cars
from racer.car.road import Road
from racer.car.score import rank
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
    """N cars on one track or on T tracks. ``tracks``: a Track, or a sequence of T Tracks
    (the same Track may appear several times); ``track_index`` (N,) ints in [0, T): each
    car's track, by default T contiguous blocks of N / T cars. ``backend``: "numba"
    (compiled tick), "numpy", or "auto"."""

    def __init__(self, tracks, n_cars: int,
                 params: CarParams | Sequence[CarParams] | None = None, *,
                 track_index: Sequence[int] | np.ndarray | None = None,
                 max_ticks: int = EPISODE_TICKS, backend: str = "auto") -> None:
        if n_cars < 1:
            raise ValueError(f"n_cars must be at least 1, got {n_cars}")
        if backend == "auto":
            backend = "numba" if fast.AVAILABLE else "numpy"
        if backend not in ("numba", "numpy") or (backend == "numba" and not fast.AVAILABLE):
            raise ValueError(f"backend {backend!r} is not available")
        tracks = _track_list(tracks)
        self.backend = backend
        self.n_cars = n_cars
        self.max_ticks = max_ticks
        self.params = params_array(params, n_cars)
        self.track_index = _track_index(track_index, len(tracks), n_cars)
        """(N,) int64: the track of each car, an index into ``tracks``."""
        self._cars = [_cars_of(self.track_index, t) for t in range(len(tracks))]
        self._all = np.arange(n_cars)
        self._state = np.zeros((4, n_cars))
        self.x, self.y, self.angle, self.speed = self._state
        self.alive = np.ones(n_cars, dtype=bool)
        self.score = np.zeros(n_cars, dtype=np.int64)
        self._k = np.ones(n_cars, dtype=np.int64)  # (N,) checkpoints of each car's track
        self._cp_base = np.zeros(n_cars, dtype=np.int64)  # (N,) where they begin in the pack
        self._roads: dict[int, tuple[object, Road]] = {}  # id(track) -> (track, road)
        self.tracks: list = []
        self.roads: list[Road] = []
        """What the compiled tick reads of each track (racer/car/road.py)."""
        self._checkpoints: list[np.ndarray] = []
        self._pack: TrackPack | None = None
        self._started = np.zeros(len(tracks), dtype=np.int64)  # tick of each track's reset
        self._obs = np.zeros((n_cars, OBS_SIZE), dtype=np.float32)
        self._quads = np.full(n_cars, -1, dtype=np.int64)  # where each car was: a guess
        self._scratch = np.empty((3, OBS_SIZE - 1))  # the compiled tick's work space
        self.tick = 0
        self.n_alive = n_cars
        self.reset(tracks)

    # ------------------------------------------------------------------ tracks and resets

    @property
    def n_tracks(self) -> int:
        return len(self.tracks)

    @property
    def track(self):
        """The track every car races (AttributeError when they race several)."""
        return self.tracks[self._same_track()]

    @property
    def grid(self) -> WallGrid:
        """The wall grid of ``track``."""
        return self.grids[self._same_track()]

    @property
    def grids(self) -> list[WallGrid]:
        """The wall grid of each track (what the numpy path reads), built on first use."""
        return [road.wall_grid for road in self.roads]

    @property
    def checkpoints(self) -> np.ndarray:
        """(K, 2) float64 px: the checkpoints of ``track``."""
        return self._checkpoints[self._same_track()]

    @property
    def checkpoint_count(self) -> np.ndarray:
        """(N,) int64: K, the checkpoints of each car's track."""
        return self._k.copy()

    @property
    def track_ticks(self) -> np.ndarray:
        """(T,) int64: ticks since each track's cars were last put on the start."""
        return self.tick - self._started

    def reset(self, tracks=None) -> np.ndarray:
        """Every car back to its track's spawn at rest, alive, score 0, tick 0; optionally on
        new tracks (a Track for every car, or T Tracks, one per track index). Returns the
        first observation (N, 6)."""
        if tracks is not None:
            tracks = _track_list(tracks)
            if len(tracks) == 1:
                tracks = tracks * max(1, self.n_tracks)
            if self._pack is not None and len(tracks) != self.n_tracks:
                raise ValueError(f"{len(tracks)} tracks for a World of {self.n_tracks}")
            self._set_tracks(range(len(tracks)), tracks)
        self.tick = 0
        self._started[:] = 0
        self._put_on_start(range(self.n_tracks), self._all)
        return self._obs.copy()

    def reset_tracks(self, tracks: Sequence[int], new=None) -> np.ndarray:
        """The cars of the tracks at indices ``tracks`` back to their spawn at rest, alive,
        score 0, optionally each on a new track (``new``: one Track per index); the other
        cars go on as they were, and ``tick`` goes on counting (``track_ticks`` restarts
        for those). Returns the observation (N, 6)."""
        tracks = [int(t) for t in tracks]
        if new is not None:
            new = _track_list(new)
            if len(new) != len(tracks):
                raise ValueError(f"{len(new)} new tracks for {len(tracks)} track indices")
            self._set_tracks(tracks, new)
        self._started[tracks] = self.tick
        cars = np.concatenate([self._all[self._cars[t]] for t in tracks] or [self._all[:0]])
        self._put_on_start(tracks, cars)
        return self._obs.copy()

    def track_view(self, track: int) -> TrackView:
        """The cars of track index ``track``, read as a World of that track alone."""
        return TrackView(self, track)

    def _same_track(self) -> int:
        first = self.tracks[0]
        if any(t is not first for t in self.tracks):
            raise AttributeError(f"this World races {self.n_tracks} tracks: see tracks, "
                                 "track_index and track_view()")
        return 0

    def _set_tracks(self, indices, tracks) -> None:
        """Track index indices[j] races tracks[j] from now on (its cars keep their state)."""
        laid_out = self._pack is None
        for t, track in zip(indices, tracks, strict=True):
            road = self._road_of(track)
            checkpoints = np.ascontiguousarray(track.checkpoints, dtype=np.float64)
            if t == len(self.tracks):  # building the World
                self.tracks.append(track)
                self.roads.append(road)
                self._checkpoints.append(checkpoints)
            else:
                if track is self.tracks[t]:
                    continue
                self.tracks[t], self.roads[t], self._checkpoints[t] = track, road, checkpoints
                if self._pack is not None:
                    laid_out |= self._pack.put(t, road, checkpoints)
            self._k[self._cars[t]] = len(checkpoints)
        if self._pack is None:
            self._pack = TrackPack(list(zip(self.roads, self._checkpoints, strict=True)))
        if laid_out:  # a slot's checkpoints move only when the pack is laid out again
            self._cp_base[:] = self._pack.meta[self.track_index, fast.CP_BASE].astype(np.int64)

    def _road_of(self, track) -> Road:
        """The road of a track, built once per track object (kept for the last few)."""
        key = id(track)
        if key in self._roads and self._roads[key][0] is track:
            self._roads[key] = self._roads.pop(key)  # most recently used last
            return self._roads[key][1]
        road = Road.build(track, walk=self.backend == "numba")
        self._roads[key] = (track, road)
        while len(self._roads) > 2 * len(self._cars) + 8:
            del self._roads[next(iter(self._roads))]
        return road

    def _put_on_start(self, tracks: Sequence[int], cars: np.ndarray) -> None:
        """The cars of ``tracks`` (``cars``: all of them, in order) on their spawn."""
        for t in tracks:
            sx, sy, sa = self.tracks[t].spawn
            own = self._cars[t]  # most often a slice: cheaper to write than an index array
            self._state[:, own] = np.array([sx, sy, sa % 360.0, 0.0])[:, None]
            self.alive[own] = True
            self.score[own] = 0
            self._obs[own] = 0.0
        self.n_alive = int(np.count_nonzero(self.alive))
        if self.backend == "numba":
            p = self._pack
            fast.sense_cars(cars, self._state, self.params, self.track_index, p.meta,
                            p.segments, p.cell_start, p.cell_segs, p.sections,
                            p.quad_start, p.quad_list, self._quads, self._obs,
                            self._scratch)
        else:
            for t, idx in self._by_track(cars):
                self._obs[idx, :5] = read_sensors(self.roads[t].wall_grid, self.x[idx],
                                                  self.y[idx], self.angle[idx])

    def _by_track(self, cars: np.ndarray):
        """(track index, the cars of ``cars`` on it) for each track with any."""
        if self.n_tracks == 1:
            return [(0, cars)]
        on = self.track_index[cars]
        return [(t, cars[on == t]) for t in np.unique(on).tolist()]

    # ------------------------------------------------------------------------- the race

    def observe(self) -> np.ndarray:
        """(N, 6) float32: the 5 readings in [0, 1], left to right, and speed / max_speed."""
        return self._obs.copy()

    @property
    def next_checkpoint(self) -> np.ndarray:
        """(N,) int: the index of the checkpoint each car must reach next, ``score % K``
        (K of the car's own track)."""
        return self.score % self._k

    @property
    def next_checkpoint_distance(self) -> np.ndarray:
        """(N,) px from each car to the checkpoint it must reach next: the score's tie-break."""
        nxt = self._pack.checkpoints[self._cp_base + self.next_checkpoint]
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
            p = self._pack
            n_alive = fast.tick(self._state, self.alive, self.score, self.params, actions,
                                self.track_index, p.meta, p.segments, p.cell_start,
                                p.cell_segs, p.sections, p.quad_start, p.quad_list,
                                self._quads, p.checkpoints, obs, gained, crashed,
                                self._scratch)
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
        crashed[:] = False
        for t, idx in self._by_track(live):
            grid = self.roads[t].wall_grid
            crashed[idx] = wall_clearance(grid, self.x[idx], self.y[idx]) < CAR_RADIUS
        self.alive &= ~crashed
        self.speed[crashed] = 0.0
        reached = self.alive & (self.next_checkpoint_distance < CHECKPOINT_RADIUS)
        self.score += reached
        gained[:] = reached
        for t, idx in self._by_track(live):
            obs[idx, :5] = read_sensors(self.roads[t].wall_grid, self.x[idx], self.y[idx],
                                        self.angle[idx])
        obs[live, 5] = self.speed[live] / self.params[MAX_SPEED, live]
        return int(self.alive.sum())


class TrackView:
    """The cars of one track of a World, read as a World of that track alone would show
    them (the arrays are the World's rows of those cars; a contiguous block reads them
    in place): what a brain's ``finish``, a reward or a renderer of one race reads."""

    def __init__(self, world: World, index: int) -> None:
        self.world = world
        self.index = index
        self.track = world.tracks[index]
        self.checkpoints = world._checkpoints[index]
        self._cars = world._cars[index]
        self.n_cars = len(world._all[self._cars])
        self.max_ticks = world.max_ticks

    def __getattr__(self, name: str):  # x, y, angle, speed, alive, score, next_checkpoint..
        if name in _PER_CAR:
            return getattr(self.world, name)[self._cars]
        raise AttributeError(name)

    @property
    def grid(self) -> WallGrid:
        """The track's wall grid (built on first use: the compiled tick does not read it)."""
        return self.world.roads[self.index].wall_grid

    @property
    def tick(self) -> int:
        return int(self.world.track_ticks[self.index])

    @property
    def n_alive(self) -> int:
        return int(self.alive.sum())

    @property
    def leader(self) -> int:
        return int(rank(self.score + self.alive * (10**9), self.next_checkpoint_distance)[0])

    def observe(self) -> np.ndarray:
        return self.world._obs[self._cars].copy()


_PER_CAR = frozenset({"x", "y", "angle", "speed", "alive", "score", "next_checkpoint",
                      "next_checkpoint_distance", "checkpoint_count"})


def _track_list(tracks) -> list:
    """A Track (anything with walls) as a list of one, else the sequence as a list."""
    if hasattr(tracks, "walls"):
        return [tracks]
    tracks = list(tracks)
    if not tracks:
        raise ValueError("a World needs at least one track")
    return tracks


def _track_index(track_index, n_tracks: int, n_cars: int) -> np.ndarray:
    if track_index is None:
        if n_cars % n_tracks:
            raise ValueError(f"{n_cars} cars do not split evenly over {n_tracks} tracks: "
                             "give track_index")
        return np.repeat(np.arange(n_tracks), n_cars // n_tracks)
    index = np.asarray(track_index)
    if (index.shape != (n_cars,) or index.dtype.kind not in "iu"
            or (n_cars and not 0 <= index.min() <= index.max() < n_tracks)):
        raise ValueError(f"track_index must be ({n_cars},) ints in [0, {n_tracks})")
    return np.ascontiguousarray(index, dtype=np.int64)


def _cars_of(track_index: np.ndarray, track: int) -> slice | np.ndarray:
    """The cars of one track: a slice when they are a contiguous block, else their indices."""
    cars = np.flatnonzero(track_index == track)
    if len(cars) and cars[-1] - cars[0] + 1 == len(cars):
        return slice(int(cars[0]), int(cars[-1]) + 1)
    return cars if len(cars) else slice(0, 0)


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
