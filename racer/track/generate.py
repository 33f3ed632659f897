"""Track generation: a random closed tile track from a seed, with evenly spaced checkpoints.

``generate_track(seed)`` draws a loop of the grid and its ports, then builds it with
``build_track(cells, ports)``, which the track editor (racer/track/edit.py) calls too.

Units px, y up; the road is :data:`~racer.track.pieces.ROAD_WIDTH` wide on a 5 x 3 grid of
:data:`~racer.track.pieces.TILE` px tiles.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from racer.track.layouts import COLS, ROWS, Cell, all_loops
from racer.track.pieces import HALF_WIDTH, TILE, Piece, edge_towards, piece_table
from racer.track.track import Track
from racer.track.validate import closed_lengths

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
    piece. Then :func:`build_track` of that loop, starting at the start cell, and its ports.
    Valid by construction (not validated here, for speed: about 0.2 ms a track).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    cells, slots = _draw_loop(rng)
    first = _draw_start(rng, _pieces(cells, slots))
    n = len(cells)
    order = [(first + j) % n for j in range(n)]
    return build_track([cells[j] for j in order], [slots[j] for j in order],
                       name=f"seed-{seed}", seed=int(seed))


def build_track(cells: Sequence[Cell], ports: Sequence[int] | Mapping[int, int], *,
                name: str = "track", seed: int | None = None) -> Track:
    """The tile track along the loop ``cells`` (``(col, row)`` in driving order, each a grid
    neighbour of the next and the last of the first, none repeated, at least 4) with port
    slot ``ports[j]`` (0, 1, 2: at 1/6, 1/2, 5/6 of the edge) where it crosses from
    ``cells[j]`` into ``cells[j + 1]`` (the last: into ``cells[0]``).

    The lap starts in the middle of ``cells[0]``'s piece; checkpoints: K = clip(round(lap
    length / 185 px), 40, 50) points evenly spaced by arc length along the centre line from
    there; gates are the cross-sections at them. Not validated (tile tracks are valid by
    construction). A loop that is not one raises ValueError.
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
    left, right = _walls(cells, _pieces(cells, slots))
    return Track(left, right, _gates(left, right), name=name, seed=seed, cells=cells)


def _draw_loop(rng: np.random.Generator) -> tuple[tuple[Cell, ...], list[int]]:
    """A loop of cells in a random direction, and the port slot of each of its crossings
    (``slots[j]``: between cells j and j + 1)."""
    loops = all_loops(MIN_LOOP_CELLS)
    cells = loops[int(rng.integers(len(loops)))]
    if rng.integers(2):
        cells = cells[::-1]
    return cells, [int(s) for s in rng.integers(0, 3, size=len(cells))]


def _pieces(cells: Sequence[Cell], slots: Sequence[int]) -> list[Piece]:
    """The piece on each cell of the loop: from its port with the previous cell to its port
    with the next one (``slots[j]``: between cells j and j + 1)."""
    n = len(cells)
    table = piece_table()
    pieces: list[Piece] = []
    for j in range(n):
        here = cells[j]
        entry = edge_towards(here, cells[j - 1])
        exit_ = edge_towards(here, cells[(j + 1) % n])
        pieces.append(table[(entry, int(slots[j - 1]), exit_, int(slots[j]))])
    return pieces


def _draw_start(rng: np.random.Generator, pieces: list[Piece]) -> int:
    """The index of the start piece: a straight, else an S-bend, else any piece."""
    for kind in ("straight", "sbend", None):
        choice = [j for j, pc in enumerate(pieces) if kind is None or pc.kind == kind]
        if choice:
            break
    return choice[int(rng.integers(len(choice)))] if len(choice) > 1 else choice[0]


def _walls(cells: Sequence[Cell], pieces: list[Piece]) -> tuple[np.ndarray, np.ndarray]:
    """The left and right walls ``(P, 2)`` px of the pieces joined in order.

    Each piece's last point (the next one's first) is dropped; the strip starts at the
    middle of the first piece, whose second half goes last.
    """
    start = pieces[0]
    parts_p = [start.points[start.mid : -1]]
    parts_t = [start.tangents[start.mid : -1]]
    offsets = [np.array(cells[0]) * TILE]
    counts = [len(start.points) - 1 - start.mid]
    for j in range(1, len(pieces)):
        pc = pieces[j]
        parts_p.append(pc.points[:-1])
        parts_t.append(pc.tangents[:-1])
        offsets.append(np.array(cells[j]) * TILE)
        counts.append(len(pc.points) - 1)
    parts_p.append(start.points[: start.mid])
    parts_t.append(start.tangents[: start.mid])
    offsets.append(offsets[0])
    counts.append(start.mid)
    centre = np.concatenate(parts_p) + np.repeat(np.array(offsets), counts, axis=0)
    tan = np.concatenate(parts_t)
    normal = np.stack([-tan[:, 1], tan[:, 0]], axis=1) * HALF_WIDTH
    return centre + normal, centre - normal


def _gates(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """``(K, 2, 2)`` gates evenly spaced by arc length along the centre line (as Track
    computes it), the first at point 0."""
    mid = (left + right) / 2.0
    seg = closed_lengths(mid)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    lap = cum[-1]
    k = min(max(round(lap / CHECKPOINT_SPACING), MIN_CHECKPOINTS), MAX_CHECKPOINTS)
    target = lap * np.arange(k) / k
    i = np.searchsorted(cum, target, side="right") - 1
    frac = ((target - cum[i]) / seg[i])[:, None]
    i1 = (i + 1) % len(mid)
    g_left = left[i] + frac * (left[i1] - left[i])
    g_right = right[i] + frac * (right[i1] - right[i])
    return np.stack([g_left, g_right], axis=1)
