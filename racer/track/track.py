"""Track: the data of a closed road given by its two walls, with checkpoint gates and a spawn.

Frame: x right, y up, px; angles in degrees counter-clockwise from +x. A track is a closed
strip of P cross-sections: ``left[i]`` and ``right[i]`` are the walls on the driver's left
and right at the i-th cross-section, in driving order; point P-1 joins back to point 0.
Its K gates cross the road; a checkpoint is a gate's midpoint. Validation lives in
:mod:`racer.track.validate`, the file formats in :mod:`racer.track.formats`, generation in
:mod:`racer.track.generate`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from racer.errors import TrackError
from racer.track import formats
from racer.track.validate import (
    MAX_COORDINATE,
    MAX_GATES,
    MAX_POINTS,
    MAX_SPAN,
    closed_lengths,
    next_points,
    validate_track,
)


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

    The constructor checks shapes, values and the limits every track keeps (at most
    10,000 points a wall and 10,000 gates, coordinates within +-1,000,000 px, the walls
    spanning at most 50,000 px either way: :mod:`racer.track.validate` says why);
    :meth:`validate` checks the geometry (call it for tracks from outside).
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
        source: str = "track",
    ) -> None:
        """Build a track from ``left``, ``right`` ``(P, 2)`` (3 <= P <= 10,000) and ``gates``
        ``(K, 2, 2)`` (2 <= K <= 10,000), px, all finite and within the limits. ``spawn``
        ``(x, y, angle_deg)`` defaults to checkpoint 0 facing checkpoint 1. Bad shapes or
        values raise TrackError(f"{source}: ...")."""
        self.left = _frozen(left, "left wall", source)
        self.right = _frozen(right, "right wall", source)
        self.gates = _frozen(gates, "gates", source)
        _check_arrays(self.left, self.right, self.gates, source)
        given = None if spawn is None else _spawn(spawn, source)
        _check_counts(len(self.left), len(self.gates), source)
        _check_extent(self.left, self.right, self.gates, given, source)
        self.name = str(name)
        self.seed = None if seed is None else int(seed)
        self.cells: tuple[tuple[int, int], ...] = tuple((int(c), int(r)) for c, r in cells)
        self._checkpoints = _frozen((self.gates[:, 0] + self.gates[:, 1]) / 2.0)
        self.centerline = _frozen((self.left + self.right) / 2.0)
        self.lap_length = float(np.sum(closed_lengths(self.centerline)))
        self._walls = _frozen(
            np.concatenate(
                [
                    np.stack([self.left, next_points(self.left)], axis=1),
                    np.stack([self.right, next_points(self.right)], axis=1),
                ]
            )
        )
        if given is None:
            cp = self._checkpoints
            dx, dy = cp[1] - cp[0]
            given = (float(cp[0, 0]), float(cp[0, 1]), math.degrees(math.atan2(dy, dx)))
        self.spawn: tuple[float, float, float] = given
        pts = self._walls[:, 0]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        self.bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @classmethod
    def _generated(
        cls,
        left: np.ndarray,
        right: np.ndarray,
        centerline: np.ndarray,
        gates: np.ndarray,
        checkpoints: np.ndarray,
        walls: np.ndarray,
        lap_length: float,
        spawn: tuple[float, float, float],
        bounds: tuple[float, float, float, float],
        *,
        name: str,
        seed: int | None,
        cells: tuple[tuple[int, int], ...],
    ) -> Track:
        """A track from arrays computed as the constructor computes them (read-only float64,
        C-contiguous), without its checks: for the generator's tracks, valid by
        construction (tests build them through the constructor too and validate them)."""
        track = cls.__new__(cls)
        track.left, track.right, track.gates = left, right, gates
        track.name, track.seed, track.cells = name, seed, cells
        track._checkpoints, track.centerline, track.lap_length = checkpoints, centerline, lap_length
        track._walls, track.spawn, track.bounds = walls, spawn, bounds
        return track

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

        See :func:`racer.track.validate.validate_track`: consecutive checkpoints apart, no
        repeated wall point, no crossing walls (the segments closing the loop included), the
        spawn and the checkpoints on the road, the spawn 30 px clear. Gaps between gates
        may be any length.
        """
        validate_track(self, source)

    # ------------------------------------------------------------------ files

    def to_json_dict(self) -> dict[str, Any]:
        """The track as the JSON object :meth:`save` writes (lists of floats)."""
        return formats.json_dict(self)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the track as JSON to ``path``, atomically (a temporary file in the same
        directory, then ``os.replace``). Floats are written exactly (repr round-trips)."""
        formats.write_json(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Track:
        """Read a track JSON written by :meth:`save`; check its keys and types, build and
        validate it. Every fault raises TrackError naming the file (and the key)."""
        src = os.fspath(path)
        track = cls(**formats.read_json(src), source=src)
        track.validate(src)
        return track

    @classmethod
    def from_gates_csv(cls, path: str | os.PathLike[str]) -> Track:
        """Read the original game's gate CSV: one gate a row, ``x_left,y_left,x_right,y_right``
        px, in driving order (blank lines and one leading non-numeric header row are skipped;
        a last row repeating the first one is dropped).

        The strip is the gates themselves (left wall = the gates' left points, right wall =
        their right points, each joined gate to gate and the last back to the first however
        far apart, as the original game's walls are: some of its tracks have a straight tile
        with a single gate, 768 px from the next), one checkpoint per gate; the spawn is
        gate 0's midpoint facing gate 1's midpoint. At least 3 gates. Validated
        (:meth:`validate`); errors name the file and the row (line number).
        """
        src = os.fspath(path)
        track = cls(**formats.read_gates_csv(src), source=src)
        track.validate(src)
        return track

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Track:
        """Load a track file: ``.csv`` -> :meth:`from_gates_csv`, anything else -> :meth:`load`."""
        if os.fspath(path).lower().endswith(".csv"):
            return cls.from_gates_csv(path)
        return cls.load(path)


# ------------------------------------------------------------ constructor checks


def _frozen(a: Any, label: str = "array", source: str = "track") -> np.ndarray:
    """``a`` as a read-only C-contiguous float64 array (TrackError if it holds no numbers)."""
    try:
        a = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise TrackError(f"{source}: {label} must be an array of numbers") from None
    a.setflags(write=False)
    return a


def _check_arrays(left: np.ndarray, right: np.ndarray, gates: np.ndarray, source: str) -> None:
    """Walls ``(P, 2)`` of one shape, gates ``(K, 2, 2)``, every value finite."""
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


def _check_counts(p: int, k: int, source: str) -> None:
    if p < 3:
        raise TrackError(f"{source}: the road needs at least 3 cross-sections, got {p}")
    if k < 2:
        raise TrackError(f"{source}: the track needs at least 2 gates, got {k}")
    if p > MAX_POINTS:
        raise TrackError(f"{source}: the walls have {p:,} points each; allowed: at most "
                         f"{MAX_POINTS:,}")
    if k > MAX_GATES:
        raise TrackError(f"{source}: {k:,} gates; allowed: at most {MAX_GATES:,}")


def _check_extent(left: np.ndarray, right: np.ndarray, gates: np.ndarray,
                  spawn: tuple[float, float, float] | None, source: str) -> None:
    """Every coordinate within +-MAX_COORDINATE px, the walls spanning at most MAX_SPAN."""
    points = [left, right, gates.reshape(-1, 2)] + ([np.array([spawn[:2]])] if spawn else [])
    far = max(float(np.abs(p).max()) for p in points)
    if far > MAX_COORDINATE:
        raise TrackError(f"{source}: a coordinate is {far:,.0f} px from the origin; allowed: "
                         f"within {MAX_COORDINATE:,.0f} px")
    walls = np.concatenate([left, right])
    width, height = walls.max(axis=0) - walls.min(axis=0)
    if max(width, height) > MAX_SPAN:
        raise TrackError(f"{source}: the walls span {width:,.0f} x {height:,.0f} px; allowed: "
                         f"at most {MAX_SPAN:,.0f} px either way")


def _spawn(spawn: Sequence[float], source: str) -> tuple[float, float, float]:
    """``spawn`` as 3 finite floats ``(x, y, angle_deg)``."""
    try:
        values = tuple(float(v) for v in spawn)
    except (TypeError, ValueError):
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise TrackError(f"{source}: spawn must be 3 finite numbers x, y, angle_deg")
    return values  # type: ignore[return-value]
