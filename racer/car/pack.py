"""The wall grids and checkpoints of several tracks packed into flat arrays, so that one
compiled tick advances the cars of every track at once (car i reads the track of its slot,
``track_index[i]``, through that slot's row of ``meta``).

Each slot owns a region of every array, with some room to spare: replacing a slot's track
(a vector env's sub-env resetting onto a new track) writes that region in place, and the
arrays are laid out again only when a new track does not fit its slot's region (then every
region grows to hold the largest track seen, and a quarter more).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racer.car.fast import CELL, CELL_BASE, CP_BASE, CP_COUNT, META_SIZE, NX, NY, ORIGIN_X, ORIGIN_Y
from racer.car.wallgrid import WallGrid

SLACK = 4
"""A region holds its track's size plus 1/SLACK more, for the next track of that slot."""


def _sizes(grid: WallGrid, checkpoints: np.ndarray) -> np.ndarray:
    """(4,) what a slot needs: segment rows, cell_start entries, cell_segs entries, checkpoints."""
    return np.array([len(grid.segments), len(grid.cell_start), len(grid.cell_segs),
                     len(checkpoints)], dtype=np.int64)


class TrackPack:
    """T slots of (WallGrid, checkpoints (K, 2) px) in flat arrays, the compiled tick's layout:

    segments:    (S, 7) float64, the rows of every slot's WallGrid.segments.
    cell_start:  (C,) int64, slot t's cell c lists the segments
                 cell_segs[cell_start[b + c] : cell_start[b + c + 1]], b = meta[t, CELL_BASE];
                 the entries are indices into cell_segs (each slot's offset added).
    cell_segs:   (Z,) int64 indices into segments (each slot's offset added).
    checkpoints: (P, 2) float64, slot t's K = meta[t, CP_COUNT] from meta[t, CP_BASE] on.
    meta:        (T, META_SIZE) float64, per slot: the grid's origin, cell size, nx, ny
                 (fast.ORIGIN_X .. fast.NY) and the three offsets above.
    """

    def __init__(self, slots: Sequence[tuple[WallGrid, np.ndarray]]) -> None:
        self._sources = [(grid, np.ascontiguousarray(cps, dtype=np.float64))
                         for grid, cps in slots]
        self.meta = np.zeros((len(self._sources), META_SIZE))
        need = np.array([_sizes(*s) for s in self._sources]).reshape(-1, 4)
        self._layout(need + need // SLACK)

    @property
    def n_slots(self) -> int:
        return len(self._sources)

    def put(self, slot: int, grid: WallGrid, checkpoints: np.ndarray) -> None:
        """Slot ``slot`` races this grid and these checkpoints from now on."""
        checkpoints = np.ascontiguousarray(checkpoints, dtype=np.float64)
        self._sources[slot] = (grid, checkpoints)
        need = _sizes(grid, checkpoints)
        if (need > self._capacity[slot]).any():
            # Does not fit: lay every slot out again, each with room for the largest track
            # seen yet and some, so that the next tracks fit and this stays rare.
            largest = np.maximum(self._capacity.max(axis=0), need + need // SLACK)
            self._layout(np.maximum(self._capacity, largest))
        else:
            self._write(slot)

    def _layout(self, capacity: np.ndarray) -> None:
        """Allocate the arrays for slots of these capacities (T, 4) and write every slot."""
        self._capacity = capacity
        self._start = np.zeros_like(capacity)  # (T, 4) each region's first index
        np.cumsum(capacity[:-1], axis=0, out=self._start[1:])
        total = capacity.sum(axis=0) if len(capacity) else np.zeros(4, dtype=np.int64)
        self.segments = np.zeros((int(total[0]), 7))
        self.cell_start = np.zeros(int(total[1]), dtype=np.int64)
        self.cell_segs = np.zeros(int(total[2]), dtype=np.int64)
        self.checkpoints = np.zeros((int(total[3]), 2))
        for slot in range(self.n_slots):
            self._write(slot)

    def _write(self, slot: int) -> None:
        grid, checkpoints = self._sources[slot]
        s0, c0, z0, p0 = (int(v) for v in self._start[slot])
        m, c, z, k = (int(v) for v in _sizes(grid, checkpoints))
        self.segments[s0:s0 + m] = grid.segments
        self.cell_start[c0:c0 + c] = grid.cell_start + z0
        self.cell_segs[z0:z0 + z] = grid.cell_segs + s0
        self.checkpoints[p0:p0 + k] = checkpoints
        row = self.meta[slot]
        row[[ORIGIN_X, ORIGIN_Y, CELL, NX, NY]] = (grid.origin_x, grid.origin_y, grid.cell,
                                                   grid.nx, grid.ny)
        row[[CELL_BASE, CP_BASE, CP_COUNT]] = (c0, p0, k)
