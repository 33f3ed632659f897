"""Loop layouts: the simple cycles of the 5 x 3 grid of tiles.

A cell is ``(col, row)`` with ``0 <= col < COLS`` and ``0 <= row < ROWS``; two cells are
neighbours when they share an edge. A layout is a simple cycle of that grid graph, given as
its cells in order round the loop (the last cell is a neighbour of the first; no cell is
repeated). The grid is bipartite, so every cycle has an even number of cells: with at least
10 cells there are 71 of them (28 of 10 cells, 29 of 12, 14 of 14).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

COLS = 5
ROWS = 3

Cell = tuple[int, int]
Loop = tuple[Cell, ...]


def neighbours(cell: Cell) -> tuple[Cell, ...]:
    """The grid cells that share an edge with ``cell``, in a fixed order (E, N, W, S)."""
    col, row = cell
    out = []
    for dc, dr in ((1, 0), (0, 1), (-1, 0), (0, -1)):
        c, r = col + dc, row + dr
        if 0 <= c < COLS and 0 <= r < ROWS:
            out.append((c, r))
    return tuple(out)


def canonical_loop(cells: Sequence[Cell]) -> Loop:
    """The canonical form of a cycle: start at its smallest cell, then go towards the smaller
    of that cell's two loop neighbours. Both directions and every rotation of one cycle give
    the same result, so it identifies the layout a track was built on."""
    seq = [tuple(c) for c in cells]
    n = len(seq)
    i = min(range(n), key=seq.__getitem__)
    fwd = seq[i:] + seq[:i]
    if n > 2 and fwd[-1] < fwd[1]:
        fwd = [fwd[0]] + fwd[:0:-1]
    return tuple((int(c), int(r)) for c, r in fwd)


@cache
def _all_cycles() -> tuple[Loop, ...]:
    """Every simple cycle of the grid (4 cells or more), canonical, sorted by (length, cells)."""
    cells = [(c, r) for c in range(COLS) for r in range(ROWS)]
    found: list[Loop] = []
    for start in cells:
        # Depth-first search over paths from `start` through cells larger than `start` only,
        # so each cycle is found from its smallest cell, once per direction.
        path = [start]
        on_path = {start}
        stack = [iter(neighbours(start))]
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                stack.pop()
                on_path.discard(path.pop())
                continue
            if nxt == start:
                if len(path) >= 4 and path[1] < path[-1]:
                    found.append(tuple(path))
                continue
            if nxt < start or nxt in on_path:
                continue
            path.append(nxt)
            on_path.add(nxt)
            stack.append(iter(neighbours(nxt)))
    found.sort(key=lambda loop: (len(loop), loop))
    return tuple(found)


def all_loops(min_cells: int = 10) -> tuple[Loop, ...]:
    """Every simple cycle of the 5 x 3 grid through at least ``min_cells`` cells.

    Returns a tuple of loops in a fixed canonical order (by number of cells, then by the
    cells); each loop is a tuple of ``(col, row)`` cells in order round the loop, in its
    canonical form (see :func:`canonical_loop`). ``all_loops()`` has 71 loops.
    """
    return _loops(int(min_cells))


@cache
def _loops(min_cells: int) -> tuple[Loop, ...]:
    return tuple(loop for loop in _all_cycles() if len(loop) >= min_cells)
