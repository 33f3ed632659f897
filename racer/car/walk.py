"""Rays cast by walking the road's quads: the compiled tick's fast path for the 5 readings.

A track's road is a closed strip of P cross-sections (``left[i]``, ``right[i]``); quad q is
the convex piece between sections q and q + 1 (mod P), its vertices counter-clockwise
V0 = left[q], V1 = right[q], V2 = right[q+1], V3 = left[q+1]; its edges V1->V2 and V3->V0
are wall segments P + q and q of ``Track.walls``, V0->V1 and V2->V3 are open chords to the
quads behind and ahead. A ray from a car inside quad q leaves it through exactly one edge:
the one whose start lies right of the ray and whose end lies left of it. Through a chord it
goes on in the next quad; through a wall it has hit its nearest wall. So a ray tests about
one vertex pair a quad it crosses (a 300 px ray crosses about six) instead of every segment
within its reach, and the wall it hits is read with the very arithmetic of
``fast._scan`` (that segment and its two neighbours on the wall, for a ray through a
vertex), so both give the same readings bit for bit.

Only tracks whose every quad is strictly convex and counter-clockwise walk
(``walkable``); a car outside every quad (past a wall) or a walk longer than MAX_STEPS
quads reads its rays by the scan over all segments instead (fast.py).
"""

from __future__ import annotations

import math

import numpy as np

from racer.car.params import RAY_ENDS

_RAYS = np.ascontiguousarray(RAY_ENDS)

ENDS = 1e-6
"""A ray crossing a wall segment closer than this share of its length to an end also
reads the neighbouring segments (fast._scan's rounding could pick either)."""

MAX_STEPS = 64
"""A walk through more quads than this gives up (the caller scans instead)."""

LX, LY, RX, RY = range(4)
"""Columns of a sections array (P, 4): left point x, y, right point x, y, px."""


def walkable(sections):  # pragma: no cover - runs compiled
    """Whether every quad of these sections (P, 4) is strictly convex and counter-clockwise,
    so that a ray leaves each through exactly one edge."""
    p = sections.shape[0]
    if p < 3:
        return False
    for q in range(p):
        b = _after(q, p)
        xs = (sections[q, LX], sections[q, RX], sections[b, RX], sections[b, LX])
        ys = (sections[q, LY], sections[q, RY], sections[b, RY], sections[b, LY])
        for k in range(4):
            k1, k2 = (k + 1) % 4, (k + 2) % 4
            turn = ((xs[k1] - xs[k]) * (ys[k2] - ys[k1]) - (ys[k1] - ys[k]) * (xs[k2] - xs[k1]))
            if not turn > 0.0:
                return False
    return True


def _after(q, p):  # pragma: no cover - runs compiled
    """q + 1 mod p, for q in [0, p), without the division a % costs."""
    return q + 1 if q + 1 < p else 0


def _before(q, p):  # pragma: no cover - runs compiled
    return q - 1 if q > 0 else p - 1


def _inside(x, y, v0x, v0y, v1x, v1y, v2x, v2y, v3x, v3y):  # pragma: no cover
    """Whether (x, y) lies in the counter-clockwise quad V0 V1 V2 V3 (edges included)."""
    # & rather than and: four sure products beat three hard-to-guess branches
    return (((v1x - v0x) * (y - v0y) - (v1y - v0y) * (x - v0x) >= 0.0)
            & ((v2x - v1x) * (y - v1y) - (v2y - v1y) * (x - v1x) >= 0.0)
            & ((v3x - v2x) * (y - v2y) - (v3y - v2y) * (x - v2x) >= 0.0)
            & ((v0x - v3x) * (y - v3y) - (v0y - v3y) * (x - v3x) >= 0.0))


def _holds(sections, s0, p, q, x, y):  # pragma: no cover - runs compiled
    """Whether quad q (of the sections from row s0, p of them) holds (x, y)."""
    a, b = s0 + q, s0 + _after(q, p)
    return _inside(x, y, sections[a, LX], sections[a, LY], sections[a, RX], sections[a, RY],
                   sections[b, RX], sections[b, RY], sections[b, LX], sections[b, LY])


