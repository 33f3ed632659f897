"""The roads (racer/car/road.py) and checkpoints of several tracks packed into flat arrays,
so that one compiled tick advances the cars of every track at once (car i reads the track of
its slot, ``track_index[i]``, through that slot's row of ``meta``).

Each slot owns a region of every array, with some room to spare: replacing a slot's track
(a vector env's sub-env resetting onto a new track) writes that region in place, and the
arrays are laid out again only when a new track does not fit its slot's region (then every
region grows to hold the largest track seen, and a quarter more).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racer.car import fast
from racer.car.fast import (
    ALL_FIRST,
    CELL_BASE,
    CP_BASE,
    CP_COUNT,
    INV_CELL,
    META_SIZE,
    NX,
    NY,
    ORIGIN_X,
    ORIGIN_Y,
    QUAD_BASE,
    SEC_BASE,
    SEC_COUNT,
    SEG_BASE,
    WALK,
)
from racer.car.road import Road

SLACK = 4
"""A region holds its track's size plus 1/SLACK more, for the next track of that slot."""

ARRAYS = 7
"""The arrays a slot has a region in: segments, cell_start, cell_segs (its cells' lists,
then every one of its segments, for the scan of a car outside the road), checkpoints,
sections, quad_start and quad_list."""


_COUNT = np.arange(1 << 16)
"""0, 1, 2, ...: the list of a slot's segments is these plus its first row."""


def _sizes(road: Road, checkpoints: np.ndarray) -> np.ndarray:
    """(ARRAYS,) what a slot needs of each array."""
    return np.array([len(road.segments), len(road.cell_start),
                     len(road.cell_segs) + len(road.segments) - 1, len(checkpoints),
                     len(road.sections), len(road.quad_start), len(road.quad_list)],
                    dtype=np.int64)


