"""The whole tick compiled with numba: physics, crash, scoring and rays for N cars in one
call, the cars of every track of a World together (each car reads its own track's road and
checkpoints, car/pack.py); and the few other loops a World runs (the readings at the start,
the tracks' ends, the grids' and roads' builds).

Its numpy reference, car/reference.py, computes the same numbers: the physics and the
scoring are the same formulas in the same order, but the rays and the crash test take
another way to their numbers. The reference tests every wall segment its WallGrid lists for
the car's cell (car/sensors.py); here a walkable road's rays walk its quads (car/walk.py)
and the crash test reads a finer grid's lists (car/road.py), and only a track that does not
walk, or a car off the road, scans segments as the reference does. tests/test_backends.py
holds the two to 1e-9 px at every tick of full rollouts. RACER_NO_NUMBA=1 turns this module
off (the World then runs the reference)."""

from __future__ import annotations

import math
import os

import numpy as np

from racer import numba_cache
from racer.car import walk
from racer.car.params import (
    ACCELERATION,
    CAR_RADIUS,
    CHECKPOINT_RADIUS,
    FRICTION,
    MAX_RAY_LENGTH,
    MAX_SPEED,
    RAY_ENDS,
    RAY_LENGTHS,
    ROTATION_SPEED,
)

try:
    if os.environ.get("RACER_NO_NUMBA"):
        raise ImportError("RACER_NO_NUMBA is set")
    numba_cache.setup()  # a cache folder racer can write, before numba reads its settings
    from numba import njit
except ImportError:  # pragma: no cover - the numpy reference (car/reference.py) serves
    njit = None

AVAILABLE = njit is not None
CACHE = bool(numba_cache.CACHE)
"""Whether the compiled functions are cached on disk (``njit(cache=CACHE)``): False only
where racer can write no cache folder at all (racer/numba_cache.py)."""

_DEG = math.pi / 180.0
_RAYS = np.ascontiguousarray(RAY_ENDS)
_RAY_LENGTHS = np.ascontiguousarray(RAY_LENGTHS)
_MAX_RAY2 = MAX_RAY_LENGTH * MAX_RAY_LENGTH


(ORIGIN_X, ORIGIN_Y, INV_CELL, NX, NY, CELL_BASE, CP_BASE, CP_COUNT, WALK, SEC_BASE, SEC_COUNT,
 QUAD_BASE, SEG_BASE, ALL_FIRST) = range(14)
"""Entries of a track's numbers as the compiled tick takes them: a grid's (WallGrid.meta,
the first five: its origin, 1 / its cell size, its cells across and up) and, in a
TrackPack's meta rows, where its cells and checkpoints begin in the packed arrays and how
many checkpoints it has; whether its rays walk the road's quads (racer/car/walk.py), where
its sections, quad lists and segments begin, how many sections it has, and where the list
of all its segments begins (car/pack.py)."""
META_SIZE = 14


def _cell_range(x, y, cell_start, grid, base):  # pragma: no cover - runs compiled
    """The slice of cell_segs listing the segments near (x, y); grid: WallGrid.meta or a
    TrackPack meta row; base: the index of the grid's cell 0 in cell_start."""
    nx, ny = int(grid[NX]), int(grid[NY])
    # cells are 64 or 128 px: times the inverse is exactly the division, and cheaper
    cx = min(max(int((x - grid[ORIGIN_X]) * grid[INV_CELL]), 0), nx - 1)
    cy = min(max(int((y - grid[ORIGIN_Y]) * grid[INV_CELL]), 0), ny - 1)
    c = base + cy * nx + cx
    return cell_start[c], cell_start[c + 1]


