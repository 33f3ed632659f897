"""The track editor's model: a loop being laid on the 5 x 3 grid of tiles, with its ports.

Pure Python (no pyglet): :class:`TrackDraft` holds the cells laid so far, in order, and the
port slot (0, 1, 2: at 1/6, 1/2, 5/6 of the tile edge, counted along +x or +y as in
:mod:`racer.track.pieces`) of every edge the chain crosses. Its :meth:`~TrackDraft.verdict`
says in one line why it cannot be raced yet, and :meth:`~TrackDraft.track` builds the
Track with the generator's own :func:`~racer.track.generate.build_track`, so an edited
track is made exactly as a generated one is. World px, y up; a cell ``(col, row)`` covers
``[col, col + 1] x [row, row + 1]`` times TILE. The verdict names a cell as the editor's
grid numbers it on screen: by its place in the chain, from 1 ("cells 2 and 3").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racer.errors import TrackError
from racer.track.generate import MIN_LOOP_CELLS, build_track
from racer.track.layouts import COLS, ROWS, Cell
from racer.track.pieces import SLOTS, TILE, edge_towards, piece_table, port_point
from racer.track.track import Track

DEFAULT_SLOT = 1
"""The port of an edge until one is chosen: the middle of the edge."""
PORT_TOLERANCE = 1.0
"""px: how close a track's centre line must pass to a port for :meth:`from_track`."""

Edge = frozenset[Cell]
"""An edge between two neighbouring cells: the pair, unordered."""


