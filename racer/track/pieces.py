"""Tile pieces: the road inside one 768 px tile, from an entry port to an exit port.

Frame: x right, y up, px; a tile's local coordinates are ``[0, TILE] x [0, TILE]``. Each
tile edge has three port slots at 128, 384 and 640 px from the edge's low end (slot 0, 1, 2
counted along +x on the bottom and top edges, along +y on the left and right edges), so two
neighbouring tiles agree on where a shared port is.

Every piece is defined once in a canonical frame, entering the bottom edge heading up (+y):

- straight: leave the top edge at the same slot;
- S-bend: leave the top edge at another slot; the lateral offset follows half a cosine wave,
  so the centre line's curvature radius is at least ``2 * (TILE / pi)**2 / 512 ~ 233 px``
  (well above the 96 px half width: the offset walls never fold);
- curve: leave the right edge: a straight, a quarter arc of the largest radius that fits,
  and a straight; a left curve is the mirror image of a right one.

Rotating the canonical piece about the tile centre by a multiple of 90 degrees gives the
piece for any entry edge. The centre line comes as sample points with exact unit tangents;
the walls are the centre line offset by +-HALF_WIDTH along the left normal ``(-ty, tx)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Literal

import numpy as np

TILE = 768.0
"""Side of a square tile, px."""
ROAD_WIDTH = 192.0
"""Width of the road, px."""
HALF_WIDTH = ROAD_WIDTH / 2.0
"""Distance from the centre line to each wall, px."""
SLOTS = (128.0, 384.0, 640.0)
"""Port positions along an edge from its low end, px (1/6, 1/2 and 5/6 of the edge)."""
ARC_STEP_DEG = 7.5
"""Largest angle between two samples of an arc, degrees."""

Edge = Literal["bottom", "right", "top", "left"]
EDGES: tuple[Edge, ...] = ("bottom", "right", "top", "left")
"""Tile edges; the index of an edge is how many quarter turns CCW take the bottom edge there."""
PieceKind = Literal["straight", "sbend", "curve"]

_CENTRE = np.array([TILE / 2.0, TILE / 2.0])


@dataclass(frozen=True, eq=False)
class Piece:
    """The centre line of the road across one tile, in the tile's local frame.

    ``points``: ``(n, 2)`` float64 samples, px, from the entry port to the exit port (both
    exactly on the tile edge); ``tangents``: ``(n, 2)`` float64 exact unit tangents at the
    samples, in driving direction; ``mid``: index of the sample at (about) half the piece's
    length; ``length``: length of the sampled centre line, px.
    """

    kind: PieceKind
    entry: tuple[Edge, int]
    exit: tuple[Edge, int]
    points: np.ndarray
    tangents: np.ndarray
    mid: int
    length: float

    @property
    def normals(self) -> np.ndarray:
        """``(n, 2)`` unit left normals (left as the driver sees it), ``(-ty, tx)``."""
        return np.stack([-self.tangents[:, 1], self.tangents[:, 0]], axis=1)

    def walls(self) -> tuple[np.ndarray, np.ndarray]:
        """The left and right walls, each ``(n, 2)`` px: points +- HALF_WIDTH * normals."""
        off = HALF_WIDTH * self.normals
        return self.points + off, self.points - off


def port_point(edge: Edge, slot: int) -> np.ndarray:
    """Local position ``(2,)`` px of port ``slot`` (0, 1, 2) on ``edge`` of a tile."""
    s = SLOTS[slot]
    if edge == "bottom":
        return np.array([s, 0.0])
    if edge == "top":
        return np.array([s, TILE])
    if edge == "left":
        return np.array([0.0, s])
    if edge == "right":
        return np.array([TILE, s])
    raise ValueError(f"unknown edge {edge!r}; expected one of {EDGES}")


_EDGE_OF_STEP: dict[tuple[int, int], Edge] = {
    (1, 0): "right", (-1, 0): "left", (0, 1): "top", (0, -1): "bottom"
}


def edge_towards(cell: tuple[int, int], other: tuple[int, int]) -> Edge:
    """The edge of ``cell`` shared with the neighbouring cell ``other``."""
    try:
        return _EDGE_OF_STEP[(other[0] - cell[0], other[1] - cell[1])]
    except KeyError:
        raise ValueError(f"cells {cell} and {other} are not neighbours") from None


def _rot(v: np.ndarray, k: int) -> np.ndarray:
    """Rotate vectors ``(..., 2)`` by ``k`` quarter turns CCW (exact: swaps and negations)."""
    k %= 4
    x, y = v[..., 0], v[..., 1]
    if k == 0:
        out = (x, y)
    elif k == 1:
        out = (-y, x)
    elif k == 2:
        out = (-x, -y)
    else:
        out = (y, -x)
    return np.stack(out, axis=-1)


def _straight(s: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Canonical straight at x = s: its two ends and its middle."""
    pts = np.array([[s, 0.0], [s, TILE / 2.0], [s, TILE]])
    tan = np.tile([0.0, 1.0], (3, 1))
    return pts, tan, 1