def _scan(i, x, y, rad, first, last, segments, cell_segs, obs, scratch):  # pragma: no cover
    """One pass over the segments near a car at (x, y) facing rad: writes its 5 readings
    to obs[i, :5] and returns its clearance, the distance (px) to the nearest wall.
    scratch: (3, 5) float64 work space."""
    cos_a, sin_a = math.cos(rad), math.sin(rad)
    n_rays = _RAYS.shape[0]
    rdx, rdy, best = scratch[0], scratch[1], scratch[2]
    for r in range(n_rays):
        best[r] = 1.0
        rdx[r] = _RAYS[r, 0] * cos_a - _RAYS[r, 1] * sin_a
        rdy[r] = _RAYS[r, 0] * sin_a + _RAYS[r, 1] * cos_a
    nearest2 = np.inf
    for k in range(first, last):
        j = cell_segs[k]
        ax, ay, ex, ey = segments[j, 0], segments[j, 1], segments[j, 4], segments[j, 5]
        wx, wy = x - ax, y - ay
        distance2 = walk.distance2(wx, wy, ex, ey, segments[j, 6])
        nearest2 = min(nearest2, distance2)
        if distance2 > _MAX_RAY2:
            continue
        px, py = -wx, -wy  # the segment's start as seen from the car
        if px * cos_a + py * sin_a < 0.0 and (px + ex) * cos_a + (py + ey) * sin_a < 0.0:
            continue  # wholly behind the car: every ray points forward
        for r in range(n_rays):
            reach = _RAY_LENGTHS[r] * best[r]
            if distance2 > reach * reach:
                continue  # no nearer hit possible on this ray
            den = rdx[r] * ey - rdy[r] * ex
            if den == 0.0:
                continue
            t = (px * ey - py * ex) / den
            if t < 0.0 or t > best[r]:
                continue
            v = (px * rdy[r] - py * rdx[r]) / den
            if 0.0 <= v <= 1.0:
                best[r] = t
    for r in range(n_rays):
        obs[i, r] = best[r]
    return math.sqrt(nearest2)


def _read(i, x, y, rad, cos_a, sin_a, grid, segments, cell_start, cell_segs, sections,
          quad_start, quad_list, quads, obs, scratch):  # pragma: no cover - runs compiled
    """Car i's 5 readings at (x, y) facing rad (its cosine and sine given) into obs[i, :5],
    on the track of this TrackPack meta row; returns its clearance where under CAR_RADIUS
    (above it, any value above it). A walkable track's rays walk its quads
    (racer/car/walk.py); where they cannot (the car is off the road), the rays scan every
    segment of the track. quads (N,): the quad each car was in (a guess, checked; -1:
    none), updated."""
    first, last = _cell_range(x, y, cell_start, grid, int(grid[CELL_BASE]))
    if grid[WALK] == 0.0:
        return _scan(i, x, y, rad, first, last, segments, cell_segs, obs, scratch)
    s0, p = int(grid[SEC_BASE]), int(grid[SEC_COUNT])
    q = quads[i]  # where the car was a tick ago, or the quad after it, most often
    if not (0 <= q < p and walk._holds(sections, s0, p, q, x, y)):
        q = walk._after(q, p) if 0 <= q < p else -1
        if not (q >= 0 and walk._holds(sections, s0, p, q, x, y)):
            q_first, q_last = _cell_range(x, y, quad_start, grid, int(grid[QUAD_BASE]))
            q = walk.locate(x, y, q_first, q_last, quad_list, sections, s0, p)
    quads[i] = q
    if q >= 0 and walk.rays(i, x, y, cos_a, sin_a, q, sections, s0, p, segments,
                            int(grid[SEG_BASE]), obs):
        return walk.clearance(x, y, first, last, segments, cell_segs)
    every = int(grid[ALL_FIRST])
    return _scan(i, x, y, rad, every, every + 2 * p, segments, cell_segs, obs, scratch)


def _wrap(angle):  # pragma: no cover - runs compiled
    """angle % 360.0 bit for bit (Python's float modulo), without fmod's cost where a turn
    took it at most once round: within one turn of [0, 360) the subtraction is exact."""
    if 0.0 < angle < 360.0:
        return angle
    if 360.0 <= angle < 720.0:
        return angle - 360.0
    if -360.0 < angle < 0.0:
        return angle + 360.0
    return angle % 360.0


