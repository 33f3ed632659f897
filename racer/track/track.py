"""Track: a closed road given by its two walls, with checkpoint gates and a spawn.

Frame: x right, y up, px; angles in degrees counter-clockwise from +x. A track is a closed
strip of P cross-sections: ``left[i]`` and ``right[i]`` are the walls on the driver's left
and right at the i-th cross-section, in driving order; point P-1 joins back to point 0.
Its K gates cross the road; a checkpoint is a gate's midpoint.

Tracks come from :func:`generate_track` (a random tile loop, reproducible from a seed), from
our JSON format (:meth:`Track.save` / :meth:`Track.load`), or from the original game's gate
CSV (:meth:`Track.from_gates_csv`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from racer.car.params import CAR_RADIUS
from racer.car.wallgrid import point_segment_distance
from racer.errors import TrackError
from racer.files import atomic_write_text
from racer.track.layouts import all_loops
from racer.track.pieces import HALF_WIDTH, TILE, Piece, edge_towards, piece_table

FORMAT = "racer-track"
VERSION = 1
CHECKPOINT_SPACING = 185.0
"""Target distance between checkpoints on a generated track, px (K = L / spacing, clipped)."""
MIN_CHECKPOINTS = 40
MAX_CHECKPOINTS = 50
CLOSE_GAP_FACTOR = 3.0
"""A loop is open when its closing gap exceeds this many times the median gate gap."""

_JSON_KEYS = ("format", "version", "name", "seed", "left", "right", "gates", "spawn", "cells")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _next(points: np.ndarray) -> np.ndarray:
    """``points`` shifted by one round the closed polyline: row i holds point i + 1."""
    return np.concatenate([points[1:], points[:1]])


def _closed_lengths(points: np.ndarray) -> np.ndarray:
    """``(P,)`` lengths px of the segments of the closed polyline ``points (P, 2)``."""
    d = _next(points) - points
    return np.hypot(d[:, 0], d[:, 1])


class Track:
    """A closed road between two walls, with gates, checkpoints and a spawn.

    Attributes (arrays are float64, px, read-only):

    - ``left``, ``right``: ``(P, 2)`` the wall polylines on the driver's left and right,
      closed (P-1 joins 0; the first point is not repeated), matched index by index;
    - ``gates``: ``(K, 2, 2)`` for each checkpoint, its gate: [left point, right point];
    - ``centerline``: ``(P, 2)`` ``(left + right) / 2``, starting at checkpoint 0;
    - ``lap_length``: float, length px of the closed centre line;
    - ``spawn``: ``(x, y, angle_deg)`` where cars start (by default checkpoint 0, facing
      checkpoint 1);
    - ``seed`` (int or None), ``name`` (str), ``cells``: the tile cells ``(col, row)`` of
      a generated track in driving order, else ``()``;
    - ``bounds``: ``(xmin, ymin, xmax, ymax)`` px of the walls.

    The constructor checks nothing: call :meth:`validate` for tracks from outside.
    """

    def __init__(
        self,
        left: np.ndarray,
        right: np.ndarray,
        gates: np.ndarray,
        spawn: Sequence[float] | None = None,
        *,
        name: str = "track",
        seed: int | None = None,
        cells: Sequence[tuple[int, int]] = (),
    ) -> None:
        """Build a track from ``left``, ``right`` ``(P, 2)`` and ``gates`` ``(K, 2, 2)``, px.

        ``spawn`` ``(x, y, angle_deg)`` defaults to checkpoint 0 facing checkpoint 1.
        """
        self.left = _frozen(left)
        self.right = _frozen(right)
        self.gates = _frozen(gates)
        self.name = str(name)
        self.seed = None if seed is None else int(seed)
        self.cells: tuple[tuple[int, int], ...] = tuple((int(c), int(r)) for c, r in cells)
        if self.gates.ndim == 3 and self.gates.shape[1:] == (2, 2):
            self._checkpoints = _frozen((self.gates[:, 0] + self.gates[:, 1]) / 2.0)
        else:
            self._checkpoints = _frozen(np.zeros((0, 2)))
        if self.left.shape == self.right.shape and self.left.ndim == 2:
            self.centerline = _frozen((self.left + self.right) / 2.0)
            self.lap_length = float(np.sum(_closed_lengths(self.centerline)))
            self._walls = _frozen(
                np.concatenate(
                    [
                        np.stack([self.left, _next(self.left)], axis=1),
                        np.stack([self.right, _next(self.right)], axis=1),
                    ]
                )
            )
        else:
            self.centerline = _frozen(np.zeros((0, 2)))
            self.lap_length = 0.0
            self._walls = _frozen(np.zeros((0, 2, 2)))
        if spawn is None:
            cp = self._checkpoints
            if len(cp) >= 2:
                dx, dy = cp[1] - cp[0]
                spawn = (cp[0, 0], cp[0, 1], math.degrees(math.atan2(dy, dx)))
            elif len(cp) == 1:
                spawn = (cp[0, 0], cp[0, 1], 0.0)
            else:
                spawn = (math.nan, math.nan, math.nan)
        self.spawn: tuple[float, float, float] = tuple(float(v) for v in spawn)  # type: ignore[assignment]
        if self._walls.size:
            pts = self._walls[:, 0]
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            self.bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        else:
            self.bounds = (math.nan, math.nan, math.nan, math.nan)

    # ------------------------------------------------------------------ views

    @property
    def checkpoints(self) -> np.ndarray:
        """``(K, 2)`` float64 px: the gates' midpoints, in driving order (read-only)."""
        return self._checkpoints

    @property
    def walls(self) -> np.ndarray:
        """``(2P, 2, 2)`` float64 px wall segments [start, end]: the P left segments
        ``left[i] -> left[i+1 mod P]``, then the P right segments (read-only)."""
        return self._walls

    def __repr__(self) -> str:
        return (
            f"Track(name={self.name!r}, seed={self.seed}, points={len(self.left)}, "
            f"checkpoints={len(self._checkpoints)}, lap_length={self.lap_length:.0f})"
        )

    # ------------------------------------------------------------- validation

    def validate(self, source: str = "track") -> None:
        """Check that this is a drivable closed road; raise TrackError(f"{source}: ...").

        Faults: bad shapes or non-finite values; fewer than 3 strip points or 2 gates; an
        open loop (the gap from the last checkpoint to the first over 3 times the median
        gap between consecutive ones); a repeated point in a wall; two wall segments that
        cross or touch (adjacent segments of one wall share an endpoint and are exempt);
        a checkpoint or the spawn off the road (ray-cast parity against all walls); the
        spawn closer than 30 px to a wall. O(M^2) in the M = 2P wall segments, vectorized.
        """
        left, right, gates = self.left, self.right, self.gates
        if left.ndim != 2 or left.shape[1:] != (2,):
            raise TrackError(f"{source}: left wall must have shape (P, 2), got {left.shape}")
        if right.shape != left.shape:
            raise TrackError(
                f"{source}: right wall must have the left wall's shape {left.shape}, "
                f"got {right.shape}"
            )
        if gates.ndim != 3 or gates.shape[1:] != (2, 2):
            raise TrackError(f"{source}: gates must have shape (K, 2, 2), got {gates.shape}")
        for label, arr in (("left wall", left), ("right wall", right), ("gates", gates)):
            if not np.isfinite(arr).all():
                raise TrackError(f"{source}: {label} holds a non-finite value (NaN or inf)")
        if len(self.spawn) != 3 or not all(math.isfinite(v) for v in self.spawn):
            raise TrackError(f"{source}: spawn must be 3 finite numbers x, y, angle_deg")
        p, k = len(left), len(gates)
        if p < 3:
            raise TrackError(f"{source}: the road needs at least 3 cross-sections, got {p}")
        if k < 2:
            raise TrackError(f"{source}: the track needs at least 2 gates, got {k}")

        cp = self._checkpoints
        gaps = _closed_lengths(cp)
        median = float(np.median(gaps[:-1]))
        if gaps[-1] > CLOSE_GAP_FACTOR * median:
            raise TrackError(
                f"{source}: not a closed loop: the last gate is {gaps[-1]:.0f} px from the "
                f"first (the median gap between gates is {median:.0f} px)"
            )

        for label, wall in (("left", left), ("right", right)):
            seg = _closed_lengths(wall)
            bad = np.flatnonzero(seg == 0.0)
            if bad.size:
                x, y = wall[bad[0]]
                raise TrackError(
                    f"{source}: {label} wall repeats a point at index {bad[0]} ({x:.0f}, {y:.0f})"
                )
        hit = _first_wall_contact(self._walls, p)
        if hit is not None:
            (x, y), what = hit
            raise TrackError(f"{source}: walls cross each other near ({x:.0f}, {y:.0f}) ({what})")

        on_road = _inside_parity(cp, self._walls)
        if not on_road.all():
            i = int(np.flatnonzero(~on_road)[0])
            raise TrackError(
                f"{source}: checkpoint {i} at ({cp[i, 0]:.0f}, {cp[i, 1]:.0f}) is not on the road"
            )
        sp = np.array([self.spawn[:2]])
        if not _inside_parity(sp, self._walls)[0]:
            raise TrackError(
                f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is not on the road"
            )
        dist = float(point_segment_distance(sp[0, 0], sp[0, 1],
                                            self._walls.reshape(-1, 4)).min())
        if dist < CAR_RADIUS:
            raise TrackError(
                f"{source}: spawn ({sp[0, 0]:.0f}, {sp[0, 1]:.0f}) is {dist:.1f} px from a "
                f"wall; a car needs {CAR_RADIUS:.0f} px"
            )

    # ------------------------------------------------------------------ files

    def to_json_dict(self) -> dict[str, Any]:
        """The track as the JSON object :meth:`save` writes (lists of floats)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "seed": self.seed,
            "left": self.left.tolist(),
            "right": self.right.tolist(),
            "gates": self.gates.tolist(),
            "spawn": list(self.spawn),
            "cells": [list(c) for c in self.cells],
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the track as JSON to ``path``, atomically (a temporary file in the same
        directory, then ``os.replace``). Floats are written exactly (repr round-trips)."""
        path = Path(path)
        text = json.dumps(self.to_json_dict(), allow_nan=False, separators=(",", ":"))
        try:
            atomic_write_text(path, text + "\n")
        except OSError as e:
            raise TrackError(f"{path}: cannot write: {e.strerror or e}") from None

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Track:
        """Read a track JSON written by :meth:`save`; check its keys and types, build and
        validate it. Every fault raises TrackError naming the file (and the key)."""
        src = os.fspath(path)
        text = _read_text(src)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise TrackError(
                f"{src}: not valid JSON: {e.msg} at line {e.lineno} column {e.colno}"
            ) from None
        except RecursionError:
            raise TrackError(f"{src}: not valid JSON: nested too deeply") from None
        if not isinstance(data, dict):
            raise TrackError(f"{src}: expected a JSON object with keys {', '.join(_JSON_KEYS)}")
        for key in _JSON_KEYS:
            if key not in data:
                raise TrackError(f"{src}: key {key!r} missing")
        if data["format"] != FORMAT:
            raise TrackError(f"{src}: key 'format' must be {FORMAT!r}, got {data['format']!r}")
        if data["version"] != VERSION or isinstance(data["version"], bool):
            raise TrackError(
                f"{src}: key 'version' must be {VERSION}, got {data['version']!r}"
            )
        name = data["name"]
        if not isinstance(name, str):
            raise TrackError(f"{src}: key 'name' must be a string, got {name!r}")
        seed = data["seed"]
        if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
            raise TrackError(f"{src}: key 'seed' must be an integer or null, got {seed!r}")
        left = _number_array(src, "left", data["left"], (2,))
        right = _number_array(src, "right", data["right"], (2,))
        gates = _number_array(src, "gates", data["gates"], (2, 2))
        spawn = data["spawn"]
        if not (isinstance(spawn, list) and len(spawn) == 3 and all(map(_is_number, spawn))):
            raise TrackError(f"{src}: key 'spawn' must be 3 numbers [x, y, angle_deg]")
        cells = data["cells"]
        if not (
            isinstance(cells, list)
            and all(
                isinstance(c, list)
                and len(c) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) for v in c)
                for c in cells
            )
        ):
            raise TrackError(f"{src}: key 'cells' must be a list of [col, row] integer pairs")
        track = cls(
            left, right, gates, [float(v) for v in spawn],
            name=name, seed=seed, cells=[(c[0], c[1]) for c in cells],
        )
        track.validate(src)
        return track

    @classmethod
    def from_gates_csv(cls, path: str | os.PathLike[str]) -> Track:
        """Read the original game's gate CSV: one gate a row, ``x_left,y_left,x_right,y_right``
        px, in driving order (blank lines and one leading non-numeric header row are skipped;
        a last row repeating the first one is dropped).

        The strip is the gates themselves (left wall = the gates' left points, right wall =
        their right points), one checkpoint per gate; the spawn is gate 0's midpoint facing
        gate 1's midpoint. Validated; errors name the file and the row (line number).
        """
        src = os.fspath(path)
        text = _read_text(src)
        rows: list[list[float]] = []
        seen_first = False
        for lineno, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            fields = [f.strip() for f in line.split(",")]
            first = not seen_first
            seen_first = True
            values: list[float] = []
            bad_field: str | None = None
            for f in fields:
                try:
                    values.append(float(f))
                except ValueError:
                    bad_field = f
                    break
            if bad_field is not None:
                if first:
                    continue  # a header row
                raise TrackError(f"{src}: row {lineno}: {bad_field!r} is not a number")
            if len(values) != 4:
                raise TrackError(
                    f"{src}: row {lineno}: expected 4 numbers x_left,y_left,x_right,y_right, "
                    f"got {len(values)}"
                )
            if not all(math.isfinite(v) for v in values):
                raise TrackError(f"{src}: row {lineno}: values must be finite, got {line.strip()}")
            rows.append(values)
        if len(rows) > 2 and rows[-1] == rows[0]:
            rows.pop()  # the loop closed by repeating the first gate
        if not rows:
            raise TrackError(f"{src}: no gate rows x_left,y_left,x_right,y_right")
        g = np.asarray(rows, dtype=np.float64).reshape(-1, 2, 2)
        track = cls(g[:, 0], g[:, 1], g, name=Path(src).stem)
        track.validate(src)
        return track

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Track:
        """Load a track file: ``.csv`` -> :meth:`from_gates_csv`, anything else -> :meth:`load`."""
        if os.fspath(path).lower().endswith(".csv"):
            return cls.from_gates_csv(path)
        return cls.load(path)


