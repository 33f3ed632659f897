"""Track generation: a random closed tile track from a seed, with evenly spaced checkpoints.

``generate_track(seed)`` draws a loop of the grid and its ports, then builds it as
``build_track(cells, ports)`` does, which the track editor (racer/track/edit.py) calls, from
the pieces' samples placed on their cells once and cached.

Units px, y up; the road is :data:`~racer.track.pieces.ROAD_WIDTH` wide on a 5 x 3 grid of
:data:`~racer.track.pieces.TILE` px tiles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from itertools import chain
from typing import NamedTuple

import numpy as np

from racer.track.layouts import COLS, ROWS, Cell, all_loops
from racer.track.pieces import HALF_WIDTH, TILE, Piece, edge_towards, piece_table
from racer.track.track import Track

CHECKPOINT_SPACING = 185.0
"""Target distance between checkpoints on a generated track, px (K = L / spacing, clipped)."""
MIN_CHECKPOINTS = 40
MAX_CHECKPOINTS = 50


MIN_LOOP_CELLS = 10
"""The fewest cells a loop passes through (all_loops' default: 71 loops of 10 to 14 cells)."""


def generate_track(seed: int) -> Track:
    """A new random tile track, the same for the same ``seed`` (a non-negative int).

    Draws (``numpy.random.default_rng(seed)``): one of the 71 loops of the 5 x 3 grid, its
    direction, the port slot (0, 1, 2) at every cell boundary it crosses, and where it
    starts: the middle of a straight piece if it has one, else of an S-bend, else of any
    piece. Then the track :func:`build_track` makes of that loop, starting at the start
    cell, and its ports. Valid by construction, so built without the Track constructor's
    checks, for speed (under 0.1 ms a track; tests/test_track_speed_identity.py puts
    generated tracks through those checks and the full validation).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    loops = all_loops(MIN_LOOP_CELLS)
    cells, choices = _loop_tiles(int(rng.integers(len(loops))), bool(rng.integers(2)))
    slots = rng.integers(0, 3, size=len(cells)).tolist()
    tiles = [row[3 * slots[j - 1] + slots[j]] for j, row in enumerate(choices)]
    first = _draw_start(rng, [tile.kind for tile in tiles])
    cells = cells[first:] + cells[:first]
    geometry = _geometry(tiles[first:] + tiles[:first])
    return Track._generated(*geometry, name=f"seed-{seed}", seed=int(seed), cells=cells)


def build_track(cells: Sequence[Cell], ports: Sequence[int] | Mapping[int, int], *,
                name: str = "track", seed: int | None = None) -> Track:
    """The tile track along the loop ``cells`` (``(col, row)`` in driving order, each a grid
    neighbour of the next and the last of the first, none repeated, at least 4) with port
    slot ``ports[j]`` (0, 1, 2: at 1/6, 1/2, 5/6 of the edge) where it crosses from
    ``cells[j]`` into ``cells[j + 1]`` (the last: into ``cells[0]``).

    The lap starts in the middle of ``cells[0]``'s piece; checkpoints: K = clip(round(lap
    length / 185 px), 40, 50) points evenly spaced by arc length along the centre line from
    there; gates are the cross-sections at them. Built by the Track constructor, with its
    checks, but not validated (tile tracks are valid by construction). A loop that is not
    one raises ValueError.
    """
    cells = tuple((int(c), int(r)) for c, r in cells)
    n = len(cells)
    if n < 4 or len(set(cells)) != n:
        raise ValueError(f"a loop needs at least 4 distinct cells, got {list(cells)}")
    if any(not (0 <= c < COLS and 0 <= r < ROWS) for c, r in cells):
        raise ValueError(f"cells must lie on the {COLS} x {ROWS} grid, got {list(cells)}")
    slots = [int(ports[j]) for j in range(n)]
    if any(s not in (0, 1, 2) for s in slots):
        raise ValueError(f"port slots must be 0, 1 or 2, got {slots}")
    table = piece_table()
    tiles = []
    for j, here in enumerate(cells):
        entry = edge_towards(here, cells[j - 1])
        exit_ = edge_towards(here, cells[(j + 1) % n])
        tiles.append(_tile(table[(entry, slots[j - 1], exit_, slots[j])], here))
    left, right, _, gates, *_ = _geometry(tiles)
    return Track(left, right, gates, name=name, seed=seed, cells=cells)


_Slice = tuple[bytes, ...]
"""Some samples of a tile, as the bytes of float64 arrays: the centre line's length px from
each sample to the next; the left wall, right wall and centre line ``(left + right) / 2``
at each (x, y); the left and right wall segments from each to the next (x0, y0, x1, y1)."""


class _Tile(NamedTuple):
    """A piece placed on a cell, in the slices a lap strip takes of it."""

    kind: str
    most: _Slice
    """All samples but the last (that is the next piece's first)."""
    second_half: _Slice
    """From the sample at ``mid`` on, but the last."""
    first_half: _Slice
    """Up to the sample at ``mid``, exclusive."""
    bounds: tuple[float, float, float, float]
    """The walls' (xmin, ymin, xmax, ymax) px."""


@cache
def _tile(piece: Piece, cell: Cell) -> _Tile:
    """``piece`` on ``cell`` (cached: 108 pieces on 15 cells at most).

    A piece's ends are ports, with axis-aligned tangents: their samples are exact in any
    tile's frame, so a piece's last sample is bit for bit the next piece's first, and the
    lengths and segments to it are those the whole lap's arrays give (a test checks every
    pair of pieces that meet).
    """
    centre = piece.points + np.array(cell) * TILE
    normal = np.stack([-piece.tangents[:, 1], piece.tangents[:, 0]], axis=1) * HALF_WIDTH
    # Offset first, then the normal, and the centre line as Track defines it (it can differ
    # from `centre` in the last bit): the floats generated tracks have always had.
    left, right = centre + normal, centre - normal
    mid = (left + right) / 2.0
    d = mid[1:] - mid[:-1]
    fields = (np.hypot(d[:, 0], d[:, 1]), left[:-1], right[:-1], mid[:-1],
              np.stack([left[:-1], left[1:]], axis=1), np.stack([right[:-1], right[1:]], axis=1))
    lo, hi = np.minimum(left, right).min(axis=0), np.maximum(left, right).max(axis=0)
    m = piece.mid
    return _Tile(piece.kind, tuple(f.tobytes() for f in fields),
                 tuple(f[m:].tobytes() for f in fields), tuple(f[:m].tobytes() for f in fields),
                 (*lo.tolist(), *hi.tolist()))


@cache
def _loop_tiles(index: int, reverse: bool
                ) -> tuple[tuple[Cell, ...], tuple[tuple[_Tile, ...], ...]]:
    """Loop ``index`` of all_loops(MIN_LOOP_CELLS), reversed or not, and for each of its
    cells the 9 tiles it may hold: ``[3 * slot_in + slot_out]``, slot_in the port slot with
    the previous cell and slot_out with the next one."""
    cells = all_loops(MIN_LOOP_CELLS)[index]
    if reverse:
        cells = cells[::-1]
    table = piece_table()
    n = len(cells)
    choices = []
    for j, here in enumerate(cells):
        entry = edge_towards(here, cells[j - 1])
        exit_ = edge_towards(here, cells[(j + 1) % n])
        choices.append(tuple(_tile(table[(entry, a, exit_, b)], here)
                             for a in range(3) for b in range(3)))
    return cells, tuple(choices)


def _draw_start(rng: np.random.Generator, kinds: list[str]) -> int:
    """The index of the start piece: a straight, else an S-bend, else any piece."""
    for kind in ("straight", "sbend", None):
        choice = [j for j, k in enumerate(kinds) if kind is None or k == kind]
        if choice:
            break
    return choice[int(rng.integers(len(choice)))] if len(choice) > 1 else choice[0]


_ZERO = np.zeros(1).tobytes()


@cache
def _steps(k: int) -> np.ndarray:
    return np.arange(k, dtype=np.float64)


def _geometry(tiles: Sequence[_Tile]) -> tuple:
    """The Track arrays of the tiles joined in order: left, right, centerline, gates,
    checkpoints, walls (read-only), lap_length, spawn, bounds.

    Each piece's last sample (the next one's first) is dropped; the strip starts at the
    middle of the first piece, whose first half goes last. Checkpoints: K points evenly
    spaced by arc length along the centre line from its first point; gates are the
    cross-sections there, interpolated between the walls' samples.
    """
    slices = [tile.most for tile in tiles]
    slices[0] = tiles[0].second_half
    slices.append(tiles[0].first_half)
    # All the arrays in one buffer, field after field (each tile's part of it in turn):
    # 0, the P lengths (so that their cumulative sum is the arc length at each point), the
    # left wall, right wall and centre line (P, 2), the wall segments (2P, 2, 2). Joining
    # bytes costs a fraction of concatenating as many small arrays; the buffer is immutable.
    buf = np.frombuffer(b"".join([_ZERO, *chain.from_iterable(zip(*slices, strict=True))]))
    p = (len(buf) - 1) // 15  # 1 + 2 + 2 + 2 + 4 + 4 floats a sample
    seg = buf[1 : p + 1]
    walls_lr = buf[p + 1 : 5 * p + 1].reshape(2, p, 2)
    left, right = walls_lr
    centerline = buf[5 * p + 1 : 7 * p + 1].reshape(p, 2)
    segments = buf[7 * p + 1 :].reshape(2 * p, 2, 2)
    cum = buf[: p + 1].cumsum()
    lap = float(cum[-1])
    k = min(max(round(lap / CHECKPOINT_SPACING), MIN_CHECKPOINTS), MAX_CHECKPOINTS)
    target = lap * _steps(k) / k
    # The segment each target lies on: the last point at or before it (cum[0] = 0 is).
    i = cum[1:].searchsorted(target, side="right")
    frac = ((target - cum[i]) / seg[i])[:, None]
    a = walls_lr.take(i, axis=1)
    g = a + frac * (walls_lr.take(i + 1, axis=1, mode="wrap") - a)
    gates = g.transpose(1, 0, 2).copy()
    checkpoints = (g[0] + g[1]) / 2.0
    gates.setflags(write=False)
    checkpoints.setflags(write=False)
    x0, y0, x1, y1 = checkpoints[:2].ravel().tolist()
    spawn = (x0, y0, math.degrees(math.atan2(y1 - y0, x1 - x0)))
    xmin, ymin, xmax, ymax = zip(*[tile.bounds for tile in tiles], strict=True)
    bounds = (min(xmin), min(ymin), max(xmax), max(ymax))
    return (left, right, centerline, gates, checkpoints, segments, float(seg.sum()), spawn,
            bounds)
