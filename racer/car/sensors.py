"""Ray sensors and wall clearance, vectorized over N cars (the numpy reference tick's,
car/reference.py).

Each of the 5 rays (``RAY_ENDS``, in the car's frame) reads the distance from the car's
centre to the nearest wall along the ray, divided by the ray's length: 1.0 means no wall
within reach. Only the segments the ``WallGrid`` lists for the car's cell are tested.
"""

from __future__ import annotations

import numpy as np

from racer.car.params import RAY_ENDS
from racer.car.physics import DEG
from racer.car.wallgrid import WallGrid, point_segment_distance


def ray_vectors(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame ray vectors (dx, dy), each (N, 5) px, for cars facing angle (N,) degrees."""
    rad = angle * DEG
    c, s = np.cos(rad)[:, None], np.sin(rad)[:, None]
    forward, left = RAY_ENDS[:, 0], RAY_ENDS[:, 1]
    return forward * c - left * s, forward * s + left * c


def read_sensors(grid: WallGrid, x: np.ndarray, y: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 5) readings in [0, 1] for cars at x, y (N,) px facing angle (N,) degrees."""
    seg = grid.segments[grid.padded[grid.cell_of(x, y)]]  # (N, S, 4)
    ax = (seg[..., 0] - x[:, None])[:, None, :]  # (N, 1, S)
    ay = (seg[..., 1] - y[:, None])[:, None, :]
    ex = (seg[..., 2] - seg[..., 0])[:, None, :]
    ey = (seg[..., 3] - seg[..., 1])[:, None, :]
    dx, dy = ray_vectors(angle)
    dx, dy = dx[:, :, None], dy[:, :, None]  # (N, 5, 1)
    den = dx * ey - dy * ex  # (N, 5, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * ey - ay * ex) / den
        u = (ax * dy - ay * dx) / den
    hit = (den != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    return np.where(hit, t, 1.0).min(axis=2)


def wall_clearance(grid: WallGrid, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N,) distance (px) from each car's centre to the nearest wall within the grid's reach."""
    seg = grid.segments[grid.padded[grid.cell_of(x, y)]]  # (N, S, 4)
    return point_segment_distance(x[:, None], y[:, None], seg).min(axis=1)
