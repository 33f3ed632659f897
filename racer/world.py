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

The tick is one call for every car: compiled (racer/car/fast.py, ``backend="numba"``) or
its numpy reference (racer/car/reference.py, ``backend="numpy"``); the tests hold the two
to 1e-9 px at every tick of full rollouts.

Several tracks (``World([t0, t1, ...], n_cars)``): car i races track ``track_index[i]``
(contiguous blocks by default), K is its track's, and that one call advances every car of
every track; cars never interact, so each drives exactly as it would in a World of its
own track. ``reset_tracks`` puts the cars of some tracks back on the start, on new tracks if
given; ``track_view(t)`` reads the cars of track t as a one-track World would show them.
Each track's race ends on its own (``StepResult.tracks_done``): when all its cars have
crashed or ``max_ticks`` have passed since its last reset (``track_ticks``). The tracks'
bookkeeping (roads, their packing for the compiled tick, reset ticks) is a RacedTracks
(racer/raced_tracks.py), ``raced_tracks``; ``track``, ``grid`` and ``checkpoints``, the one
track's, raise MultipleTracksError on a World of several.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from racer.car import fast, reference
from racer.car.params import OBS_SIZE, CarParams, params_array
from racer.car.road import Road
from racer.car.score import rank
from racer.car.wallgrid import WallGrid
from racer.errors import ActionError
from racer.raced_tracks import MultipleTracksError, RacedTracks, track_list

__all__ = ["EPISODE_TICKS", "TICKS_PER_SECOND", "MultipleTracksError", "StepResult",
           "TrackView", "World", "as_actions"]

TICKS_PER_SECOND = 40
EPISODE_TICKS = 1200


class _StepFields(NamedTuple):
    obs: np.ndarray
    gained: np.ndarray
    crashed: np.ndarray
    done: bool


class StepResult(_StepFields):
    """What one tick did: the tuple (obs, gained, crashed, done). obs (N, 6) float32;
    gained (N,) int64 checkpoints reached this tick; crashed (N,) bool, cars that crashed
    this tick; done: every track's race is over (for one track: all its cars crashed or time
    is up). And, outside the tuple, ``tracks_done`` (T,) bool, read-only: the race of each
    track is over, all its cars crashed or ``max_ticks`` since its last reset (``done`` is
    ``tracks_done.all()``)."""

    tracks_done: np.ndarray

    def __new__(cls, obs: np.ndarray, gained: np.ndarray, crashed: np.ndarray, done: bool,
                tracks_done: np.ndarray | None = None) -> StepResult:
        result = _new_tuple(cls, (obs, gained, crashed, done))
        result.tracks_done = np.array([bool(done)]) if tracks_done is None else tracks_done
        return result

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, tracks_done={self.tracks_done!r})"


_new_tuple = tuple.__new__
"""StepResult's tuple without the call of its __new__ (World.step, every tick)."""


