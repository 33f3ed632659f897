"""What RaceVectorEnv computes for all its sub-envs at once, as N RaceEnvs would one by one:
the progress reward's centre lines (one per sub-env's track) and the infos, batched the way
gymnasium's ``VectorEnv._add_info`` batches N RaceEnv infos (the same keys, dtypes and
``_key`` masks)."""

from __future__ import annotations

from typing import Any

import numpy as np

from racer.reward import CentreLine

FAR = 1.0e12
"""Where padding points lie (px): never the nearest point of a centre line."""


class CentreLines:
    """The centre lines of N sub-envs' tracks, padded to one length: ``position`` and
    ``gained`` of each sub-env's car, exactly as its own ``racer.reward.CentreLine``."""

    def __init__(self, n: int) -> None:
        self._lines: list[CentreLine | None] = [None] * n
        self._tracks: list[Any] = [None] * n
        self._alloc(1)

    def _alloc(self, q: int) -> None:
        n = len(self._lines)
        self.start = np.full((n, q, 2), FAR)
        self.delta = np.zeros((n, q, 2))
        self.delta[:, :, 0] = 1.0
        self.length2 = np.ones((n, q))
        self.offset = np.zeros((n, q))
        self.lap = np.ones(n)
        for i, line in enumerate(self._lines):
            if line is not None:
                self._write(i, line)

    def _write(self, i: int, line: CentreLine) -> None:
        q = len(line.start)
        self.start[i] = FAR
        self.delta[i] = (1.0, 0.0)
        self.length2[i] = 1.0
        self.offset[i] = 0.0
        self.start[i, :q], self.delta[i, :q] = line.start, line.delta
        self.length2[i, :q], self.offset[i, :q], self.lap[i] = line.length2, line.offset, line.lap

    def set(self, i: int, track) -> None:
        """Sub-env i races ``track`` from now on."""
        if self._tracks[i] is track:
            return
        line = CentreLine(track.centerline)
        self._lines[i], self._tracks[i] = line, track
        if len(line.start) > self.start.shape[1]:
            self._alloc(len(line.start))
        else:
            self._write(i, line)

    def position(self, envs: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(m,) px along its line of the car of each sub-env in ``envs``, at x, y (m,)."""
        start, delta, length2 = self.start[envs], self.delta[envs], self.length2[envs]
        wx = x[:, None] - start[:, :, 0]
        wy = y[:, None] - start[:, :, 1]
        u = np.clip((wx * delta[:, :, 0] + wy * delta[:, :, 1]) / length2, 0.0, 1.0)
        dx, dy = wx - u * delta[:, :, 0], wy - u * delta[:, :, 1]
        nearest = (dx * dx + dy * dy).argmin(axis=1)
        rows = np.arange(len(envs))
        return (self.offset[envs, nearest]
                + u[rows, nearest] * np.sqrt(length2[rows, nearest]))

    def gained(self, envs: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
        """(m,) px moved forward along each line, across its start line too."""
        lap = self.lap[envs]
        return (after - before + lap / 2) % lap - lap / 2


def car_infos(world, envs: np.ndarray | None, gained: np.ndarray, ticks: np.ndarray,
              seeds: np.ndarray) -> dict[str, np.ndarray]:
    """RaceEnv's info of the car of each sub-env in ``envs`` (None: every one; sub-env i
    races car i of ``world``, alone on its track), from this tick's ``gained`` and the
    sub-envs' ``ticks`` and track ``seeds`` (all (m,)): (m,) arrays of
    ``racer.env.race.car_info``'s keys, in the dtypes gymnasium batches those Python
    values into (ints int64, floats float64, ``crashed`` bool; ``lap_finished``, a numpy
    bool in RaceEnv's info, an object array; ``track_seed`` int64, or object where a
    track has no seed)."""
    every = slice(None) if envs is None else envs
    score = world.score[every]
    k = world.checkpoint_count[every]
    done = np.maximum(score - 1, 0)  # checkpoints past the spawn's (racer.world.laps)
    lap = done // k
    finished = (gained > 0) & (lap > np.maximum(done - gained, 0) // k)
    return {
        "score": score, "gained": gained.astype(np.int64), "tick": ticks.astype(np.int64),
        "lap": lap, "lap_finished": _NUMPY_BOOLS[finished.view(np.uint8)],
        "checkpoint": score % k, "checkpoints_per_lap": k, "progress": (done % k) / k,
        "crashed": ~world.alive[every], "x": world.x[every], "y": world.y[every],
        "angle": world.angle[every], "speed": world.speed[every], "track_seed": seeds,
    }


_NUMPY_BOOLS = np.array([np.False_, np.True_], dtype=object)
"""lap_finished's values as RaceEnv gives them, numpy bools, indexed by False / True."""


def batched(infos: dict[str, np.ndarray], envs: np.ndarray | None, n: int,
            into: dict[str, Any] | None = None) -> dict[str, Any]:
    """The vector env's info dict of these sub-envs' infos ((m,) arrays for the sub-envs
    ``envs``; None: all n): each key an (n,) array, zeros (None for objects) where a
    sub-env gave none, and its ``_key`` mask; added to ``into`` (an info dict of the same
    step) if given."""
    out = {} if into is None else into
    every_one = np.ones(n, dtype=bool)
    for key, values in infos.items():
        array = out.get(key)
        if envs is None and array is None:  # every sub-env: the values are the array
            out[key], out[f"_{key}"] = values, every_one.copy()
            continue
        if array is None:
            array = (np.full(n, None, dtype=object) if values.dtype == object
                     else np.zeros(n, dtype=values.dtype))
        every = slice(None) if envs is None else envs
        array[every] = values
        mask = out.get(f"_{key}")
        if mask is None:
            mask = np.zeros(n, dtype=bool)
        mask[every] = True
        out[key], out[f"_{key}"] = array, mask
    return out