def locate(x, y, first, last, quad_list, sections, s0, p):  # pragma: no cover
    """The first quad (local index) of quad_list[first:last] holding (x, y), or -1."""
    for k in range(first, last):
        if _holds(sections, s0, p, quad_list[k], x, y):
            return quad_list[k]
    return -1


def _hit(x, y, rdx, rdy, ax, ay, ex, ey, best):  # pragma: no cover - runs compiled
    """fast._scan's reading of ray (rdx, rdy) from (x, y) on the segment from (ax, ay)
    along (ex, ey): (min(best, t), v), v where the ray crosses the segment's line as a
    share of its length (-1 where it is parallel)."""
    px, py = -(x - ax), -(y - ay)
    den = rdx * ey - rdy * ex
    if den == 0.0:
        return best, -1.0
    t = (px * ey - py * ex) / den
    v = (px * rdy - py * rdx) / den
    if 0.0 <= t <= best and 0.0 <= v <= 1.0:
        return t, v
    return best, v


def _side(rdx, rdy, vx, vy, x, y):  # pragma: no cover - runs compiled
    """> 0 where vertex (vx, vy) lies left of the ray from (x, y) along (rdx, rdy)."""
    return rdx * (vy - y) - rdy * (vx - x)


def rays(i, x, y, cos_a, sin_a, q, sections, s0, p, segments, seg0, obs):  # pragma: no cover
    """Car i's 5 readings at (x, y) facing (cos_a, sin_a) in quad q into obs[i, :5], walking
    the quads; False where a walk gives up (obs[i] then partly written). segments: wall
    rows, the left wall's P segments from row seg0, the right wall's from seg0 + P."""
    a, b = s0 + q, s0 + _after(q, p)
    start = (sections[a, LX], sections[a, LY], sections[a, RX], sections[a, RY],
             sections[b, LX], sections[b, LY], sections[b, RX], sections[b, RY])
    for r in range(_RAYS.shape[0]):
        rdx = _RAYS[r, 0] * cos_a - _RAYS[r, 1] * sin_a  # as fast._scan turns them
        rdy = _RAYS[r, 0] * sin_a + _RAYS[r, 1] * cos_a
        ex, ey = x + rdx, y + rdy  # the ray's end
        lx0, ly0, rx0, ry0, lx1, ly1, rx1, ry1 = start
        sl0, sr0 = _side(rdx, rdy, lx0, ly0, x, y), _side(rdx, rdy, rx0, ry0, x, y)
        sl1, sr1 = _side(rdx, rdy, lx1, ly1, x, y), _side(rdx, rdy, rx1, ry1, x, y)
        at = q
        reading = -1.0  # given up, unless the walk ends
        for _ in range(MAX_STEPS):
            if sr1 <= 0.0 < sl1:  # V2 -> V3: on to the quad ahead, unless the ray ends here
                if (lx1 - rx1) * (ey - ry1) - (ly1 - ry1) * (ex - rx1) >= 0.0:
                    reading = 1.0
                    break
                at = _after(at, p)
                lx0, ly0, rx0, ry0, sl0, sr0 = lx1, ly1, rx1, ry1, sl1, sr1
                b = s0 + _after(at, p)
                lx1, ly1 = sections[b, LX], sections[b, LY]
                rx1, ry1 = sections[b, RX], sections[b, RY]
                sl1, sr1 = _side(rdx, rdy, lx1, ly1, x, y), _side(rdx, rdy, rx1, ry1, x, y)
                continue
            if sl0 <= 0.0 < sr0:  # V0 -> V1: back to the quad behind, unless it ends here
                if (rx0 - lx0) * (ey - ly0) - (ry0 - ly0) * (ex - lx0) >= 0.0:
                    reading = 1.0
                    break
                at = _before(at, p)
                lx1, ly1, rx1, ry1, sl1, sr1 = lx0, ly0, rx0, ry0, sl0, sr0
                a = s0 + at
                lx0, ly0 = sections[a, LX], sections[a, LY]
                rx0, ry0 = sections[a, RX], sections[a, RY]
                sl0, sr0 = _side(rdx, rdy, lx0, ly0, x, y), _side(rdx, rdy, rx0, ry0, x, y)
                continue
            if sr0 <= 0.0 < sr1:  # V1 -> V2: the right wall
                first = seg0 + p
            elif sl1 <= 0.0 < sl0:  # V3 -> V0: the left wall
                first = seg0
            else:
                break  # no edge leads out: (x, y) is not inside the quad
            j = first + at
            reading, v = _hit(x, y, rdx, rdy, segments[j, 0], segments[j, 1],
                              segments[j, 4], segments[j, 5], 1.0)
            if not ENDS <= v <= 1.0 - ENDS:
                # through (or next to) a vertex: the scan reads the wall's neighbouring
                # segments too, and its rounding may pick either (well inside the
                # segment, none can be hit nearer: they lie in other quads)
                for k in (first + _before(at, p), first + _after(at, p)):
                    reading, _ = _hit(x, y, rdx, rdy, segments[k, 0], segments[k, 1],
                                      segments[k, 4], segments[k, 5], reading)
            break
        if reading < 0.0:
            return False
        obs[i, r] = reading
    return True


