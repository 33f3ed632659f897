"""The whole tick compiled with numba: physics, crash, scoring and rays for N cars in one
call. It mirrors the numpy path (physics.py, sensors.py, world.py) operation for operation;
the tests hold the two to 1e-9 over full rollouts. RACER_NO_NUMBA=1 turns it off."""

from __future__ import annotations

import math
import os

import numpy as np

from racer.car.params import CAR_RADIUS, CHECKPOINT_RADIUS, RAY_ENDS

try:
    if os.environ.get("RACER_NO_NUMBA"):
        raise ImportError("RACER_NO_NUMBA is set")
    from numba import njit
except ImportError:  # pragma: no cover - the numpy path serves
    njit = None

AVAILABLE = njit is not None

_DEG = math.pi / 180.0
_RAYS = np.ascontiguousarray(RAY_ENDS)


def _tick(state, alive, score, params, actions, segments, cell_start, cell_segs, grid,
          checkpoints, obs, gained, crashed):  # pragma: no cover - runs compiled
    """One tick in place. Returns -(row + 1) for the first non-finite action row (nothing
    changed then), else the number of cars alive after the tick."""
    n = alive.shape[0]
    for i in range(n):
        if not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return -(i + 1)
    ox, oy, size = grid[0], grid[1], grid[2]
    nx, ny = int(grid[3]), int(grid[4])
    k_count = checkpoints.shape[0]
    n_alive = 0
    for i in range(n):
        gained[i] = 0
        crashed[i] = False
        if not alive[i]:
            continue
        steer = min(max(actions[i, 0], -1.0), 1.0)
        throttle = min(max(actions[i, 1], 0.0), 1.0)
        speed = min(state[3, i] + params[0, i] * throttle, params[2, i]) * params[1, i]
        angle = (state[2, i] + params[3, i] * steer) % 360.0
        rad = angle * _DEG
        x = state[0, i] + speed * math.cos(rad)
        y = state[1, i] + speed * math.sin(rad)

        cx = min(max(int((x - ox) / size), 0), nx - 1)
        cy = min(max(int((y - oy) / size), 0), ny - 1)
        c = cy * nx + cx
        first, last = cell_start[c], cell_start[c + 1]

        clearance = np.inf
        for k in range(first, last):
            j = cell_segs[k]
            ax, ay = segments[j, 0], segments[j, 1]
            ex, ey = segments[j, 2] - ax, segments[j, 3] - ay
            wx, wy = x - ax, y - ay
            length2 = ex * ex + ey * ey
            u = (wx * ex + wy * ey) / (length2 if length2 > 0.0 else 1.0)
            u = min(max(u, 0.0), 1.0)
            dx, dy = wx - u * ex, wy - u * ey
            clearance = min(clearance, math.sqrt(dx * dx + dy * dy))

        if clearance < CAR_RADIUS:
            alive[i] = False
            crashed[i] = True
            speed = 0.0
        else:
            n_alive += 1
            nxt = (score[i] + 1) % k_count
            qx, qy = checkpoints[nxt, 0] - x, checkpoints[nxt, 1] - y
            if math.sqrt(qx * qx + qy * qy) < CHECKPOINT_RADIUS:
                score[i] += 1
                gained[i] = 1
        state[0, i], state[1, i], state[2, i], state[3, i] = x, y, angle, speed

        cos_a, sin_a = math.cos(rad), math.sin(rad)
        for r in range(_RAYS.shape[0]):
            rdx = _RAYS[r, 0] * cos_a - _RAYS[r, 1] * sin_a
            rdy = _RAYS[r, 0] * sin_a + _RAYS[r, 1] * cos_a
            best = 1.0
            for k in range(first, last):
                j = cell_segs[k]
                ax, ay = segments[j, 0] - x, segments[j, 1] - y
                ex, ey = segments[j, 2] - segments[j, 0], segments[j, 3] - segments[j, 1]
                den = rdx * ey - rdy * ex
                if den == 0.0:
                    continue
                t = (ax * ey - ay * ex) / den
                if t < 0.0 or t > best:
                    continue
                u = (ax * rdy - ay * rdx) / den
                if 0.0 <= u <= 1.0:
                    best = t
            obs[i, r] = best
        obs[i, 5] = speed / params[2, i]
    return n_alive


tick = njit(cache=True, nogil=True)(_tick) if AVAILABLE else None
