"""Track validation geometry: is a track a drivable closed road? Units px, y up.

The limits every track keeps (checked when a Track is built, and by the file readers
before they parse), far beyond any real track: a generated track has 92 to 218 points a
wall and 40 to 50 gates within the 3,840 x 2,304 px of its 5 x 3 grid; the original
game's tracks 37 to 46 gates on the same grid.

- :data:`MAX_POINTS` = 10,000 cross-sections (points a wall), :data:`MAX_GATES` = 10,000;
- :data:`MAX_COORDINATE` = 1,000,000 px: every coordinate within +-1e6 px of the origin;
- :data:`MAX_SPAN` = 50,000 px: the walls' bounding box at most this wide and high (13
  times the grid's width), so the wall grid of the simulation stays small.

Closed-polyline segment lengths, the first contact between two wall segments, and ray-cast
parity (is a point between the walls); :func:`validate_track` applies them to a built
:class:`~racer.track.track.Track`, whose constructor has already checked shapes, values and
limits. Both searches bucket the segments first (a grid of cells, horizontal bands), so a
track of M wall segments validates in O(M log M), not O(M^2): 10,000 gates in a fraction
of a second.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from racer.car.params import CAR_RADIUS
from racer.car.wallgrid import point_segment_distance
from racer.errors import TrackError

if TYPE_CHECKING:
    from racer.track.track import Track

MAX_POINTS = 10_000
"""The most cross-sections (points of each wall) a track may have."""
MAX_GATES = 10_000
"""The most gates (checkpoints) a track may have."""
MAX_COORDINATE = 1_000_000.0
"""px: every wall, gate and spawn coordinate lies within +-this."""
MAX_SPAN = 50_000.0
"""px: the most the walls' bounding box may measure across, either way."""
PAIR_CHUNK = 1 << 20
"""Candidate pairs tested at once: memory stays bounded however the segments cluster."""


def next_points(points: np.ndarray) -> np.ndarray:
    """``points`` shifted by one round the closed polyline: row i holds point i + 1."""
    return np.concatenate([points[1:], points[:1]])


def closed_lengths(points: np.ndarray) -> np.ndarray:
    """``(P,)`` lengths px of the segments of the closed polyline ``points (P, 2)``."""
    d = next_points(points) - points
    return np.hypot(d[:, 0], d[:, 1])


def validate_track(track: Track, source: str = "track") -> None:
    """Check that ``track`` is a drivable closed road; raise TrackError(f"{source}: ...").

    The walls are closed polylines, point P-1 joined back to point 0, however far apart
    consecutive points (or gates) lie: the original game joins its gates so, and some of its
    tracks hold a straight tile with a single gate, 768 px from the next. What cannot be
    raced is a fault: two consecutive checkpoints at one point; a repeated point in a wall;
    two wall segments that cross or touch (adjacent segments of one wall share an endpoint
    and are exempt), the closing segments included; the spawn or a checkpoint off the road
    (ray-cast parity against all walls); the spawn closer than 30 px to a wall. O(M log M)
    in the M = 2P wall segments, vectorized.
    """
    _check_checkpoints_apart(track.checkpoints, source)
    for label, wall in (("left", track.left), ("right", track.right)):
        _check_no_repeats(wall, label, source)
    hit = _first_wall_contact(track.walls, len(track.left))
    if hit is not None:
        (x, y), what = hit
        raise TrackError(f"{source}: walls cross each other near ({x:.0f}, {y:.0f}) ({what})")
    _check_on_road(track, source)


def _check_checkpoints_apart(cp: np.ndarray, source: str) -> None:
    """No checkpoint at the point of the next one (the last's next is the first): the two
    would score at once, and the heading from one to the next (the spawn's) is undefined."""
    same = np.flatnonzero(closed_lengths(cp) == 0.0)
    if same.size:
        i = int(same[0])
        x, y = cp[i]
        raise TrackError(
            f"{source}: checkpoints {i} and {(i + 1) % len(cp)} are both at ({x:.0f}, {y:.0f}); "
            "allowed: each gate apart from the next"
        )


