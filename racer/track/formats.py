"""Track files: our JSON format (read and write) and the original game's gate CSV (read).

Readers turn a file into the keyword arguments of :class:`~racer.track.track.Track` (arrays
px, y up; spawn angle degrees CCW from +x) or raise TrackError naming the file and the key
or row at fault; building and validating the track is left to :class:`Track`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from racer.errors import TrackError
from racer.files import JsonError, atomic_write_text, parse_json, read_text
from racer.track.validate import MAX_GATES, MAX_POINTS

if TYPE_CHECKING:
    from racer.track.track import Track

FORMAT = "racer-track"
VERSION = 1

_JSON_KEYS = ("format", "version", "name", "seed", "left", "right", "gates", "spawn", "cells")
_CSV_COLUMNS = "x_left,y_left,x_right,y_right"
MIN_CSV_GATES = 3
"""The fewest gates a gate CSV may hold: its walls join gate to gate, so 2 fold back."""
FILE_LIMIT = 64 * 2**20
"""The most bytes a track file may hold: a track of 10,000 points and gates takes 3 MB."""


def _read(src: str) -> str:
    return read_text(src, "a track file", TrackError, FILE_LIMIT)


# --------------------------------------------------------------------- JSON


def json_dict(track: Track) -> dict[str, Any]:
    """``track`` as the JSON object :func:`write_json` writes (lists of floats)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": track.name,
        "seed": track.seed,
        "left": track.left.tolist(),
        "right": track.right.tolist(),
        "gates": track.gates.tolist(),
        "spawn": list(track.spawn),
        "cells": [list(c) for c in track.cells],
    }


def write_json(track: Track, path: str | os.PathLike[str]) -> None:
    """Write ``track`` as JSON to ``path`` atomically; floats exactly (repr round-trips)."""
    path = Path(path)
    text = json.dumps(json_dict(track), allow_nan=False, separators=(",", ":"))
    try:
        atomic_write_text(path, text + "\n")
    except OSError as e:
        raise TrackError(f"{path}: cannot write: {e.strerror or e}") from None


def read_json(src: str) -> dict[str, Any]:
    """The Track keyword arguments (left, right, gates, spawn, name, seed, cells) held in
    the track JSON file ``src``, every key present and of its type."""
    data = _json_object(src, _read(src))
    for key in _JSON_KEYS:
        if key not in data:
            raise TrackError(f"{src}: key {key!r} missing")
    values = {key: check(src, data[key]) for key, check in _CHECKS.items()}
    del values["format"], values["version"]
    return values


def _json_object(src: str, text: str) -> dict[str, Any]:
    try:
        data = parse_json(text)  # an integer too large for a float included
    except JsonError as e:
        raise TrackError(f"{src}: not valid JSON: {e}") from None
    if not isinstance(data, dict):
        raise TrackError(f"{src}: expected a JSON object with keys {', '.join(_JSON_KEYS)}")
    return data


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _format(src: str, value: object) -> object:
    if value != FORMAT:
        raise TrackError(f"{src}: key 'format' must be {FORMAT!r}, got {value!r}")
    return value


def _version(src: str, value: object) -> object:
    if value != VERSION or isinstance(value, bool):
        raise TrackError(f"{src}: key 'version' must be {VERSION}, got {value!r}")
    return value


def _name(src: str, value: object) -> str:
    if not isinstance(value, str):
        raise TrackError(f"{src}: key 'name' must be a string, got {value!r}")
    return value


def _seed(src: str, value: object) -> int | None:
    if value is not None and not _is_int(value):
        raise TrackError(f"{src}: key 'seed' must be an integer or null, got {value!r}")
    return value  # type: ignore[return-value]


def _nested(v: object, dims: tuple[int, ...]) -> bool:
    """True when ``v`` is nested lists of numbers of the lengths ``dims``."""
    if not dims:
        return _is_number(v)
    return isinstance(v, list) and len(v) == dims[0] and all(_nested(x, dims[1:]) for x in v)


def _number_array(key: str, inner: tuple[int, ...]) -> Callable[[str, object], np.ndarray]:
    """The checker of key ``key``: a list of n ``inner``-shaped number lists, as a float64
    array of shape ``(n, *inner)``, n at most MAX_POINTS (walls) or MAX_GATES (gates)."""
    shape = "[x, y]" if inner == (2,) else "[[x_left, y_left], [x_right, y_right]]"
    limit = MAX_POINTS if inner == (2,) else MAX_GATES

    def check(src: str, value: object) -> np.ndarray:
        if isinstance(value, list) and len(value) > limit:
            raise TrackError(f"{src}: key {key!r} holds {len(value):,} entries; allowed: at "
                             f"most {limit:,}")
        if not isinstance(value, list) or not all(_nested(v, inner) for v in value):
            raise TrackError(f"{src}: key {key!r} must be a list of {shape} numbers")
        return np.asarray(value, dtype=np.float64).reshape((len(value), *inner))

    return check