def _sbend(s_in: float, s_out: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Canonical S-bend from (s_in, 0) to (s_out, TILE): x = s_in + d (1 - cos(pi y/T)) / 2.

    Sampled uniformly in y, with enough samples that the tangent turns at most about
    ARC_STEP_DEG between two of them (16 for an offset of 256 px, 26 for 512 px).
    """
    d = s_out - s_in
    k = math.pi / TILE
    # Largest turn between samples ~ max curvature * step = d k^2 / 2 * (TILE / n).
    n = max(16, math.ceil(abs(d) * k * k / 2.0 * TILE / math.radians(ARC_STEP_DEG)))
    n += n % 2
    u = np.linspace(0.0, 1.0, n + 1)
    y = TILE * u
    x = s_in + d * (1.0 - np.cos(math.pi * u)) / 2.0
    dxdy = d * k / 2.0 * np.sin(math.pi * u)
    norm = np.sqrt(1.0 + dxdy * dxdy)
    pts = np.stack([x, y], axis=1)
    tan = np.stack([dxdy / norm, 1.0 / norm], axis=1)
    # The ends exactly on the ports, heading exactly up.
    pts[0] = (s_in, 0.0)
    pts[-1] = (s_out, TILE)
    tan[0] = tan[-1] = (0.0, 1.0)
    return pts, tan, n // 2


def _curve_right(s1: float, s2: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Canonical right turn from (s1, 0) heading up to (TILE, s2) heading right.

    If ``s1 + s2 >= TILE``: straight up to y0 = s1 + s2 - TILE, then a quarter arc of radius
    ``TILE - s1`` centred on the right edge at (TILE, y0). Otherwise a quarter arc of radius
    ``s2`` centred on the bottom edge at (s1 + s2, 0), then straight right.
    """
    if s1 + s2 >= TILE:
        r = TILE - s1
        l1 = s1 + s2 - TILE
    else:
        r = s2
        l1 = 0.0
    arc = r * math.pi / 2.0
    l2 = TILE - (s1 + r)
    total = l1 + arc + l2
    n_arc = math.ceil(90.0 / ARC_STEP_DEG)
    params = [0.0]
    params += list(l1 + np.linspace(0.0, arc, n_arc + 1))
    params.append(total)
    params = sorted(set(params))
    svals = [params[0]]
    for p in params[1:]:
        if p - svals[-1] > 1e-9:
            svals.append(p)
    # A sample at half the length, for the start of a lap.
    half = total / 2.0
    nearest = min(range(len(svals)), key=lambda i: abs(svals[i] - half))
    if abs(svals[nearest] - half) > 1.0:
        svals.append(half)
        svals.sort()
        nearest = svals.index(half)
    s = np.asarray(svals)
    theta = np.clip((s - l1) / r, 0.0, math.pi / 2.0)
    cx, cy = s1 + r, l1
    x = np.where(s <= l1, s1, np.where(s <= l1 + arc, cx - r * np.cos(theta), cx + (s - l1 - arc)))
    y = np.where(s <= l1, s, np.where(s <= l1 + arc, cy + r * np.sin(theta), cy + r))
    tx = np.where(s <= l1, 0.0, np.where(s <= l1 + arc, np.sin(theta), 1.0))
    ty = np.where(s <= l1, 1.0, np.where(s <= l1 + arc, np.cos(theta), 0.0))
    tan = np.stack([tx, ty], axis=1)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    pts = np.stack([x, y], axis=1)
    # The ends exactly on the ports, with exact tangents.
    pts[0] = (s1, 0.0)
    pts[-1] = (TILE, s2)
    tan[0] = (0.0, 1.0)
    tan[-1] = (1.0, 0.0)
    return pts, tan, nearest


@cache
def make_piece(entry_edge: Edge, entry_slot: int, exit_edge: Edge, exit_slot: int) -> Piece:
    """The piece entering its tile at port (entry_edge, entry_slot) and leaving at port
    (exit_edge, exit_slot), in tile-local coordinates (px). Cached: treat it as read-only."""
    if entry_edge == exit_edge:
        raise ValueError(f"a piece cannot enter and leave by the same edge {entry_edge!r}")
    k = EDGES.index(entry_edge)
    # Ports in the canonical frame, where the entry edge is the bottom one.
    p_in = _CENTRE + _rot(port_point(entry_edge, entry_slot) - _CENTRE, -k)
    p_out = _CENTRE + _rot(port_point(exit_edge, exit_slot) - _CENTRE, -k)
    s_in = float(p_in[0])
    kind: PieceKind
    if p_out[1] == TILE:
        s_out = float(p_out[0])
        if s_out == s_in:
            kind = "straight"
            pts, tan, mid = _straight(s_in)
        else:
            kind = "sbend"
            pts, tan, mid = _sbend(s_in, s_out)
    elif p_out[0] == TILE:
        kind = "curve"
        pts, tan, mid = _curve_right(s_in, float(p_out[1]))
    else:
        kind = "curve"
        pts, tan, mid = _curve_right(TILE - s_in, float(p_out[1]))
        pts[:, 0] = TILE - pts[:, 0]
        tan[:, 0] = -tan[:, 0]
    pts = _CENTRE + _rot(pts - _CENTRE, k)
    tan = _rot(tan, k)
    pts.setflags(write=False)
    tan.setflags(write=False)
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    return Piece(kind, (entry_edge, entry_slot), (exit_edge, exit_slot), pts, tan, mid, length)


@cache
def piece_table() -> dict[tuple[Edge, int, Edge, int], Piece]:
    """Every piece, keyed by (entry_edge, entry_slot, exit_edge, exit_slot): 108 of them."""
    return {
        (a, i, b, j): make_piece(a, i, b, j)
        for a in EDGES
        for b in EDGES
        if a != b
        for i in range(3)
        for j in range(3)
    }