def is_neighbour(a: Cell, b: Cell) -> bool:
    """True when cells ``a`` and ``b`` share an edge of the grid."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1


def port_position(a: Cell, b: Cell, slot: int) -> tuple[float, float]:
    """World px of port ``slot`` on the edge between neighbouring cells ``a`` and ``b``."""
    x, y = np.asarray(a, dtype=float) * TILE + port_point(edge_towards(a, b), slot)
    return float(x), float(y)


def _cell(cell: Sequence[int]) -> Cell:
    c, r = (int(v) for v in cell)
    if not (0 <= c < COLS and 0 <= r < ROWS):
        raise ValueError(f"cell {(c, r)} is off the {COLS} x {ROWS} grid")
    return c, r


class TrackDraft:
    """A chain of grid cells being laid into a loop, with the port slot of each crossing.

    ``cells``: the cells in driving order (none repeated; two in a row need not touch yet:
    the verdict says where they do not). Crossing ``i`` is the edge from ``cells[i]`` into
    ``cells[i + 1]``; the last, ``len(cells) - 1``, closes the loop into ``cells[0]`` when
    those two touch. A port belongs to its edge, so it stays where it was put when cells
    are removed and laid again. Every change can be undone.
    """

    def __init__(self, cells: Sequence[Cell] = (), ports: dict[int, int] | None = None, *,
                 name: str = "", seed: int | None = None) -> None:
        """A draft of ``cells`` (in order) with ``ports`` (crossing index -> slot; the
        rest DEFAULT_SLOT). ``name`` and ``seed``: the track it came from; its Track
        keeps them while the draft is unchanged; an edited one is named
        ``f"{name}, edited"`` (or "edited") and has no seed."""
        self.cells: list[Cell] = []
        self._slots: dict[Edge, int] = {}
        self._history: list[tuple[tuple[Cell, ...], dict[Edge, int]]] = []
        for cell in cells:
            cell = _cell(cell)
            if cell in self.cells:
                raise ValueError(f"cell {cell} is laid twice")
            self.cells.append(cell)
        for crossing, slot in (ports or {}).items():
            self._set_slot(crossing, slot)
        self.name, self.seed = name, seed
        self._original = self.state()
        self._cache: tuple | None = None

    # ------------------------------------------------------------------ edits

    def toggle(self, cell: Cell) -> bool:
        """A click on ``cell``: remove it if laid (anywhere in the chain), else :meth:`add`
        it. Returns True (a click always changes the draft)."""
        cell = _cell(cell)
        if cell in self.cells:
            self._remember()
            self.cells.remove(cell)
            return True
        return self.add(cell)

    def add(self, cell: Cell) -> bool:
        """Lay ``cell`` unless it is laid already (False): into the first gap of the chain
        (two cells in a row that do not touch, left where a cell was taken out) whose cell
        before it touches ``cell``; else after the last cell (if the two do not touch, the
        verdict says so)."""
        cell = _cell(cell)
        if cell in self.cells:
            return False
        self._remember()
        at = len(self.cells)
        for i in range(len(self.cells) - 1):
            a, b = self.cells[i], self.cells[i + 1]
            if not is_neighbour(a, b) and is_neighbour(a, cell):
                at = i + 1
                break
        self.cells.insert(at, cell)
        return True

    def set_port(self, crossing: int, slot: int) -> None:
        """Put the port of crossing ``crossing`` (an index of :attr:`ports`) at ``slot``
        (0, 1, 2). A crossing the chain does not have raises ValueError."""
        if slot not in (0, 1, 2):
            raise ValueError(f"a port slot is 0, 1 or 2, got {slot!r}")
        if crossing not in self.ports:
            raise ValueError(f"no crossing {crossing}; the chain has {sorted(self.ports)}")
        if self.ports[crossing] != slot:
            self._remember()
            self._set_slot(crossing, slot)

    def clear(self) -> bool:
        """Remove every cell (the ports stay with their edges); False when already empty."""
        if not self.cells:
            return False
        self._remember()
        self.cells = []
        return True

    def undo(self) -> bool:
        """Take back the last change (toggle, add, set_port, clear); False when there is
        none."""
        if not self._history:
            return False
        cells, self._slots = self._history.pop()
        self.cells = list(cells)
        return True

    def _remember(self) -> None:
        self._history.append((tuple(self.cells), dict(self._slots)))

    def _set_slot(self, crossing: int, slot: int) -> None:
        self._slots[self._edge(crossing)] = int(slot)

    # ------------------------------------------------------------------ views

    def _edge(self, crossing: int) -> Edge:
        n = len(self.cells)
        if not 0 <= crossing < n:
            raise ValueError(f"no crossing {crossing}; the chain has {n} cells")
        a, b = self.cells[crossing], self.cells[(crossing + 1) % n]
        if not is_neighbour(a, b) or (crossing == n - 1 and n < 3):
            raise ValueError(f"cells {a} and {b} do not share an edge")
        return frozenset((a, b))

    @property
    def ports(self) -> dict[int, int]:
        """Crossing index -> port slot, for every crossing the chain makes (the closing
        one, ``len(cells) - 1``, when the last cell touches the first)."""
        n, out = len(self.cells), {}
        for i in range(n):
            a, b = self.cells[i], self.cells[(i + 1) % n]
            if is_neighbour(a, b) and (i < n - 1 or n >= 3):
                out[i] = self._slots.get(frozenset((a, b)), DEFAULT_SLOT)
        return out

    @property
    def closed(self) -> bool:
        """True when every cell touches the next and the last touches the first."""
        n = len(self.cells)
        return n >= 3 and len(self.ports) == n

    def state(self) -> tuple:
        """A hashable snapshot of the draft: (cells, sorted (crossing, slot) pairs)."""
        return tuple(self.cells), tuple(sorted(self.ports.items()))

    def verdict(self) -> str:
        """"" when the draft races; else one line saying why not: "not a closed loop: ...",
        "too short: ...", or what :func:`~racer.track.validate.validate_track` finds (walls
        that cross, a checkpoint off the road)."""
        return self._built()[0]

    def track(self) -> Track | None:
        """The Track of the draft when :meth:`verdict` is "", else None."""
        return self._built()[1]

    def _built(self) -> tuple[str, Track | None]:
        state = self.state()
        if self._cache is None or self._cache[0] != state:
            self._cache = (state, *self._build())
        return self._cache[1], self._cache[2]

    def _build(self) -> tuple[str, Track | None]:
        cells, n = self.cells, len(self.cells)
        if n == 0:
            return "not a closed loop: no cells laid yet (click or drag through the grid)", None
        for i, (a, b) in enumerate(zip(cells, cells[1:], strict=False)):
            if not is_neighbour(a, b):
                return (f"not a closed loop: cells {i + 1} and {i + 2} are not grid "
                        "neighbours"), None
        if not self.closed:
            return (f"not a closed loop: the chain of {n} cell{'s' * (n != 1)} ends at "
                    f"cell {n}, not next to its start, cell 1"), None
        if n < MIN_LOOP_CELLS:
            return (f"too short: a loop passes through at least {MIN_LOOP_CELLS} cells, as "
                    f"the generator's do; this one has {n}"), None
        pristine = self.state() == self._original and bool(self.name)
        name = self.name if pristine else f"{self.name}, edited" if self.name else "edited"
        track = build_track(cells, self.ports, name=name, seed=self.seed if pristine else None)
        try:
            track.validate("draft")
        except TrackError as error:
            return str(error).removeprefix("draft: "), None
        return "", track

    def preview(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The centre line across each laid cell, world px, as ``(points (n, 2), unit
        tangents (n, 2))``: the generator's piece where the cell's both ports are known; a
        straight from its one port to the cell's centre at an end of an open chain; just
        the centre for a lone cell."""
        n, ports, out = len(self.cells), self.ports, []
        table = piece_table()
        for i, cell in enumerate(self.cells):
            origin = np.asarray(cell, dtype=float) * TILE
            ends = []  # (edge of this cell, slot) towards the previous, then the next cell
            for j, other in ((i - 1) % n, self.cells[i - 1]), (i, self.cells[(i + 1) % n]):
                if j in ports and other != cell:
                    ends.append((edge_towards(cell, other), ports[j]))
                else:
                    ends.append(None)
            centre = origin + TILE / 2
            if ends[0] and ends[1] and ends[0][0] != ends[1][0]:
                piece = table[(*ends[0], *ends[1])]
                out.append((origin + piece.points, piece.tangents.copy()))
                continue
            pts = [origin + port_point(*e) for e in ends[:1] if e] + [centre]
            pts += [origin + port_point(*e) for e in ends[1:] if e]
            pts = np.array(pts)
            d = np.diff(pts, axis=0) if len(pts) > 1 else np.array([[1.0, 0.0]])
            t = d[0] / np.hypot(*d[0])
            out.append((pts, np.tile(t, (len(pts), 1))))
        return out

    # ------------------------------------------------------------------ tracks

    @classmethod
    def from_track(cls, track: Track) -> TrackDraft:
        """The draft of a tile track (generated, or saved by the editor): its cells in
        driving order, each port read off where the centre line crosses the shared edge.
        Unchanged, its :meth:`track` is the same track (a generated one: its seed's). A
        track without cells (a gate CSV) or whose road misses the ports raises
        TrackError."""
        cells = list(track.cells)
        if len(cells) < 3:
            raise TrackError(f"{track.name}: not a tile track (no grid cells): the editor "
                             "opens generated tracks and tracks it saved")
        centre, ports = np.asarray(track.centerline), {}
        for i, a in enumerate(cells):
            b = cells[(i + 1) % len(cells)]
            if not is_neighbour(a, b):
                raise TrackError(f"{track.name}: cells {a} and {b} are not grid neighbours")
            gaps = [float(np.hypot(*(centre - port_position(a, b, s)).T).min())
                    for s in range(len(SLOTS))]
            slot = int(np.argmin(gaps))
            if gaps[slot] > PORT_TOLERANCE:
                raise TrackError(f"{track.name}: the road crosses from {a} into {b} at no "
                                 "port: not a tile track")
            ports[i] = slot
        return cls(cells, ports, name=track.name, seed=track.seed)


def cells_around_the_border() -> list[Cell]:
    """The 12-cell ring round the edge of the 5 x 3 grid, counter-clockwise from (0, 0)."""
    ring = [(c, 0) for c in range(COLS)] + [(COLS - 1, r) for r in range(1, ROWS)]
    ring += [(c, ROWS - 1) for c in range(COLS - 2, -1, -1)]
    return ring + [(0, r) for r in range(ROWS - 2, 0, -1)]