def _check_no_repeats(wall: np.ndarray, label: str, source: str) -> None:
    bad = np.flatnonzero(closed_lengths(wall) == 0.0)
    if bad.size:
        x, y = wall[bad[0]]
        raise TrackError(
            f"{source}: {label} wall repeats a point at index {bad[0]} ({x:.0f}, {y:.0f})"
        )


def _check_on_road(track: Track, source: str) -> None:
    """The spawn between the walls and a car's radius clear of them; every checkpoint
    between the walls. The spawn first: a gate CSV's spawn is checkpoint 0."""
    cp, walls = track.checkpoints, track.walls
    sp = np.array([track.spawn[:2]])
    if not _inside_parity(sp, walls)[0]:
        raise TrackError(f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is not on the road "
                         "(between the walls)")
    dist = float(point_segment_distance(sp[0, 0], sp[0, 1], walls.reshape(-1, 4)).min())
    if dist < CAR_RADIUS:
        raise TrackError(
            f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is {dist:.1f} px from a "
            f"wall; a car needs {CAR_RADIUS:.0f} px"
        )
    on_road = _inside_parity(cp, walls)
    if not on_road.all():
        i = int(np.flatnonzero(~on_road)[0])
        raise TrackError(
            f"{source}: checkpoint {i} at ({cp[i, 0]:.0f}, {cp[i, 1]:.0f}) is not on the road"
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


def _first_wall_contact(
    walls: np.ndarray, p: int
) -> tuple[tuple[float, float], str] | None:
    """The first pair (i, j) of wall segments ``walls (2P, 2, 2)`` that cross or touch, as
    (approximate contact point px, description), or None. Segments i and i+1 of one closed
    wall (and its last and first) share an endpoint and are exempt, unless they fold back
    onto each other. Only pairs that share a grid cell are tested (:func:`_near_pairs`)."""
    fold = _first_fold(walls, p)
    if fold is not None:
        return fold
    first = None
    for i, j in _near_pairs(walls, p):
        hits = np.flatnonzero(_contacts(walls, i, j)[0])
        if hits.size:
            k = hits[np.lexsort((j[hits], i[hits]))[0]]
            pair = (int(i[k]), int(j[k]))
            first = pair if first is None else min(first, pair)
    if first is None:
        return None
    i, j = np.array(first[:1]), np.array(first[1:])
    _, d1, d2 = _contacts(walls, i, j)
    den = d1[0] - d2[0]
    t = d1[0] / den if den != 0.0 else 0.0
    x, y = walls[j[0], 0] + t * (walls[j[0], 1] - walls[j[0], 0])
    return (float(x), float(y)), f"{_segment_name(first[0], p)} and {_segment_name(first[1], p)}"


def _contacts(walls: np.ndarray, i: np.ndarray, j: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the segment pairs (i[k], j[k]): whether they cross or touch, and the signed areas
    d1, d2 of segment j's ends against segment i's line (where along j they meet)."""
    a, b = walls[:, 0], walls[:, 1]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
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
    return proper | touch, d1, d2


def _near_pairs(walls: np.ndarray, p: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Chunks (i, j) of the segment pairs, i < j and not neighbours on one wall, that share
    a cell of :func:`_segment_cells`' grid, at most PAIR_CHUNK at a time: every pair that
    crosses or touches is among them."""
    m = len(walls)
    cells, segments = _segment_cells(walls[:, 0], walls[:, 1])
    listed = np.unique(cells * m + segments)  # by cell, then segment, once each
    cell, seg = listed // m, listed % m
    later = np.searchsorted(cell, cell, side="right") - np.arange(len(seg)) - 1
    nxt = _next_segment(p)
    for start, stop in _chunks(later, PAIR_CHUNK):
        first, offset = _expand(start, later[start:stop])
        i, j = seg[first], seg[first + 1 + offset]
        keep = (nxt[i] != j) & (nxt[j] != i)
        pairs = np.unique(i[keep] * m + j[keep])
        yield pairs // m, pairs % m


def _segment_cells(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cells, segments): the grid cells (flat ids) each segment ``a[k] -> b[k]`` passes
    through, with repeats. A segment is sampled every quarter cell or closer and listed in
    every cell within half a sample's spacing of a sample, so a point where two segments
    meet lies in a cell both list. The cell side is the mean segment length (at least
    1/4096 of the span), so there are at most about 6 M samples."""
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    low = np.minimum(a, b).min(axis=0)
    span = float((np.maximum(a, b).max(axis=0) - low).max())
    margin = 1e-9 * (float(np.abs(low).max()) + span)  # rounding of the sample points
    side = max(float(length.mean()), span / 4096, 10 * margin, 1e-9)
    count = np.ceil(length / (side / 4)).astype(np.int64) + 1
    seg, k = _expand(0, count)
    t = (k / np.maximum(count[seg] - 1, 1))[:, None]
    points = a[seg] + t * d[seg] - low
    reach = side / 8 + margin
    ny = int(span / side) + 3
    cells = []
    for corner in ((-reach, -reach), (-reach, reach), (reach, -reach), (reach, reach)):
        c = np.floor((points + corner) / side).astype(np.int64) + 1
        cells.append(c[:, 0] * ny + c[:, 1])
    return np.concatenate(cells), np.tile(seg, 4)


def _chunks(counts: np.ndarray, budget: int) -> Iterator[tuple[int, int]]:
    """Consecutive ranges [start, stop) of ``counts`` summing to at most ``budget`` (or one
    item that alone is over it)."""
    total = np.cumsum(counts)
    start = 0
    while start < len(counts):
        base = int(total[start - 1]) if start else 0
        stop = max(int(np.searchsorted(total, base + budget, side="right")), start + 1)
        yield start, stop
        start = stop


def _expand(start: int, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Item ``start + r`` repeated counts[r] times, and 0 .. counts[r] - 1 beside it."""
    item = np.repeat(np.arange(start, start + len(counts)), counts)
    offset = np.arange(len(item)) - np.repeat(np.cumsum(counts) - counts, counts)
    return item, offset


def _inside_parity(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: True where ``points (n, 2)`` px has an odd number of wall crossings on
    a ray towards +x (so lies between the two walls of a valid road). Segments are listed
    in horizontal bands (of the mean height of a segment); a point is tested against the
    segments of its band only."""
    ay, by = walls[:, 0, 1], walls[:, 1, 1]
    low, high = np.minimum(ay, by), np.maximum(ay, by)
    y0 = float(low.min())
    height = max(float((high - low).mean()), (float(high.max()) - y0) / 4096, 1e-9)
    first = np.floor((low - y0) / height).astype(np.int64)
    seg, offset = _expand(0, np.floor((high - y0) / height).astype(np.int64) - first + 1)
    band = first[seg] + offset
    order = np.argsort(band, kind="stable")
    band, seg = band[order], seg[order]
    where = np.floor((points[:, 1] - y0) / height)
    lo = np.searchsorted(band, where, side="left")
    near = np.searchsorted(band, where, side="right") - lo
    crossings = np.zeros(len(points), dtype=np.int64)
    for start, stop in _chunks(near, PAIR_CHUNK):
        q, k = _expand(start, near[start:stop])
        w = walls[seg[lo[q] + k]]
        ax, ay, bx, by = w[:, 0, 0], w[:, 0, 1], w[:, 1, 0], w[:, 1, 1]
        px, py = points[q, 0], points[q, 1]
        straddle = (ay > py) != (by > py)
        dy = np.where(straddle, by - ay, 1.0)
        xint = ax + (py - ay) * (bx - ax) / dy
        crossings += np.bincount(q[straddle & (px < xint)], minlength=len(points))
    return crossings % 2 == 1
