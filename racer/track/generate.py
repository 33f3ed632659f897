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
from typing import NamedTuple

import numpy as np

from racer.car.fast import AVAILABLE, CACHE, njit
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
    checks, for speed (about 50 us a track, its arithmetic compiled by numba;
    tests/test_track_speed_identity.py puts generated tracks through those checks and the
    full validation).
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


def place_every_tile() -> None:
    """Place every piece a loop can hold on its cells now (about 80 ms, once a process),
    which generate_track otherwise does on the first track of each loop: benchmarks call
    this before they start timing."""
    for index in range(len(all_loops(MIN_LOOP_CELLS))):
        for reverse in (False, True):
            _loop_tiles(index, reverse)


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
    strips: tuple[bytes, bytes, bytes]
    """Those samples (``most``), those from the sample at ``mid`` on and those before it, as
    the strips _lap_arrays joins: a slice's n as a float64, then its fields' bytes."""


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
    m, n = piece.mid, len(fields[0])

    def strip(part: slice, count: int) -> bytes:
        return b"".join([np.float64(count).tobytes(), *(f[part].tobytes() for f in fields)])

    return _Tile(piece.kind, tuple(f.tobytes() for f in fields),
                 (strip(slice(None), n), strip(slice(m, None), n - m), strip(slice(m), m)))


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


def _lap_arrays(buf):
    """The Track arrays of the strips joined in ``buf`` (float64, in driving order, each
    strip as in _Tile.strips: n, then its n samples' lengths, left, right, centre line,
    left and right wall segments), in one writable float64 array, flat: left, right,
    centerline (P, 2), walls (2P, 2, 2), the P lengths, gates (K, 2, 2), checkpoints
    (K, 2); and P, K, the first two checkpoints' (x0, y0, x1, y1), the walls' (xmin, ymin,
    xmax, ymax).

    Plain loops over floats, compiled when numba is there, run as they are when not: the
    same IEEE operations in the same order either way, those numpy did here before (its
    cumulative sum adds left to right; searchsorted(side="right"); g = a + frac * (b - a);
    no fastmath), so the same tracks bit for bit.
    """
    # The arc length at the last point, added up left to right as numpy's cumsum does.
    p = 0
    lap = 0.0
    e = 0
    while e < len(buf):
        n = int(buf[e])
        for j in range(e + 1, e + 1 + n):
            lap += buf[j]
        p += n
        e += 1 + 15 * n
    q = lap / CHECKPOINT_SPACING  # round(q): half to even
    r = math.floor(q)
    if q - r > 0.5 or (q - r == 0.5 and r % 2 == 1):
        r += 1
    k = min(max(int(r), MIN_CHECKPOINTS), MAX_CHECKPOINTS)
    # Where each array begins in out: left (2P floats), right, centre line, the left then
    # the right wall segments (8P), the lengths (P), gates (4K), checkpoints (2K).
    w = 2 * p
    seg, gates = 7 * w, 15 * p
    cps = gates + 4 * k
    out = np.empty(cps + 2 * k)
    s = 0  # samples so far
    e = 0
    while e < len(buf):
        n = int(buf[e])
        o = e + 1
        out[seg + s : seg + s + n] = buf[o : o + n]
        o += n
        for field in (0, w, 2 * w):  # left, right, centre line
            out[field + 2 * s : field + 2 * (s + n)] = buf[o : o + 2 * n]
            o += 2 * n
        for field in (3 * w, 5 * w):  # left, right wall segments
            out[field + 4 * s : field + 4 * (s + n)] = buf[o : o + 4 * n]
            o += 4 * n
        s += n
        e = o
    # K targets evenly spaced, ascending, each on the segment from the last point at or
    # before it (point 0, at 0, is): cum and length, the arc length at point i and to i + 1.
    i = 0
    cum = 0.0
    length = out[seg]
    for j in range(k):
        target = lap * j / k
        while i + 1 < p and cum + length <= target:
            cum += length
            i += 1
            length = out[seg + i]
        frac = (target - cum) / length
        a, b = 2 * i, 2 * ((i + 1) % p)  # left[i], left[i + 1 wrapped], right's w on
        for c in range(2):
            gl = out[a + c] + frac * (out[b + c] - out[a + c])
            gr = out[w + a + c] + frac * (out[w + b + c] - out[w + a + c])
            out[gates + 4 * j + c] = gl
            out[gates + 4 * j + 2 + c] = gr
            out[cps + 2 * j + c] = (gl + gr) / 2.0
    # The walls' box over all their points, as the Track constructor has it.
    box = (float(out[0 : 2 * w : 2].min()), float(out[1 : 2 * w : 2].min()),
           float(out[0 : 2 * w : 2].max()), float(out[1 : 2 * w : 2].max()))
    first = (float(out[cps]), float(out[cps + 1]), float(out[cps + 2]), float(out[cps + 3]))
    return out, p, k, first, box


if AVAILABLE:
    _lap_arrays = njit(cache=CACHE, nogil=True)(_lap_arrays)


def _geometry(tiles: Sequence[_Tile]) -> tuple:
    """The Track arrays of the tiles joined in order: left, right, centerline, gates,
    checkpoints, walls (read-only), lap_length, spawn, bounds.

    Each piece's last sample (the next one's first) is dropped; the strip starts at the
    middle of the first piece, whose first half goes last. Checkpoints: K points evenly
    spaced by arc length along the centre line from its first point; gates are the
    cross-sections there, interpolated between the walls' samples.
    """
    # The strips in one buffer (joining bytes costs a fraction of concatenating arrays),
    # _lap_arrays' arrays in another, read-only, that the Track's are views of.
    strips = [tile.strips[0] for tile in tiles]
    strips[0] = tiles[0].strips[1]
    strips.append(tiles[0].strips[2])
    out, p, k, (x0, y0, x1, y1), bounds = _lap_arrays(np.frombuffer(b"".join(strips)))
    out.setflags(write=False)
    w = 2 * p
    gates = 15 * p
    return (out[:w].reshape(p, 2), out[w : 2 * w].reshape(p, 2),
            out[2 * w : 3 * w].reshape(p, 2), out[gates : gates + 4 * k].reshape(k, 2, 2),
            out[gates + 4 * k :].reshape(k, 2), out[3 * w : 7 * w].reshape(2 * p, 2, 2),
            # lap_length: numpy's (pairwise) sum of the lengths, not the last cum's
            float(np.add.reduce(out[7 * w : gates])),
            (x0, y0, math.degrees(math.atan2(y1 - y0, x1 - x0))), bounds)