class World:
    """N cars on one track or on T tracks. ``tracks``: a Track, or a sequence of T Tracks
    (the same Track may appear several times); ``track_index`` (N,) ints in [0, T): each
    car's track, by default T contiguous blocks of N / T cars; ``max_ticks``: the ticks a
    track's race lasts at most. ``backend``: "numba" (the compiled tick, car/fast.py),
    "numpy" (its reference, car/reference.py), or "auto" (numba where it is installed)."""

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
        tracks = track_list(tracks)
        self.backend = backend
        self.n_cars = n_cars
        self._max_ticks = max_ticks
        self.params = params_array(params, n_cars)
        self.raced_tracks = RacedTracks(tracks, n_cars, track_index,
                                        compiled=backend == "numba")
        """The tracks raced, their roads, packing and reset ticks (racer/raced_tracks.py)."""
        self.track_index = self.raced_tracks.track_index
        """(N,) int64: the track of each car, an index into ``tracks``."""
        self._all = np.arange(n_cars)
        self._state = np.zeros((4, n_cars))
        self.x, self.y, self.angle, self.speed = self._state
        self.alive = np.ones(n_cars, dtype=bool)
        self.score = np.zeros(n_cars, dtype=np.int64)
        self._obs = np.zeros((n_cars, OBS_SIZE), dtype=np.float32)
        self._quads = np.full(n_cars, -1, dtype=np.int64)  # where each car was: a guess
        self._scratch = np.empty((3, OBS_SIZE - 1))  # the compiled tick's work space
        self.tick = 0
        self.n_alive = n_cars
        self._several = self.raced_tracks.n_tracks > 1
        self.reset()

    # ------------------------------------------------------------------ tracks and resets

    @property
    def tracks(self) -> list:
        """The T tracks raced (``track_index`` indexes them)."""
        return self.raced_tracks.tracks

    @property
    def roads(self) -> list[Road]:
        """What the compiled tick reads of each track (racer/car/road.py)."""
        return self.raced_tracks.roads

    @property
    def n_tracks(self) -> int:
        return self.raced_tracks.n_tracks

    @property
    def track(self):
        """The track every car races (MultipleTracksError when they race several)."""
        return self.tracks[self.raced_tracks.same_track("track")]

    @property
    def grid(self) -> WallGrid:
        """The wall grid of ``track`` (MultipleTracksError when they race several)."""
        return self.grids[self.raced_tracks.same_track("grid")]

    @property
    def grids(self) -> list[WallGrid]:
        """The wall grid of each track (what the numpy reference reads), built on first use."""
        return self.raced_tracks.grids

    @property
    def checkpoints(self) -> np.ndarray:
        """(K, 2) float64 px: the checkpoints of ``track`` (MultipleTracksError when they
        race several)."""
        return self.raced_tracks.checkpoints[self.raced_tracks.same_track("checkpoints")]

    @property
    def checkpoint_count(self) -> np.ndarray:
        """(N,) int64: K, the checkpoints of each car's track."""
        return self.raced_tracks.checkpoint_count.copy()

    @property
    def track_ticks(self) -> np.ndarray:
        """(T,) int64: ticks since each track's cars were last put on the start."""
        return self.tick - self.raced_tracks.started

    @property
    def max_ticks(self) -> int:
        """The ticks a track's race lasts at most, from its reset."""
        return self._max_ticks

    @max_ticks.setter
    def max_ticks(self, ticks: int) -> None:
        self._max_ticks = ticks
        self._refresh_done(reset=True)

    def reset(self, tracks=None) -> np.ndarray:
        """Every car back to its track's spawn at rest, alive, score 0, tick 0; optionally on
        new tracks (a Track for every car, or T Tracks, one per track index). Returns the
        first observation (N, 6)."""
        if tracks is not None:
            tracks = track_list(tracks)
            if len(tracks) == 1:
                tracks = tracks * self.n_tracks
            if len(tracks) != self.n_tracks:
                raise ValueError(f"{len(tracks)} tracks for a World of {self.n_tracks}")
            self.raced_tracks.put(range(len(tracks)), tracks)
        self.tick = 0
        self.raced_tracks.started[:] = 0
        self._put_on_start(range(self.n_tracks), self._all)
        return self._obs.copy()

    def reset_tracks(self, tracks: Sequence[int], new=None) -> np.ndarray:
        """The cars of the tracks at indices ``tracks`` back to their spawn at rest, alive,
        score 0, optionally each on a new track (``new``: one Track per index); the other
        cars go on as they were, and ``tick`` goes on counting (``track_ticks`` restarts
        for those, and so does the time their race may last). Returns the observation
        (N, 6)."""
        tracks = [int(t) for t in tracks]
        if new is not None:
            new = track_list(new)
            if len(new) != len(tracks):
                raise ValueError(f"{len(new)} new tracks for {len(tracks)} track indices")
            self.raced_tracks.put(tracks, new)
        self.raced_tracks.started[tracks] = self.tick
        self._put_on_start(tracks, self.raced_tracks.cars_of(tracks))
        return self._obs.copy()

    def park(self, cars) -> None:
        """Stop ``cars`` (indices or an (N,) mask) where they are, out of the race as a
        crashed car is (``alive`` False, speed 0, score kept) until ``reset``: a race's
        finished cars (racer/race/race.py). The race may end with them (``done``)."""
        self.alive[cars] = False
        self.speed[cars] = 0.0
        self.n_alive = int(np.count_nonzero(self.alive))
        self._refresh_done()

    def track_view(self, track: int) -> TrackView:
        """The cars of track index ``track``, read as a World of that track alone."""
        return TrackView(self, track)

    def _put_on_start(self, tracks: Sequence[int], cars: np.ndarray) -> None:
        """The cars of ``tracks`` (``cars``: all of them, in order) on their spawn."""
        raced = self.raced_tracks
        for t in tracks:
            sx, sy, sa = raced.tracks[t].spawn
            own = raced.cars[t]  # most often a slice: cheaper to write than an index array
            self._state[:, own] = np.array([sx, sy, sa % 360.0, 0.0])[:, None]
            self.alive[own] = True
            self.score[own] = 0
            self._obs[own] = 0.0
        self.n_alive = int(np.count_nonzero(self.alive))
        if self.backend == "numba":
            p = raced.pack
            fast.sense_cars(cars, self._state, self.params, self.track_index, p.meta,
                            p.segments, p.cell_start, p.cell_segs, p.sections,
                            p.quad_start, p.quad_list, self._quads, self._obs,
                            self._scratch)
        else:
            reference.sense(cars, self._state, self.params, self.track_index, raced.grids,
                            self._obs)
        self._refresh_done(reset=True)

    def _refresh_done(self, reset: bool = False) -> None:
        """Each track's end, read again: at a reset, and on a tick where a car crashed or a
        track's time may have run out (``_recheck``), so that other ticks pay nothing."""
        self._tracks_done, self._done, self._recheck = self.raced_tracks.done(
            self.tick, self.alive, self.n_alive, self._max_ticks, reset=reset)

    # ------------------------------------------------------------------------- the race

    def observe(self) -> np.ndarray:
        """(N, 6) float32: the 5 readings in [0, 1], left to right, and speed / max_speed."""
        return self._obs.copy()

    @property
    def next_checkpoint(self) -> np.ndarray:
        """(N,) int: the index of the checkpoint each car must reach next, ``score % K``
        (K of the car's own track)."""
        return self.score % self.raced_tracks.checkpoint_count

    @property
    def next_checkpoint_distance(self) -> np.ndarray:
        """(N,) px from each car to the checkpoint it must reach next: the score's tie-break."""
        raced = self.raced_tracks
        nxt = raced.pack.checkpoints[raced.checkpoint_base + self.next_checkpoint]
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
        raced = self.raced_tracks
        p = raced.pack
        if self.backend == "numba":
            n_alive = fast.tick(self._state, self.alive, self.score, self.params, actions,
                                self.track_index, p.meta, p.segments, p.cell_start,
                                p.cell_segs, p.sections, p.quad_start, p.quad_list,
                                self._quads, p.checkpoints, obs, gained, crashed,
                                self._scratch)
        else:
            n_alive = reference.tick(self._state, self.alive, self.score, self.params,
                                     actions, self.track_index, raced.grids,
                                     raced.checkpoint_count, raced.checkpoint_base,
                                     p.checkpoints, obs, gained, crashed)
        if n_alive < 0:
            _raise_bad_action(actions, -n_alive - 1)
        # A track's race may be over where a car crashed (on one track: where none is left)
        # or where its time may be up; other ticks leave the flags as they are.
        ended = n_alive != self.n_alive and (n_alive == 0 or self._several)
        self.n_alive = n_alive
        self.tick += 1
        if ended or self.tick >= self._recheck:
            self._refresh_done()
        result = _new_tuple(StepResult, (obs.copy(), gained, crashed, self._done))
        result.tracks_done = self._tracks_done
        return result


class TrackView:
    """The cars of one track of a World, read as a World of that track alone would show
    them (the arrays are the World's rows of those cars; a contiguous block reads them
    in place): what a brain's ``finish``, a reward or a renderer of one race reads."""

    n_tracks = 1

    def __init__(self, world: World, index: int) -> None:
        self.world = world
        self.index = index
        self.track = world.tracks[index]
        self.checkpoints = world.raced_tracks.checkpoints[index]
        self._cars = world.raced_tracks.cars[index]
        self.n_cars = len(world._all[self._cars])
        self.max_ticks = world.max_ticks

    def __getattr__(self, name: str):  # x, y, angle, speed, alive, score, next_checkpoint..
        if name in _PER_CAR:
            return getattr(self.world, name)[self._cars]
        raise AttributeError(name)

    @property
    def tracks(self) -> list:
        """[track], as a World of one track lists it."""
        return [self.track]

    @property
    def track_index(self) -> np.ndarray:
        """(n,) int64 zeros: every car races ``track``."""
        return np.zeros(self.n_cars, dtype=np.int64)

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