def _sense(state, params, segments, cell_start, cell_segs, grid, obs):  # pragma: no cover
    """obs (N, 6) for every car where it stands, on one grid (WallGrid's arrays and meta):
    readings and speed / max_speed."""
    scratch = np.empty((3, _RAYS.shape[0]))
    for i in range(state.shape[1]):
        x, y = state[0, i], state[1, i]
        first, last = _cell_range(x, y, cell_start, grid, 0)
        _scan(i, x, y, state[2, i] * _DEG, first, last, segments, cell_segs, obs, scratch)
        obs[i, 5] = state[3, i] / params[MAX_SPEED, i]


def _sense_cars(cars, state, params, track_index, tracks, segments, cell_start, cell_segs,
                sections, quad_start, quad_list, quads, obs, scratch):  # pragma: no cover
    """obs[i] for the cars i in ``cars`` where they stand, each on its own track (a
    TrackPack's arrays; tracks: its meta; scratch: (3, 5) float64 work space). A car
    standing where the one sensed before it stands, on its track, facing the same way (all
    the cars of a track at its spawn) reads what that one read."""
    last = -1
    for i in cars:
        if (last >= 0 and track_index[i] == track_index[last] and state[0, i] == state[0, last]
                and state[1, i] == state[1, last] and state[2, i] == state[2, last]):
            for r in range(_RAYS.shape[0]):
                obs[i, r] = obs[last, r]
            quads[i] = quads[last]
        else:
            rad = state[2, i] * _DEG
            _read(i, state[0, i], state[1, i], rad, math.cos(rad), math.sin(rad),
                  tracks[track_index[i]], segments, cell_start, cell_segs, sections,
                  quad_start, quad_list, quads, obs, scratch)
            last = i
        obs[i, 5] = state[3, i] / params[MAX_SPEED, i]


def _tick(state, alive, score, params, actions, track_index, tracks, segments, cell_start,
          cell_segs, sections, quad_start, quad_list, quads, checkpoints, obs, gained,
          crashed, scratch):  # pragma: no cover - runs compiled
    """One tick in place, every car on its own track (a TrackPack's arrays; tracks: its
    meta; scratch: (3, 5) float64 work space). Returns -(row + 1) for the first non-finite
    action row (nothing changed then), else the number of cars alive after the tick."""
    n = alive.shape[0]
    for i in range(n):
        if not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return -(i + 1)
    n_alive = 0
    for i in range(n):
        gained[i] = 0
        crashed[i] = False
        if not alive[i]:
            continue
        steer = min(max(actions[i, 0], -1.0), 1.0)
        throttle = min(max(actions[i, 1], 0.0), 1.0)
        speed = (min(state[3, i] + params[ACCELERATION, i] * throttle, params[MAX_SPEED, i])
                 * params[FRICTION, i])
        angle = _wrap(state[2, i] + params[ROTATION_SPEED, i] * steer)
        rad = angle * _DEG
        cos_a, sin_a = math.cos(rad), math.sin(rad)
        x = state[0, i] + speed * cos_a
        y = state[1, i] + speed * sin_a

        grid = tracks[track_index[i]]
        clearance = _read(i, x, y, rad, cos_a, sin_a, grid, segments, cell_start, cell_segs,
                          sections, quad_start, quad_list, quads, obs, scratch)
        if clearance < CAR_RADIUS:
            alive[i] = False
            crashed[i] = True
            speed = 0.0
        else:
            n_alive += 1
            # the spawn's checkpoint first, as World has it: next is score % K
            nxt = int(grid[CP_BASE]) + score[i] % int(grid[CP_COUNT])
            qx, qy = checkpoints[nxt, 0] - x, checkpoints[nxt, 1] - y
            if math.sqrt(qx * qx + qy * qy) < CHECKPOINT_RADIUS:
                score[i] += 1
                gained[i] = 1
        state[0, i], state[1, i], state[2, i], state[3, i] = x, y, angle, speed
        obs[i, 5] = speed / params[MAX_SPEED, i]
    return n_alive


NEVER = np.iinfo(np.int64).max
"""A tick no World reaches: track_ends' next check where every track is over."""