# ---------------------------------------------------------------- file helpers


def _read_text(src: str) -> str:
    """The UTF-8 text of file ``src``; TrackError naming the file for every fault."""
    try:
        with open(src, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise TrackError(f"{src}: no such file") from None
    except IsADirectoryError:
        raise TrackError(f"{src}: is a directory, not a track file") from None
    except PermissionError:
        raise TrackError(f"{src}: permission denied") from None
    except OSError as e:
        raise TrackError(f"{src}: cannot read: {e.strerror or e}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise TrackError(f"{src}: not UTF-8 text (bad byte at offset {e.start})") from None


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _number_array(src: str, key: str, value: object, inner: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float64 array of shape ``(n, *inner)`` (nested lists of numbers)."""
    shape = "[x, y]" if inner == (2,) else "[[x_left, y_left], [x_right, y_right]]"
    msg = f"{src}: key {key!r} must be a list of {shape} numbers"

    def ok(v: object, dims: tuple[int, ...]) -> bool:
        if not dims:
            return _is_number(v)
        return isinstance(v, list) and len(v) == dims[0] and all(ok(x, dims[1:]) for x in v)

    if not isinstance(value, list) or not all(ok(v, inner) for v in value):
        raise TrackError(msg)
    arr = np.asarray(value, dtype=np.float64)
    return arr.reshape((len(value), *inner))


# ------------------------------------------------------------------- geometry


def _cross(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    return ax * by - ay * bx


def _first_wall_contact(
    walls: np.ndarray, p: int
) -> tuple[tuple[float, float], str] | None:
    """The first pair of wall segments ``walls (2P, 2, 2)`` that cross or touch, as
    (approximate contact point px, description), or None. Segments i and i+1 of one closed
    wall (and its last and first) share an endpoint and are exempt, unless they fold back
    onto each other."""
    m = len(walls)
    a, b = walls[:, 0], walls[:, 1]
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)

    def name(i: int) -> str:
        return f"left wall segment {i}" if i < p else f"right wall segment {i - p}"

    # Adjacent segments: exempt from the crossing test, but they must not fold back.
    nxt = np.concatenate([np.arange(1, p + 1) % p, p + np.arange(1, p + 1) % p])
    u = b - a
    v = u[nxt]
    fold = (_cross(u[:, 0], u[:, 1], v[:, 0], v[:, 1]) == 0.0) & (np.sum(u * v, axis=1) < 0.0)
    if fold.any():
        i = int(np.flatnonzero(fold)[0])
        x, y = b[i]
        return (float(x), float(y)), f"{name(i)} folds back on {name(int(nxt[i]))}"

    # Candidate pairs i < j whose bounding boxes overlap (or touch).
    overlap = (
        (lo[:, None, 0] <= hi[None, :, 0])
        & (lo[None, :, 0] <= hi[:, None, 0])
        & (lo[:, None, 1] <= hi[None, :, 1])
        & (lo[None, :, 1] <= hi[:, None, 1])
    )
    overlap = np.triu(overlap, k=1)
    idx = np.arange(m)
    overlap[idx, nxt] = False
    overlap[nxt, idx] = False
    i, j = np.nonzero(overlap)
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
    return (float(x), float(y)), f"{name(int(i[h]))} and {name(int(j[h]))}"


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


# ------------------------------------------------------------------ generation


def generate_track(seed: int) -> Track:
    """A new random tile track, the same for the same ``seed`` (a non-negative int).

    Draws (``numpy.random.default_rng(seed)``): one of the 71 loops of the 5 x 3 grid, its
    direction, the port slot (0, 1, 2) at every cell boundary it crosses, and where it
    starts: the middle of a straight piece if it has one, else of an S-bend, else of any
    piece. Checkpoints: K = clip(round(lap_length / 185 px), 40, 50) points evenly spaced by
    arc length along the centre line from the start; gates are the cross-sections there.
    Valid by construction (not validated here, for speed: about 0.1-0.2 ms a track).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    loops = all_loops()
    cells = loops[int(rng.integers(len(loops)))]
    if rng.integers(2):
        cells = cells[::-1]
    n = len(cells)
    slots = rng.integers(0, 3, size=n)  # slots[j]: the port between cells j and j+1
    table = piece_table()
    pieces: list[Piece] = []
    for j in range(n):
        here = cells[j]
        entry = edge_towards(here, cells[j - 1])
        exit_ = edge_towards(here, cells[(j + 1) % n])
        pieces.append(table[(entry, int(slots[j - 1]), exit_, int(slots[j]))])

    # The start: the middle of a straight, else of an S-bend, else of any piece.
    for kind in ("straight", "sbend", None):
        choice = [j for j, pc in enumerate(pieces) if kind is None or pc.kind == kind]
        if choice:
            break
    first = choice[int(rng.integers(len(choice)))] if len(choice) > 1 else choice[0]
    order = [(first + j) % n for j in range(n)]

    # Join the pieces, dropping each piece's last point (the next one's first), starting
    # at the middle of the first piece: its second half goes last.
    start = pieces[first]
    parts_p = [start.points[start.mid : -1]]
    parts_t = [start.tangents[start.mid : -1]]
    offsets = [np.array(cells[first]) * TILE]
    counts = [len(start.points) - 1 - start.mid]
    for j in order[1:]:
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
    left = centre + normal
    right = centre - normal

    # Checkpoints evenly spaced by arc length along the centre line (as Track computes it).
    mid = (left + right) / 2.0
    seg = _closed_lengths(mid)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    lap = cum[-1]
    k = min(max(round(lap / CHECKPOINT_SPACING), MIN_CHECKPOINTS), MAX_CHECKPOINTS)
    target = lap * np.arange(k) / k
    i = np.searchsorted(cum, target, side="right") - 1
    frac = ((target - cum[i]) / seg[i])[:, None]
    i1 = (i + 1) % len(mid)
    g_left = left[i] + frac * (left[i1] - left[i])
    g_right = right[i] + frac * (right[i1] - right[i])
    gates = np.stack([g_left, g_right], axis=1)
    return Track(
        left,
        right,
        gates,
        name=f"seed-{seed}",
        seed=int(seed),
        cells=[cells[j] for j in order],
    )
