"""Track validation geometry: is a track a drivable closed road? Units px, y up.

Closed-polyline segment lengths, the first contact between two wall segments, and ray-cast
parity (is a point between the walls); :func:`validate_track` applies them to a built
:class:`~racer.track.track.Track`, whose constructor has already checked shapes and values.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from racer.car.params import CAR_RADIUS
from racer.car.wallgrid import point_segment_distance
from racer.errors import TrackError

if TYPE_CHECKING:
    from racer.track.track import Track

CLOSE_GAP_FACTOR = 3.0
"""A loop is open when its closing gap exceeds this many times the median gate gap."""


def next_points(points: np.ndarray) -> np.ndarray:
    """``points`` shifted by one round the closed polyline: row i holds point i + 1."""
    return np.concatenate([points[1:], points[:1]])


def closed_lengths(points: np.ndarray) -> np.ndarray:
    """``(P,)`` lengths px of the segments of the closed polyline ``points (P, 2)``."""
    d = next_points(points) - points
    return np.hypot(d[:, 0], d[:, 1])


def validate_track(track: Track, source: str = "track") -> None:
    """Check that ``track`` is a drivable closed road; raise TrackError(f"{source}: ...").

    Faults: an open loop (the gap from the last checkpoint to the first over 3 times the
    median gap between consecutive ones); a repeated point in a wall; two wall segments that
    cross or touch (adjacent segments of one wall share an endpoint and are exempt); a
    checkpoint or the spawn off the road (ray-cast parity against all walls); the spawn
    closer than 30 px to a wall. O(M^2) in the M = 2P wall segments, vectorized.
    """
    _check_closed(track.checkpoints, source)
    for label, wall in (("left", track.left), ("right", track.right)):
        _check_no_repeats(wall, label, source)
    hit = _first_wall_contact(track.walls, len(track.left))
    if hit is not None:
        (x, y), what = hit
        raise TrackError(f"{source}: walls cross each other near ({x:.0f}, {y:.0f}) ({what})")
    _check_on_road(track, source)


def _check_closed(cp: np.ndarray, source: str) -> None:
    gaps = closed_lengths(cp)
    median = float(np.median(gaps[:-1]))
    if gaps[-1] > CLOSE_GAP_FACTOR * median:
        raise TrackError(
            f"{source}: not a closed loop: the last gate is {gaps[-1]:.0f} px from the "
            f"first (the median gap between gates is {median:.0f} px)"
        )


def _check_no_repeats(wall: np.ndarray, label: str, source: str) -> None:
    bad = np.flatnonzero(closed_lengths(wall) == 0.0)
    if bad.size:
        x, y = wall[bad[0]]
        raise TrackError(
            f"{source}: {label} wall repeats a point at index {bad[0]} ({x:.0f}, {y:.0f})"
        )


def _check_on_road(track: Track, source: str) -> None:
    """Every checkpoint and the spawn between the walls, the spawn a car's radius clear."""
    cp, walls = track.checkpoints, track.walls
    on_road = _inside_parity(cp, walls)
    if not on_road.all():
        i = int(np.flatnonzero(~on_road)[0])
        raise TrackError(
            f"{source}: checkpoint {i} at ({cp[i, 0]:.0f}, {cp[i, 1]:.0f}) is not on the road"
        )
    sp = np.array([track.spawn[:2]])
    if not _inside_parity(sp, walls)[0]:
        raise TrackError(f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is not on the road")
    dist = float(point_segment_distance(sp[0, 0], sp[0, 1], walls.reshape(-1, 4)).min())
    if dist < CAR_RADIUS:
        raise TrackError(
            f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is {dist:.1f} px from a "
            f"wall; a car needs {CAR_RADIUS:.0f} px"
        )


def _cross(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    return ax * by - ay * bx


def _segment_name(i: int, p: int) -> str:
    return f"left wall segment {i}" if i < p else f"right wall segment {i - p}"


def _next_segment(p: int) -> np.ndarray:
    """``(2P,)`` the index of the segment after each one on its own closed wall."""
    return np.concatenate([np.arange(1, p + 1) % p, p + np.arange(1, p + 1) % p])


def _first_fold(walls: np.ndarray, p: int) -> tuple[tuple[float, float], str] | None:
    """Adjacent segments are exempt from the crossing test, but must not fold back."""
    a, b = walls[:, 0], walls[:, 1]
    nxt = _next_segment(p)
    u = b - a
    v = u[nxt]
    fold = (_cross(u[:, 0], u[:, 1], v[:, 0], v[:, 1]) == 0.0) & (np.sum(u * v, axis=1) < 0.0)
    if not fold.any():
        return None
    i = int(np.flatnonzero(fold)[0])
    x, y = b[i]
    return (float(x), float(y)), (
        f"{_segment_name(i, p)} folds back on {_segment_name(int(nxt[i]), p)}"
    )


def _candidate_pairs(lo: np.ndarray, hi: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs i < j of non-adjacent segments whose bounding boxes overlap (or touch)."""
    overlap = (
        (lo[:, None, 0] <= hi[None, :, 0])
        & (lo[None, :, 0] <= hi[:, None, 0])
        & (lo[:, None, 1] <= hi[None, :, 1])
        & (lo[None, :, 1] <= hi[:, None, 1])
    )
    overlap = np.triu(overlap, k=1)
    idx = np.arange(len(lo))
    nxt = _next_segment(p)
    overlap[idx, nxt] = False
    overlap[nxt, idx] = False
    return np.nonzero(overlap)


def _first_wall_contact(
    walls: np.ndarray, p: int
) -> tuple[tuple[float, float], str] | None:
    """The first pair of wall segments ``walls (2P, 2, 2)`` that cross or touch, as
    (approximate contact point px, description), or None. Segments i and i+1 of one closed
    wall (and its last and first) share an endpoint and are exempt, unless they fold back
    onto each other."""
    fold = _first_fold(walls, p)
    if fold is not None:
        return fold
    a, b = walls[:, 0], walls[:, 1]
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    i, j = _candidate_pairs(lo, hi, p)
    if i.size == 0:
        return None
    ai, bi, aj, bj = a[i], b[i], a[j], b[j]
    ui, uj = bi - ai, bj - aj
    d1 = _cross(ui[:, 0], ui[:, 1], aj[:, 0] - ai[:, 0], aj[:, 1] - ai[:, 1])
    d2 = _cross(ui[:, 0], ui[:, 1], bj[:, 0] - ai[:, 0], bj[:, 1] - ai[:, 1])
    d3 = _cross(uj[:, 0], uj[:, 1], ai[:, 0] - aj[:, 0], ai[:, 1] - aj[:, 1])
    d4 = _cross(uj[:, 0], uj[:, 1], bi[:, 0] - aj[:, 0], bi[:, 1] - aj[:, 1])
    proper = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (
        ((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0))
    )

    def within(q: np.ndarray, s: np.ndarray) -> np.ndarray:
        return np.all((lo[s] <= q) & (q <= hi[s]), axis=1)

    touch = (
        ((d1 == 0) & within(aj, i))
        | ((d2 == 0) & within(bj, i))
        | ((d3 == 0) & within(ai, j))
        | ((d4 == 0) & within(bi, j))
    )
    hits = np.flatnonzero(proper | touch)
    if hits.size == 0:
        return None
    h = int(hits[0])
    den = d1[h] - d2[h]
    t = d1[h] / den if den != 0.0 else 0.0
    x, y = aj[h] + t * uj[h]
    return (float(x), float(y)), (
        f"{_segment_name(int(i[h]), p)} and {_segment_name(int(j[h]), p)}"
    )


def _inside_parity(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: True where ``points (n, 2)`` px has an odd number of wall crossings on
    a ray towards +x (so lies between the two walls of a valid road)."""
    ax, ay = walls[None, :, 0, 0], walls[None, :, 0, 1]
    bx, by = walls[None, :, 1, 0], walls[None, :, 1, 1]
    px, py = points[:, None, 0], points[:, None, 1]
    straddle = (ay > py) != (by > py)
    dy = np.where(straddle, by - ay, 1.0)
    xint = ax + (py - ay) * (bx - ax) / dy
    crossings = np.count_nonzero(straddle & (px < xint), axis=1)
    return crossings % 2 == 1