class TrackPack:
    """T slots of (Road, checkpoints (K, 2) px) in flat arrays, the compiled tick's layout:

    segments:    (S, 7) float64, the rows of every slot's Road.segments.
    cell_start:  (C,) int64, slot t's cell c lists the segments
                 cell_segs[cell_start[b + c] : cell_start[b + c + 1]], b = meta[t, CELL_BASE];
                 the entries are indices into cell_segs (each slot's offset added).
    cell_segs:   (Z,) int64 indices into segments (each slot's offset added); from
                 meta[t, ALL_FIRST] on, every segment of slot t but the far pad, in order.
    checkpoints: (P, 2) float64, slot t's K = meta[t, CP_COUNT] from meta[t, CP_BASE] on.
    sections:    (Q, 4) float64, a walkable slot's cross-sections from meta[t, SEC_BASE]
                 on, meta[t, SEC_COUNT] of them; its left wall's segments from row
                 meta[t, SEG_BASE] of segments, then its right wall's.
    quad_start, quad_list: the quads meeting each cell, as cell_start and cell_segs, from
                 meta[t, QUAD_BASE]; the quads are numbered within the slot.
    meta:        (T, META_SIZE) float64, per slot: the grid's origin, 1 / cell size, nx, ny
                 (fast.ORIGIN_X .. fast.NY), WALK (1 where its rays walk) and the offsets.
    """

    def __init__(self, slots: Sequence[tuple[Road, np.ndarray]]) -> None:
        self._sources = [(road, np.ascontiguousarray(cps, dtype=np.float64))
                         for road, cps in slots]
        self.meta = np.zeros((len(self._sources), META_SIZE))
        need = np.array([_sizes(*s) for s in self._sources]).reshape(-1, ARRAYS)
        self._layout(need + need // SLACK)

    @property
    def n_slots(self) -> int:
        return len(self._sources)

    def put(self, slot: int, road: Road, checkpoints: np.ndarray) -> bool:
        """Slot ``slot`` races this road and these checkpoints from now on. Returns whether
        every slot was laid out again (then every slot's offsets in meta changed; else only
        this slot's row, and its region's starts stay)."""
        checkpoints = np.ascontiguousarray(checkpoints, dtype=np.float64)
        self._sources[slot] = (road, checkpoints)
        if _place_slot is not None and self._place(slot):
            return False
        need = _sizes(road, checkpoints)
        if (need > self._capacity[slot]).any():
            # Does not fit: lay every slot out again, each with room for the largest track
            # seen yet and some, so that the next tracks fit and this stays rare.
            largest = np.maximum(self._capacity.max(axis=0), need + need // SLACK)
            self._layout(np.maximum(self._capacity, largest))
            return True
        self._write(slot)
        return False

    def _layout(self, capacity: np.ndarray) -> None:
        """Allocate the arrays for slots of these capacities (T, ARRAYS) and write every slot."""
        self._capacity = capacity
        self._start = np.zeros_like(capacity)  # (T, ARRAYS) each region's first index
        np.cumsum(capacity[:-1], axis=0, out=self._start[1:])
        total = (capacity.sum(axis=0) if len(capacity)
                 else np.zeros(ARRAYS, dtype=np.int64)).tolist()
        self.segments = np.zeros((total[0], 7))
        self.cell_start = np.zeros(total[1], dtype=np.int64)
        self.cell_segs = np.zeros(total[2], dtype=np.int64)
        self.checkpoints = np.zeros((total[3], 2))
        self.sections = np.zeros((total[4], 4))
        self.quad_start = np.zeros(total[5], dtype=np.int64)
        self.quad_list = np.zeros(total[6], dtype=np.int64)
        for slot in range(self.n_slots):
            if _place_slot is None or not self._place(slot):
                self._write(slot)

    def _place(self, slot: int) -> bool:
        """_write in one compiled call; False (and nothing written) where the slot's track
        does not fit its region."""
        road, checkpoints = self._sources[slot]
        return _place_slot(slot, self._capacity, self._start, self.meta, self.segments,
                           self.cell_start, self.cell_segs, self.checkpoints, self.sections,
                           self.quad_start, self.quad_list, road.segments, road.cell_start,
                           road.cell_segs, checkpoints, road.sections, road.quad_start,
                           road.quad_list, road.origin_x, road.origin_y, 1.0 / road.cell,
                           road.nx, road.ny, road.walkable)

    def _write(self, slot: int) -> None:
        road, checkpoints = self._sources[slot]
        s0, c0, z0, p0, q0, u0, l0 = self._start[slot].tolist()
        m, c, z, k = (len(road.segments), len(road.cell_start), len(road.cell_segs),
                      len(checkpoints))
        n_sec, u, n_quads = len(road.sections), len(road.quad_start), len(road.quad_list)
        count = _COUNT[:m - 1] if m - 1 <= len(_COUNT) else np.arange(m - 1)
        self.segments[s0:s0 + m] = road.segments
        np.add(road.cell_start, z0, out=self.cell_start[c0:c0 + c])
        np.add(road.cell_segs, s0, out=self.cell_segs[z0:z0 + z])
        np.add(count, s0, out=self.cell_segs[z0 + z:z0 + z + m - 1])
        self.checkpoints[p0:p0 + k] = checkpoints
        self.sections[q0:q0 + n_sec] = road.sections
        np.add(road.quad_start, l0, out=self.quad_start[u0:u0 + u])
        self.quad_list[l0:l0 + n_quads] = road.quad_list
        row = {ORIGIN_X: road.origin_x, ORIGIN_Y: road.origin_y, INV_CELL: 1.0 / road.cell,
               NX: road.nx, NY: road.ny, CELL_BASE: c0, CP_BASE: p0, CP_COUNT: k,
               WALK: float(road.walkable), SEC_BASE: q0, SEC_COUNT: n_sec, QUAD_BASE: u0,
               SEG_BASE: s0, ALL_FIRST: z0 + z}
        self.meta[slot] = [row[j] for j in range(META_SIZE)]


def _place_slot(slot, capacity, start, meta, segments, cell_start, cell_segs, checkpoints,
                sections, quad_start, quad_list, road_segments, road_cell_start,
                road_cell_segs, road_checkpoints, road_sections, road_quad_start,
                road_quad_list, origin_x, origin_y, inv_cell, nx, ny,
                walkable):  # pragma: no cover - runs compiled
    """TrackPack._write of one slot's road and checkpoints into the pack's arrays, where
    they fit the slot's region (capacity[slot]); returns whether they did."""
    m, c, z = road_segments.shape[0], road_cell_start.shape[0], road_cell_segs.shape[0]
    k, n_sec = road_checkpoints.shape[0], road_sections.shape[0]
    u, n_quads = road_quad_start.shape[0], road_quad_list.shape[0]
    if (m > capacity[slot, 0] or c > capacity[slot, 1] or z + m - 1 > capacity[slot, 2]
            or k > capacity[slot, 3] or n_sec > capacity[slot, 4] or u > capacity[slot, 5]
            or n_quads > capacity[slot, 6]):
        return False
    s0, c0, z0, p0 = start[slot, 0], start[slot, 1], start[slot, 2], start[slot, 3]
    q0, u0, l0 = start[slot, 4], start[slot, 5], start[slot, 6]
    _rows(segments, s0, road_segments)
    _shifted(cell_start, c0, road_cell_start, z0)
    _shifted(cell_segs, z0, road_cell_segs, s0)
    for i in range(m - 1):  # the all-segments tail: every wall row of the slot
        cell_segs[z0 + z + i] = i + s0
    _rows(checkpoints, p0, road_checkpoints)
    _rows(sections, q0, road_sections)
    _shifted(quad_start, u0, road_quad_start, l0)
    _shifted(quad_list, l0, road_quad_list, 0)
    meta[slot, ORIGIN_X], meta[slot, ORIGIN_Y], meta[slot, INV_CELL] = origin_x, origin_y, inv_cell
    meta[slot, NX], meta[slot, NY], meta[slot, CELL_BASE] = nx, ny, c0
    meta[slot, CP_BASE], meta[slot, CP_COUNT], meta[slot, WALK] = p0, k, 1.0 if walkable else 0.0
    meta[slot, SEC_BASE], meta[slot, SEC_COUNT], meta[slot, QUAD_BASE] = q0, n_sec, u0
    meta[slot, SEG_BASE], meta[slot, ALL_FIRST] = s0, z0 + z
    return True


def _rows(dst, at, src):  # pragma: no cover - runs compiled
    """dst[at:at + len(src)] = src, row by row (src (n, w))."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[at + i, j] = src[i, j]


def _shifted(dst, at, src, shift):  # pragma: no cover - runs compiled
    """dst[at:at + len(src)] = src + shift (indices into a packed array)."""
    for i in range(src.shape[0]):
        dst[at + i] = src[i] + shift


if fast.AVAILABLE:
    from numba import njit

    _rows = njit(inline="always")(_rows)  # copied into _place_slot's own code
    _shifted = njit(inline="always")(_shifted)
    # it allocates nothing: no reference counts on the 18 arrays it is passed
    _place_slot = njit(cache=fast.CACHE, nogil=True, _nrt=False)(_place_slot)
else:
    _place_slot = None
