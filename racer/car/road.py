"""Road: what the compiled tick reads of one track, built once per track.

A walkable track (every quad between two cross-sections convex, racer/car/walk.py) gets a
fine grid (ROAD_CELL px): for each cell, the wall segments within a car's radius of any
point in it (the crash test) and the quads that meet it (where a car is); its rays walk
the quads. Any other track, and every track where numba is off, gets the WallGrid (each
cell listing every segment a ray could reach from it) that the numpy path reads too.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from racer.car import fast
from racer.car.params import CAR_RADIUS
from racer.car.wallgrid import FAR, WallGrid

ROAD_CELL = 64.0
"""Cell edge (px) of a walkable road's grid."""

_RADIUS = CAR_RADIUS + ROAD_CELL * math.sqrt(0.5)
"""Anything within CAR_RADIUS of a point in a cell is within this of the cell's centre."""


@dataclass(eq=False)
class Road:
    """segments, cell_start, cell_segs, origin, cell, nx, ny: as WallGrid's (for a
    walkable road the cells list the segments within CAR_RADIUS of the cell's points);
    sections (P, 4) px: each cross-section's left and right point (walk.LX ..); quad_start
    (C + 1,), quad_list: the quads meeting each cell; walkable: whose rays walk. A road
    that does not walk has no sections and no quad lists."""

    segments: np.ndarray
    cell_start: np.ndarray
    cell_segs: np.ndarray
    origin_x: float
    origin_y: float
    cell: float
    nx: int
    ny: int
    sections: np.ndarray
    quad_start: np.ndarray
    quad_list: np.ndarray
    walkable: bool
    walls: np.ndarray

    @classmethod
    def build(cls, track, walk: bool = True) -> Road:
        """The road of a Track (anything with walls; left and right to walk). walk: False
        for a road that never walks (the numpy path's World)."""
        walls = np.ascontiguousarray(track.walls, dtype=np.float64).reshape(-1, 4)
        left, right = getattr(track, "left", None), getattr(track, "right", None)
        if walk and fast.AVAILABLE and left is not None and right is not None:
            left = np.ascontiguousarray(left, dtype=np.float64)
            right = np.ascontiguousarray(right, dtype=np.float64)
            if (left.ndim == 2 and left.shape[1] == 2 and left.shape == right.shape
                    and len(walls) == 2 * len(left)):
                # sections, the walkable test, the grid and the quad lists in one call
                (walks, sections, segments, start, segs, ox, oy, nx, ny, quad_start,
                 quad_list) = fast.build_road(walls, left, right, _RADIUS, ROAD_CELL, FAR)
                if walks:
                    return cls(segments, start, segs, ox, oy, ROAD_CELL, nx, ny, sections,
                               quad_start, quad_list, True, walls)
        grid = WallGrid.build(walls)
        road = cls(grid.segments, grid.cell_start, grid.cell_segs, grid.origin_x,
                   grid.origin_y, grid.cell, grid.nx, grid.ny, np.zeros((0, 4)),
                   np.zeros(1, np.int64), np.zeros(0, np.int64), False, walls)
        road.__dict__["wall_grid"] = grid
        return road

    @functools.cached_property
    def wall_grid(self) -> WallGrid:
        """The track's WallGrid (what the numpy path and the debug view read), built on
        first use."""
        return WallGrid.build(self.walls)
