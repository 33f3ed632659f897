"""RacedTracks: the tracks a World races and what its tick reads of them, kept up to date
as tracks are put on and the cars of some are put back on the start.

A World's cars race T tracks (T = 1 most often): car i races track ``track_index[i]``.
This keeps, for the World, each track's Road (built once per track object: a cache keyed by
``id(track)``), the TrackPack that lays every road and checkpoint list out for the compiled
tick, each car's checkpoint count K and where its track's checkpoints begin in the pack,
and the tick at which each track's cars were last put on the start. It is consulted when
tracks change or cars are reset; a tick reads only its arrays, and asks ``done`` for the
tracks' ends (one compiled pass) only on a tick where a car crashed or a track's time may
be up.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racer.car import fast, reference
from racer.car.pack import TrackPack
from racer.car.road import Road
from racer.car.wallgrid import WallGrid


class MultipleTracksError(ValueError):
    """A reading of the one track a World races (``World.track``, ``.grid``,
    ``.checkpoints``) on a World that races several: a programming error, not a user's. (Not
    an AttributeError: ``hasattr(world, "track")`` would read it as a missing attribute.)"""


class RacedTracks:
    """The T tracks of a World of N cars and what its tick reads of them.

    tracks: T Tracks (anything with walls, checkpoints and spawn; one may appear several
    times); track_index: (N,) ints in [0, T), each car's track, by default T contiguous
    blocks of N / T cars; compiled: for the compiled tick (car/fast.py), whose roads walk
    their quads and whose pass reads the tracks' ends, else for its numpy reference (which
    reads WallGrids only, car/reference.py).

    Arrays (updated in place, so a World may hold them): ``track_index`` (N,) int64;
    ``checkpoint_count`` (N,) int64, K of each car's track; ``checkpoint_base`` (N,) int64,
    where its checkpoints begin in ``pack.checkpoints``; ``started`` (T,) int64, the World
    tick of each track's last reset. Lists over tracks: ``tracks``, ``roads``,
    ``checkpoints`` ((K, 2) float64 px each); ``cars[t]``: the cars of track t, a slice
    where they are a contiguous block, else their indices.
    """

    def __init__(self, tracks: Sequence, n_cars: int,
                 track_index: Sequence[int] | np.ndarray | None = None, *,
                 compiled: bool = True) -> None:
        tracks = track_list(tracks)
        self.compiled = compiled and fast.AVAILABLE
        self._track_ends = fast.track_ends if self.compiled else reference.track_ends
        self._ends = np.zeros(len(tracks), dtype=bool)  # track_ends' output
        self._over = -1  # how many tracks' races are over, in _flags
        self._flags = self._ends  # the latest flags (done() makes them at the first reset)
        self.track_index = _track_index(track_index, len(tracks), n_cars)
        self.cars = [_cars_of(self.track_index, t) for t in range(len(tracks))]
        self.checkpoint_count = np.ones(n_cars, dtype=np.int64)
        self.checkpoint_base = np.zeros(n_cars, dtype=np.int64)
        self.started = np.zeros(len(tracks), dtype=np.int64)
        self._roads: dict[int, tuple[object, Road]] = {}  # id(track) -> (track, road)
        self.tracks: list = []
        self.roads: list[Road] = []
        self.checkpoints: list[np.ndarray] = []
        for t, track in enumerate(tracks):
            self.tracks.append(track)
            self.roads.append(self.road_of(track))
            self.checkpoints.append(np.ascontiguousarray(track.checkpoints, dtype=np.float64))
            self.checkpoint_count[self.cars[t]] = len(self.checkpoints[t])
        self.pack = TrackPack(list(zip(self.roads, self.checkpoints, strict=True)))
        self._bases()

    @property
    def n_tracks(self) -> int:
        return len(self.tracks)

    @property
    def grids(self) -> list[WallGrid]:
        """The WallGrid of each track (what the numpy reference reads), built on first use."""
        return [road.wall_grid for road in self.roads]

    def same_track(self, what: str) -> int:
        """The index of the one track every car races (0); MultipleTracksError, naming
        ``what`` was read, where they race several."""
        first = self.tracks[0]
        if any(t is not first for t in self.tracks):
            raise MultipleTracksError(
                f"World.{what}: this World races {self.n_tracks} tracks, not one; read "
                "world.tracks[t] (and world.track_index, each car's t), or "
                "world.track_view(t) for the cars of track t as a World of their own")
        return 0

    def put(self, indices: Sequence[int], tracks: Sequence) -> None:
        """Track index indices[j] races tracks[j] from now on (its cars keep their state)."""
        laid_out = False
        for t, track in zip(indices, tracks, strict=True):
            road = self.road_of(track)  # the same track too: it stays in the cache
            if track is self.tracks[t]:
                continue
            checkpoints = np.ascontiguousarray(track.checkpoints, dtype=np.float64)
            self.tracks[t], self.roads[t], self.checkpoints[t] = track, road, checkpoints
            laid_out |= self.pack.put(t, road, checkpoints)
            self.checkpoint_count[self.cars[t]] = len(checkpoints)
        if laid_out:  # a slot's checkpoints move only when the pack is laid out again
            self._bases()

    def cars_of(self, indices: Sequence[int]) -> np.ndarray:
        """(n,) int64: the cars of the tracks at ``indices``, track after track."""
        every = np.arange(len(self.track_index))
        return np.concatenate([every[self.cars[t]] for t in indices] or [every[:0]])

    def road_of(self, track) -> Road:
        """The road of a track, built once per track object (kept for the last few)."""
        key = id(track)
        if key in self._roads and self._roads[key][0] is track:
            self._roads[key] = self._roads.pop(key)  # most recently used last
            return self._roads[key][1]
        road = Road.build(track, walk=self.compiled)
        self._roads[key] = (track, road)
        while len(self._roads) > 2 * len(self.cars) + 8:
            del self._roads[next(iter(self._roads))]
        return road

    def done(self, tick: int, alive: np.ndarray, n_alive: int, max_ticks: int, *,
             reset: bool = False) -> tuple[np.ndarray, bool, int]:
        """Which tracks' races are over at World tick ``tick``: (T,) bool, read-only, true
        where every car of the track has crashed (``alive`` (N,) bool, ``n_alive`` of them
        true) or ``max_ticks`` have passed since its reset; whether all are; and the next
        tick at which a track not over runs out of time. One track: a few int comparisons;
        several: one compiled pass (car/fast.py; car/reference.py without numba).

        Between two resets a race once over stays over (no car comes back to life), so the
        flags change only when their count does: then they are a new array, else the same
        one again. ``reset``: cars were put on the start, read them afresh."""
        if len(self._ends) == 1:
            began = int(self.started[0])
            if n_alive == 0 or tick - began >= max_ticks:
                return _OVER, True, fast.NEVER
            return _RACING, False, began + max_ticks
        over, recheck = self._track_ends(alive, self.track_index, self.started, tick,
                                         max_ticks, self._ends)
        if reset or over != self._over:
            self._over = over
            self._flags = self._ends.copy()
            self._flags.flags.writeable = False
        return self._flags, over == len(self._ends), recheck

    def _bases(self) -> None:
        self.checkpoint_base[:] = self.pack.meta[self.track_index, fast.CP_BASE].astype(np.int64)


_OVER, _RACING = np.array([True]), np.array([False])
"""One track's flags, over or not (read-only)."""
_OVER.flags.writeable = _RACING.flags.writeable = False


def track_list(tracks) -> list:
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
