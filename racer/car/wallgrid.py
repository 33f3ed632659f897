"""A uniform grid over a track's walls: for each cell, every wall segment a ray or the car's
body could touch from anywhere in that cell. A tick then tests a car against a few dozen
nearby segments, so its cost does not grow with the length of the track."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from racer.car import fast
from racer.car.params import MAX_RAY_LENGTH

CELL_SIZE = 128.0
"""Grid cell edge (px)."""

FAR = 1.0e9
"""The padding segment lies this far away: no ray or car ever reaches it."""


@dataclass(eq=False)
class WallGrid:
    """Wall segments bucketed by grid cell.

    segments:   (M + 1, 7) float64, rows (x0, y0, x1, y1, x1 - x0, y1 - y0, 1 / length^2),
                px and px^-2 (0 for a point); row M is a far-away pad.
    cell_start: (C + 1,) int64, segments of cell c are cell_segs[cell_start[c]:cell_start[c+1]].
    cell_segs:  (nnz,) int64 indices into segments, ascending within a cell.
    padded:     (C, S) int64, the same lists padded with M, for the vectorized numpy path.
    origin (x, y) px of cell (0, 0)'s corner, cell size px, nx by ny cells (C = nx * ny).
    """

    segments: np.ndarray
    cell_start: np.ndarray
    cell_segs: np.ndarray
    origin_x: float
    origin_y: float
    cell: float
    nx: int
    ny: int

    @classmethod
    def build(cls, walls: np.ndarray, reach: float = MAX_RAY_LENGTH,
              cell: float = CELL_SIZE) -> WallGrid:
        """walls: (M, 2, 2) px. reach: the farthest a query looks from a car (px)."""
        walls = np.ascontiguousarray(walls, dtype=np.float64).reshape(-1, 4)
        # Anything within `reach` of a point in the cell is within this of the cell's centre.
        radius = reach + cell * math.sqrt(0.5)
        if fast.AVAILABLE:
            segments, start, segs, ox, oy, nx, ny = fast.build_grid(walls, radius, float(cell), FAR)
            return cls(segments, start, segs, ox, oy, float(cell), nx, ny)
        lo = walls.reshape(-1, 2, 2).min(axis=1) - radius
        hi = walls.reshape(-1, 2, 2).max(axis=1) + radius
        origin = lo.min(axis=0)
        nx, ny = (np.floor((hi.max(axis=0) - origin) / cell).astype(np.int64) + 1).tolist()
        ends = np.vstack([walls, [[FAR, FAR, FAR, FAR + 1.0]]])
        delta = ends[:, 2:] - ends[:, :2]
        length2 = (delta * delta).sum(axis=1)
        inverse = np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0)
        segments = np.column_stack([ends, delta, inverse])
        cell_start, cell_segs = _grid_lists(walls, origin, cell, nx, ny, lo, hi, radius)
        return cls(segments, cell_start, cell_segs, float(origin[0]), float(origin[1]),
                   float(cell), int(nx), int(ny))

    @functools.cached_property
    def meta(self) -> np.ndarray:
        """(5,) float64: origin x, origin y, 1 / cell size, nx, ny, indexed by fast.ORIGIN_X ..
        fast.NY (the compiled tick's layout)."""
        meta = np.empty(5)
        meta[[fast.ORIGIN_X, fast.ORIGIN_Y, fast.INV_CELL, fast.NX, fast.NY]] = (
            self.origin_x, self.origin_y, 1.0 / self.cell, self.nx, self.ny)
        return meta

    @functools.cached_property
    def padded(self) -> np.ndarray:
        """(C, S) int64: each cell's list padded with the far segment's index, for numpy."""
        counts = np.diff(self.cell_start)
        cell_id = np.repeat(np.arange(len(counts)), counts)
        rank = np.arange(len(self.cell_segs)) - self.cell_start[cell_id]
        padded = np.full((len(counts), max(1, int(counts.max(initial=0)))),
                         len(self.segments) - 1, dtype=np.int64)
        padded[cell_id, rank] = self.cell_segs
        return padded

    def cell_of(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N,) flat cell index of each point, clamped to the grid."""
        cx = np.clip(((x - self.origin_x) / self.cell).astype(np.int64), 0, self.nx - 1)
        cy = np.clip(((y - self.origin_y) / self.cell).astype(np.int64), 0, self.ny - 1)
        return cy * self.nx + cx


def point_segment_distance(px: np.ndarray, py: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance (px) from points (px, py) to segments seg[..., (x0, y0, x1, y1)], broadcast."""
    return np.sqrt(squared_distance(px, py, seg))


def squared_distance(px: np.ndarray, py: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Squared distance (px^2) from points to segments, as point_segment_distance."""
    ax, ay = seg[..., 0], seg[..., 1]
    ex, ey = seg[..., 2] - ax, seg[..., 3] - ay
    wx, wy = px - ax, py - ay
    length2 = ex * ex + ey * ey
    u = np.clip((wx * ex + wy * ey) / np.where(length2 > 0.0, length2, 1.0), 0.0, 1.0)
    dx, dy = wx - u * ex, wy - u * ey
    return dx * dx + dy * dy


def _grid_lists(walls: np.ndarray, origin: np.ndarray, cell: float, nx: int, ny: int,
                lo: np.ndarray, hi: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The numpy WallGrid.build: (cell_start (C+1,), cell_segs), as fast.grid_lists."""
    c0 = np.floor((lo - origin) / cell).astype(np.int64)
    c1 = np.floor((hi - origin) / cell).astype(np.int64)
    span = c1 - c0 + 1
    per_seg = span[:, 0] * span[:, 1]
    seg = np.repeat(np.arange(len(walls)), per_seg)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(per_seg) - per_seg, per_seg)
    cx = c0[seg, 0] + k % span[seg, 0]
    cy = c0[seg, 1] + k // span[seg, 0]
    centre_x = origin[0] + (cx + 0.5) * cell
    centre_y = origin[1] + (cy + 0.5) * cell
    keep = squared_distance(centre_x, centre_y, walls[seg]) <= radius * radius
    seg, cell_id = seg[keep], (cy * nx + cx)[keep]
    order = np.lexsort((seg, cell_id))
    counts = np.bincount(cell_id, minlength=nx * ny)
    cell_start = np.zeros(nx * ny + 1, dtype=np.int64)
    np.cumsum(counts, out=cell_start[1:])
    return cell_start, seg[order].astype(np.int64)