def clearance(x, y, first, last, segments, cell_segs):  # pragma: no cover - runs compiled
    """Distance (px) from (x, y) to the nearest of the segments cell_segs[first:last],
    as fast._scan measures it; inf for none."""
    nearest2 = np.inf
    for k in range(first, last):
        j = cell_segs[k]
        nearest2 = min(nearest2, distance2(x - segments[j, 0], y - segments[j, 1],
                                           segments[j, 4], segments[j, 5], segments[j, 6]))
    return math.sqrt(nearest2)


def distance2(wx, wy, ex, ey, inverse):  # pragma: no cover - runs compiled
    """Squared distance (px^2) to a segment from a point (wx, wy) off its start, the segment
    running (ex, ey) with inverse = 1 / its squared length: the tick's one formula."""
    u = min(max((wx * ex + wy * ey) * inverse, 0.0), 1.0)
    dx, dy = wx - u * ex, wy - u * ey
    return dx * dx + dy * dy


def quad_lists(sections, origin_x, origin_y, size, nx, ny):  # pragma: no cover
    """(quad_start (C+1,), quad_list): for each cell of the grid, the quads whose bounding
    box meets it, ascending."""
    p = sections.shape[0]
    boxes = np.empty((p, 4), dtype=np.int64)
    total = 0
    for q in range(p):
        b = (q + 1) % p
        lo_x = min(min(sections[q, LX], sections[q, RX]), min(sections[b, LX], sections[b, RX]))
        hi_x = max(max(sections[q, LX], sections[q, RX]), max(sections[b, LX], sections[b, RX]))
        lo_y = min(min(sections[q, LY], sections[q, RY]), min(sections[b, LY], sections[b, RY]))
        hi_y = max(max(sections[q, LY], sections[q, RY]), max(sections[b, LY], sections[b, RY]))
        boxes[q, 0] = min(max(int(math.floor((lo_x - origin_x) / size)), 0), nx - 1)
        boxes[q, 1] = min(max(int(math.floor((hi_x - origin_x) / size)), 0), nx - 1)
        boxes[q, 2] = min(max(int(math.floor((lo_y - origin_y) / size)), 0), ny - 1)
        boxes[q, 3] = min(max(int(math.floor((hi_y - origin_y) / size)), 0), ny - 1)
        total += (boxes[q, 1] - boxes[q, 0] + 1) * (boxes[q, 3] - boxes[q, 2] + 1)
    counts = np.zeros(nx * ny, dtype=np.int64)
    for q in range(p):
        for cy in range(boxes[q, 2], boxes[q, 3] + 1):
            for cx in range(boxes[q, 0], boxes[q, 1] + 1):
                counts[cy * nx + cx] += 1
    quad_start = np.zeros(nx * ny + 1, dtype=np.int64)
    for c in range(nx * ny):
        quad_start[c + 1] = quad_start[c] + counts[c]
    cursor = quad_start[:-1].copy()
    quad_list = np.empty(total, dtype=np.int64)
    for q in range(p):
        for cy in range(boxes[q, 2], boxes[q, 3] + 1):
            for cx in range(boxes[q, 0], boxes[q, 1] + 1):
                c = cy * nx + cx
                quad_list[cursor[c]] = q
                cursor[c] += 1
    return quad_start, quad_list