def _spawn(src: str, value: object) -> list[float]:
    if not (isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))):
        raise TrackError(f"{src}: key 'spawn' must be 3 numbers [x, y, angle_deg]")
    return [float(v) for v in value]


def _cells(src: str, value: object) -> list[tuple[int, int]]:
    if not isinstance(value, list) or not all(
        isinstance(c, list) and len(c) == 2 and all(map(_is_int, c)) for c in value
    ):
        raise TrackError(f"{src}: key 'cells' must be a list of [col, row] integer pairs")
    return [(c[0], c[1]) for c in value]


_CHECKS: dict[str, Callable[[str, Any], Any]] = {
    "format": _format,
    "version": _version,
    "name": _name,
    "seed": _seed,
    "left": _number_array("left", (2,)),
    "right": _number_array("right", (2,)),
    "gates": _number_array("gates", (2, 2)),
    "spawn": _spawn,
    "cells": _cells,
}
"""One checker per key, in the order the keys are checked: (file name, value) -> value."""


# ---------------------------------------------------------------------- CSV


def read_gates_csv(src: str) -> dict[str, Any]:
    """The Track keyword arguments (left, right, gates, name) of the gate CSV file ``src``:
    one gate a row, ``x_left,y_left,x_right,y_right`` px, in driving order. Blank lines and
    one leading non-numeric header row are skipped; a last row repeating the first one is
    dropped. The walls are the gates' left and right points, joined gate to gate and the
    last back to the first, however far apart (as the original game joins them); the name
    is the file's stem. At least MIN_CSV_GATES and at most MAX_GATES rows; a gate that
    repeats an earlier one is an error naming both rows.
    """
    lines = [(n, line) for n, line in enumerate(_read(src).splitlines(), start=1)
             if line.strip()]
    if len(lines) > MAX_GATES + 2:  # a header and a closing row besides
        raise TrackError(f"{src}: {len(lines):,} rows; allowed: at most {MAX_GATES:,} gates")
    parsed = ((n, _csv_row(src, n, line, header_allowed=i == 0))
              for i, (n, line) in enumerate(lines))
    rows = [(n, row) for n, row in parsed if row is not None]  # None: the header row
    if len(rows) > 2 and rows[-1][1] == rows[0][1]:
        rows.pop()  # the loop closed by repeating the first gate
    if not rows:
        raise TrackError(f"{src}: no gate rows {_CSV_COLUMNS}")
    if len(rows) < MIN_CSV_GATES:
        raise TrackError(
            f"{src}: {len(rows)} gate{'s' if len(rows) > 1 else ''}; allowed: at least "
            f"{MIN_CSV_GATES}, the corners of the smallest loop the walls can make"
        )
    _check_distinct(src, rows)
    g = np.asarray([row for _, row in rows], dtype=np.float64).reshape(-1, 2, 2)
    return {"left": g[:, 0], "right": g[:, 1], "gates": g, "name": Path(src).stem}


def _check_distinct(src: str, rows: list[tuple[int, list[float]]]) -> None:
    """TrackError naming the first two rows (line numbers) that hold the same gate."""
    seen: dict[tuple[float, ...], int] = {}
    for lineno, row in rows:
        first = seen.setdefault(tuple(row), lineno)
        if first != lineno:
            raise TrackError(
                f"{src}: rows {first} and {lineno} are the same gate "
                f"({', '.join(f'{v:g}' for v in row)}); allowed: each gate once (only a last "
                "row may repeat the first, closing the loop)"
            )


def _csv_row(src: str, lineno: int, line: str, header_allowed: bool = False
             ) -> list[float] | None:
    """Row ``lineno``'s 4 finite numbers; None for a header row where one is allowed."""
    values: list[float] = []
    for field in (f.strip() for f in line.split(",")):
        try:
            values.append(float(field))
        except ValueError:
            if header_allowed:
                return None
            raise TrackError(f"{src}: row {lineno}: {field!r} is not a number") from None
    if len(values) != 4:
        raise TrackError(
            f"{src}: row {lineno}: expected 4 numbers {_CSV_COLUMNS}, got {len(values)}"
        )
    if not all(math.isfinite(v) for v in values):
        raise TrackError(f"{src}: row {lineno}: values must be finite, got {line.strip()}")
    return values