def _track_ends(alive, track_index, started, tick, max_ticks, ends):  # pragma: no cover
    """Which tracks' races are over at World tick ``tick``: ends (T,) bool, written, true
    where none of the track's cars is alive (alive (N,) bool, track_index (N,)) or
    ``max_ticks`` have passed since its reset (started (T,) int64, the tick of it). Returns
    (how many are over, the next tick at which one not over runs out of time, or NEVER)."""
    n_tracks = ends.shape[0]
    for t in range(n_tracks):
        ends[t] = True
    for i in range(alive.shape[0]):
        if alive[i]:
            ends[track_index[i]] = False
    over, recheck = 0, NEVER
    for t in range(n_tracks):
        if tick - started[t] >= max_ticks:
            ends[t] = True
        if ends[t]:
            over += 1
        else:
            recheck = min(recheck, started[t] + max_ticks)
    return over, recheck


if AVAILABLE:
    _compile = njit(cache=CACHE, nogil=True)
    # What allocates nothing runs without the reference counts numba would keep on the
    # arrays it is passed (two atomic operations an array a call, more than a walk costs).
    _borrow = njit(cache=CACHE, nogil=True, _nrt=False)
    # A car's reading, its rays and its crash test are inlined into the tick: as calls
    # they spilled every float the caller held in registers (all are caller-saved) and
    # reloaded the arrays' fields, a seventh of the tick.
    _inline = njit(cache=CACHE, nogil=True, _nrt=False, inline="always")
    _cell_range = _inline(_cell_range)
    wrap = _wrap = _borrow(_wrap)
    _scan = _borrow(_scan)
    # walk.py's functions, compiled where they are (they call each other by name there)
    for _name in ("_after", "_before", "_inside", "_hit", "_side", "locate",
                  "walkable", "distance2"):
        setattr(walk, _name, _borrow(getattr(walk, _name)))
    for _name in ("rays", "clearance", "_holds"):
        setattr(walk, _name, _inline(getattr(walk, _name)))
    _read = _inline(_read)
    sense = _compile(_sense)
    sense_cars = _borrow(_sense_cars)
    tick = _borrow(_tick)
    track_ends = _borrow(_track_ends)
else:
    sense = sense_cars = tick = track_ends = wrap = None


_SURE = 1e-6
"""px: far beyond the rounding of a squared distance of a few thousand px (about 1e-12 px),
and far below anything a cell list is for."""


def _grid_lists(walls, origin_x, origin_y, size, nx, ny, radius):  # pragma: no cover
    """The compiled WallGrid.build: (cell_start (C+1,), cell_segs) for walls (M, 7) as
    WallGrid.segments, the segments within radius of each cell's centre, ascending."""
    m = walls.shape[0]
    boxes = np.empty((m, 4), dtype=np.int64)
    total = 0
    # Only the cells whose centre lies within radius + _SURE of the segment's box are
    # tested: a centre farther off along x or y is farther than that from the segment, and
    # its distance, computed, is well above radius (the test below would drop it).
    reach = radius + _SURE
    for j in range(m):
        ax, ay, bx, by = walls[j, 0], walls[j, 1], walls[j, 2], walls[j, 3]
        boxes[j, 0] = max(int(math.ceil((min(ax, bx) - reach - origin_x) / size - 0.5)), 0)
        boxes[j, 1] = min(int(math.floor((max(ax, bx) + reach - origin_x) / size - 0.5)), nx - 1)
        boxes[j, 2] = max(int(math.ceil((min(ay, by) - reach - origin_y) / size - 0.5)), 0)
        boxes[j, 3] = min(int(math.floor((max(ay, by) + reach - origin_y) / size - 0.5)), ny - 1)
        total += (max(boxes[j, 1] - boxes[j, 0] + 1, 0)
                  * max(boxes[j, 3] - boxes[j, 2] + 1, 0))
    pair_cell = np.empty(total, dtype=np.int64)
    pair_seg = np.empty(total, dtype=np.int64)
    counts = np.zeros(nx * ny, dtype=np.int64)
    n = 0
    radius2 = radius * radius
    for j in range(m):
        ax, ay, ex, ey, inverse = walls[j, 0], walls[j, 1], walls[j, 4], walls[j, 5], walls[j, 6]
        for cy in range(boxes[j, 2], boxes[j, 3] + 1):
            wy = origin_y + (cy + 0.5) * size - ay
            for cx in range(boxes[j, 0], boxes[j, 1] + 1):
                wx = origin_x + (cx + 0.5) * size - ax
                u = min(max((wx * ex + wy * ey) * inverse, 0.0), 1.0)
                dx, dy = wx - u * ex, wy - u * ey
                if dx * dx + dy * dy <= radius2:
                    c = cy * nx + cx
                    pair_cell[n] = c
                    pair_seg[n] = j
                    counts[c] += 1
                    n += 1
    cell_start = np.zeros(nx * ny + 1, dtype=np.int64)
    for c in range(nx * ny):
        cell_start[c + 1] = cell_start[c] + counts[c]
    cursor = cell_start[:-1].copy()
    cell_segs = np.empty(n, dtype=np.int64)
    for k in range(n):  # segments were visited in ascending order: a stable counting sort
        c = pair_cell[k]
        cell_segs[cursor[c]] = pair_seg[k]
        cursor[c] += 1
    return cell_start, cell_segs


