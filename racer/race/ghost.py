"""Your ghost: the best lap you drove on a track, kept as the car's pose per tick, replayed
as a translucent car in later races on that track.

Ghosts live in ``$RACER_HOME/ghosts/`` (default ``~/.racer/ghosts/``), one small .npz a
track (``seed-N.npz`` for a generated track, ``gates-HASH.npz`` for a track file): its
lap time ``lap_s`` and ``poses`` (T, 3): x, y, angle, one row a tick of the lap. A lap
replaces the ghost only when it is faster.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from racer.car.score import laps
from racer.errors import RacerError
from racer.files import atomic_write, read_npz
from racer.world import TICKS_PER_SECOND


def ghost_dir() -> Path:
    return Path(os.environ.get("RACER_HOME", Path.home() / ".racer")) / "ghosts"


def ghost_path(track) -> Path:
    if track.seed is not None:
        return ghost_dir() / f"seed-{track.seed}.npz"
    digest = hashlib.sha1(np.ascontiguousarray(track.gates, dtype=np.float64).tobytes())
    return ghost_dir() / f"gates-{digest.hexdigest()[:16]}.npz"


class Ghost:
    """A recorded lap: ``poses`` (T, 3) and its time ``lap_s``."""

    def __init__(self, poses: np.ndarray, lap_s: float) -> None:
        self.poses, self.lap_s = np.asarray(poses, dtype=np.float64), float(lap_s)

    def pose(self, ticks_into_lap: int) -> np.ndarray:
        """(x, y, angle) this many ticks into the lap (held at its end)."""
        return self.poses[min(max(ticks_into_lap, 0), len(self.poses) - 1)]

    @classmethod
    def load(cls, track) -> Ghost | None:
        """The track's ghost, or None when there is none (or it is unreadable: a ghost is
        never worth an error)."""
        path = ghost_path(track)
        if not path.is_file():
            return None
        try:
            data = read_npz(path, "a ghost", RacerError)
            poses, lap_s = data["poses"], float(data["lap_s"])
        except (RacerError, KeyError, ValueError, OSError):
            return None
        if poses.ndim != 2 or poses.shape[1] != 3 or not np.isfinite(poses).all():
            return None
        return cls(poses, lap_s)

    def save(self, track) -> Path:
        path = ghost_path(track)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda temp: np.savez(temp, poses=self.poses, lap_s=self.lap_s),
                     suffix=".npz")
        return path


class GhostRecorder:
    """Records car ``car``'s laps, tick by tick; keeps the track's ghost when a lap beats
    it. ``start(world)`` when a race begins, ``update(world)`` after every tick."""

    def __init__(self, car: int) -> None:
        self.car = car
        self.ghost: Ghost | None = None
        """The ghost to race against on this track (the best lap so far)."""
        self.lap_start = 0
        """The tick the car's current lap began."""
        self._poses: list[tuple[float, float, float]] = []
        self._laps = 0
        self._track = None

    def start(self, world) -> None:
        if world.track is not self._track or self.ghost is None:
            self._track, self.ghost = world.track, Ghost.load(world.track)
        self.lap_start, self._laps, self._poses = int(world.tick), 0, []

    def update(self, world) -> bool:
        """True when this tick closed a lap that became the ghost."""
        car = self.car
        if not world.alive[car]:
            return False
        self._poses.append((float(world.x[car]), float(world.y[car]),
                            float(world.angle[car])))
        done = int(laps(world.score[car], len(world.checkpoints)))
        if done == self._laps:
            return False
        self._laps = done
        lap_s = (world.tick - self.lap_start) / TICKS_PER_SECOND
        poses, self._poses = self._poses, []
        self.lap_start = int(world.tick)
        if self.ghost is None or lap_s < self.ghost.lap_s:
            self.ghost = Ghost(np.array(poses), lap_s)
            self.ghost.save(world.track)
            return True
        return False

    def pose(self, world) -> np.ndarray | None:
        """Where the ghost is now, in step with the car's lap; None without a ghost."""
        if self.ghost is None:
            return None
        return self.ghost.pose(int(world.tick) - self.lap_start - 1)  # poses[0]: its 1st tick