def _build_grid(walls, radius, size, far):  # pragma: no cover - runs compiled
    """The compiled WallGrid.build for walls (M, 4): its segment table (M + 1, 7), the
    grid's origin and size, and the cell lists."""
    m = walls.shape[0]
    segments = np.empty((m + 1, 7))
    origin_x = origin_y = np.inf
    top_x = top_y = -np.inf
    for j in range(m + 1):
        if j < m:
            ax, ay, bx, by = walls[j, 0], walls[j, 1], walls[j, 2], walls[j, 3]
            origin_x = min(origin_x, min(ax, bx) - radius)
            origin_y = min(origin_y, min(ay, by) - radius)
            top_x = max(top_x, max(ax, bx) + radius)
            top_y = max(top_y, max(ay, by) + radius)
        else:
            ax, ay, bx, by = far, far, far, far + 1.0
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        segments[j, 0], segments[j, 1], segments[j, 2], segments[j, 3] = ax, ay, bx, by
        segments[j, 4], segments[j, 5] = ex, ey
        segments[j, 6] = 1.0 / length2 if length2 > 0.0 else 0.0
    nx = int(math.floor((top_x - origin_x) / size)) + 1
    ny = int(math.floor((top_y - origin_y) / size)) + 1
    cell_start, cell_segs = _grid_lists(segments[:m], origin_x, origin_y, size, nx, ny, radius)
    return segments, cell_start, cell_segs, origin_x, origin_y, nx, ny


def _build_road(walls, left, right, radius, size, far):  # pragma: no cover - runs compiled
    """Road.build's compiled part, in one call: for walls (M, 4) and the cross-sections'
    left and right points (P, 2), (walkable, sections (P, 4)) and, where it walks,
    build_grid's seven and quad_lists' two (where not, empty ones)."""
    p = left.shape[0]
    sections = np.empty((p, 4))
    for q in range(p):
        sections[q, 0], sections[q, 1] = left[q, 0], left[q, 1]
        sections[q, 2], sections[q, 3] = right[q, 0], right[q, 1]
    if not walk.walkable(sections):
        empty = np.zeros(0, dtype=np.int64)
        return (False, sections, np.zeros((0, 7)), empty, empty, 0.0, 0.0, 0, 0, empty, empty)
    segments, cell_start, cell_segs, origin_x, origin_y, nx, ny = build_grid(walls, radius,
                                                                             size, far)
    quad_start, quad_list = quad_lists(sections, origin_x, origin_y, size, nx, ny)
    return (True, sections, segments, cell_start, cell_segs, origin_x, origin_y, nx, ny,
            quad_start, quad_list)


if AVAILABLE:
    _grid_lists = _compile(_grid_lists)
    build_grid = _compile(_build_grid)
    quad_lists = _compile(walk.quad_lists)
    build_road = _compile(_build_road)
else:
    build_grid = quad_lists = build_road = None
