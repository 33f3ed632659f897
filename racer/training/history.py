"""Training history: one row per generation (EA) or episode (TD3), its CSV file and its figure.

A row's columns start with ``index, max, mean`` (the best car's and the cars' mean score, in
checkpoints reached); the rest depend on the algorithm, e.g. ``wall_s`` (seconds the row took)
or ``val_mean`` (the validation score, on the rows that have one: elsewhere the cell is empty,
None in a row).
``history.csv`` is written one flushed line per row, so a killed run loses at most its last row.
"""

from __future__ import annotations

import gc
import numbers
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from racer.errors import RacerError
from racer.files import atomic_write, atomic_write_text, naming, read_text

LEADING = ("index", "max", "mean")
WINDOW = 10  # points in the moving averages of plot_history, as in the paper's figures
_INT = re.compile(r"[+-]?[0-9]+")


def _number(key: str, value: object) -> int | float | None:
    """``value`` as a plain int (integral types) or finite float (other reals), or None (an
    empty cell)."""
    if value is None:
        return None
    if isinstance(value, numbers.Integral | np.bool_):
        return int(value)
    if isinstance(value, numbers.Real) and np.isfinite(value):
        return float(value)
    raise TypeError(f"history row: {key!r} must be a number, got {value!r}")


def _parse(text: str) -> int | float | None:
    """A CSV field as an int where it is written as one, None where empty, else as a finite
    float (ValueError if none of these)."""
    if not text:
        return None
    if _INT.fullmatch(text):
        return int(text)
    if "_" in text:  # float() would accept "1_0"; the writer never writes it
        raise ValueError(text)
    value = float(text)
    if not np.isfinite(value):  # the writer never writes NaN or infinity
        raise ValueError(text)
    return value


def _line(values: Sequence[int | float | None]) -> str:
    """One CSV line; floats as repr() so that they read back exactly, None as nothing."""
    return ",".join("" if v is None else str(v) if isinstance(v, int) else repr(float(v))
                    for v in values) + "\n"


class History:
    """Rows of numbers under fixed columns that start with ``index, max, mean``."""

    def __init__(self, columns: Sequence[str]) -> None:
        cols = tuple(columns)
        if cols[:3] != LEADING:
            raise ValueError(f"history columns must start with index,max,mean, got {cols}")
        bad = [c for c in cols if not c or "," in c or c != c.strip()]
        if bad or len(set(cols)) != len(cols):
            raise ValueError(f"history columns must be distinct plain names, got {cols}")
        self.columns: tuple[str, ...] = cols
        self._rows: list[dict[str, int | float]] = []

    def _check(self, row: Mapping[str, object]) -> dict[str, int | float]:
        """``row`` as plain numbers in column order; ValueError names a missing or extra key."""
        missing = [c for c in self.columns if c not in row]
        extra = [k for k in row if k not in self.columns]
        if missing or extra:
            raise ValueError(f"history row: missing keys {missing}, extra keys {extra}")
        return {c: _number(c, row[c]) for c in self.columns}

    def append(self, row: Mapping[str, float | int]) -> None:
        """Add one row; its keys must be exactly the columns."""
        self._rows.append(self._check(row))

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def rows(self) -> list[dict[str, int | float]]:
        """A copy of the rows, oldest first."""
        return [dict(r) for r in self._rows]

    def tail(self, n: int) -> list[dict[str, int | float]]:
        """Copies of the newest ``n`` rows, oldest first (cheap on a long history)."""
        return [dict(r) for r in self._rows[-n:]] if n > 0 else []

    @property
    def last(self) -> dict[str, int | float] | None:
        """A copy of the newest row, or None when there is none."""
        return dict(self._rows[-1]) if self._rows else None

    def column(self, name: str) -> np.ndarray:
        """One column over all rows, shape (len(self),) float64; NaN for empty cells."""
        if name not in self.columns:
            raise KeyError(f"history has no column {name!r}; it has {', '.join(self.columns)}")
        return np.array([np.nan if r[name] is None else r[name] for r in self._rows],
                        dtype=np.float64)

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` rows (on resume: those up to the last saved model)."""
        if n < 0:
            raise ValueError(f"truncate: n must be >= 0, got {n}")
        del self._rows[n:]

    @classmethod
    def read_csv(cls, path: str | os.PathLike[str]) -> History:
        """Read a history.csv. A last line without its newline (a write cut short by a killed
        run) is ignored, and so are blank lines; anything else malformed raises RacerError."""
        text = read_text(path, "a history file")
        lines = text.split("\n")
        if lines[-1] and len(lines) > 1:
            lines[-1] = ""  # a partial row: the run was killed while writing it
        header = lines[0].rstrip("\r").split(",")
        try:
            history = cls(header)
        except ValueError:
            raise RacerError(
                f"{path}: line 1: header must start with index,max,mean and name each column "
                f"once, got {lines[0].rstrip()!r}"
            ) from None
        names = ",".join(history.columns)
        for number, line in enumerate(lines[1:], start=2):
            line = line.rstrip("\r")
            if not line.strip():
                continue
            texts = line.split(",")
            if len(texts) != len(history.columns):
                raise RacerError(
                    f"{path}: line {number}: expected {len(history.columns)} values ({names}), "
                    f"got {len(texts)}"
                )
            row: dict[str, int | float] = {}
            for name, t in zip(history.columns, texts, strict=True):
                t = t.strip()
                try:
                    row[name] = _parse(t)
                except ValueError:
                    raise RacerError(
                        f"{path}: line {number}: {name}: {t!r} is not a number"
                    ) from None
            history._rows.append(row)
        return history


class HistoryWriter:
    """Writes history.csv one row at a time, each line flushed to disk when written."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        columns: Sequence[str],
        append: bool = False,
        overwrite: bool = False,
    ) -> None:
        """Create ``path`` with a header (an existing file only with ``overwrite``), or with
        ``append`` continue an existing file whose header must equal ``columns``."""
        self.path = Path(path)
        self._history = History(columns)  # validates the columns and the rows
        self.columns = self._history.columns
        header = ",".join(self.columns)
        if append:
            try:
                data = self.path.read_bytes()
            except FileNotFoundError:
                raise RacerError(f"{path}: no such file, so there is nothing to resume") from None
            found = data.split(b"\n", 1)[0].rstrip(b"\r").decode("utf-8", "replace")
            if found != header:
                raise RacerError(f"{path}: line 1: header is {found!r}, expected {header!r}")
            end = data.rfind(b"\n") + 1 or len(data)  # drop a partial last row, as read_csv does
            self._file: IO[bytes] = open(self.path, "r+b")
            self._file.truncate(end)
            self._file.seek(end)
            if not data[:end].endswith(b"\n"):
                self._file.write(b"\n")
        else:
            try:
                self._file = open(self.path, "wb" if overwrite else "xb")
            except FileExistsError:
                raise RacerError(f"{path}: already exists; use --force to overwrite it") from None
            except FileNotFoundError:
                raise RacerError(f"{path}: its directory does not exist") from None
            self._file.write((header + "\n").encode())
        self._sync()

    def _sync(self) -> None:
        with naming(self.path):
            self._file.flush()
            os.fsync(self._file.fileno())

    def write(self, row: Mapping[str, float | int]) -> None:
        """Append one row (keys exactly the columns) and flush it to disk; an OSError (a
        full disk) names the file."""
        values = self._history._check(row)
        with naming(self.path):
            self._file.write(_line(list(values.values())).encode())
        self._sync()

    def close(self) -> None:
        """Close the file; further writes fail."""
        with naming(self.path):
            self._file.close()

    def __enter__(self) -> HistoryWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @staticmethod
    def rewrite(path: str | os.PathLike[str], history: History) -> None:
        """Replace ``path`` atomically by ``history`` (on resume: drop rows past the model)."""
        text = ",".join(history.columns) + "\n"
        text += "".join(_line(list(r.values())) for r in history._rows)
        atomic_write_text(path, text, sync=True)


def moving_average(values: Sequence[float] | np.ndarray, window: int = 10) -> np.ndarray:
    """Trailing mean over the last ``window`` points, shape (n,) float64; the first
    ``window - 1`` points average what exists so far, so there is no NaN."""
    if window < 1:
        raise ValueError(f"moving_average: window must be >= 1, got {window}")
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"moving_average: values must be 1-D, got shape {x.shape}")
    if x.size == 0:
        return x.copy()
    scale = float(np.max(np.abs(x)))  # work in [-1, 1] so that no sum overflows
    scale = scale if np.isfinite(scale) and scale > 0 else 1.0
    y = x / scale
    w = min(window, x.size)
    out = np.empty_like(y)
    out[: w - 1] = np.cumsum(y[: w - 1]) / np.arange(1, w)
    out[w - 1 :] = sliding_window_view(y, w).mean(axis=1)
    return np.clip(out * scale, x.min(), x.max())  # a mean never leaves its data's range


def plot_history(
    history: History, path: str | os.PathLike[str], title: str = "", x_label: str | None = None
) -> None:
    """Write a 900 x 600 px PNG: max and mean per row (thin) with their 10-point moving
    averages (thick) and the validation means where there are some; below it, when there is
    a ``wall_s`` column, cumulative wall time."""
    _draw(history, path, title, x_label)
    # A figure is a web of reference cycles (figure, canvas, axes, artists) that holds its
    # 2 MB Agg buffer and font renderings in C memory: refcounting never frees it, and
    # Python's oldest generation is collected rarely. Without this, the heap grew by 1.5 MB
    # a redraw: +25 MB over EA generations 100 to 400 of the default preset, 18% of the
    # peak RSS (docs/memory_check.py). A collection costs about 0.15 s with torch loaded,
    # once a redraw (at most every 10 s, training/train.py's PLOT_SECONDS).
    gc.collect()


def _draw(history: History, path: str | os.PathLike[str], title: str,
          x_label: str | None) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    x = history.column("index") + 1  # generation 1 is row 0, as the window counts
    wall = "wall_s" in history.columns
    fig = Figure(figsize=(9, 6), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    if wall:
        ax, ax_wall = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    else:
        ax, ax_wall = fig.subplots(), None
    marker = "o" if len(history) == 1 else None  # a lone point has no line to draw
    for name, color in (("max", "tab:blue"), ("mean", "tab:orange")):
        y = history.column(name)
        ax.plot(x, y, color=color, lw=0.8, alpha=0.45, marker=marker, label=name)
        ax.plot(x, moving_average(y, WINDOW), color=color, lw=2.2, label=f"{name}, {WINDOW}-pt avg")
    if "val_mean" in history.columns:
        scored = np.isfinite(history.column("val_mean"))
        if scored.any():
            ax.plot(x[scored], history.column("val_mean")[scored], color="tab:green", lw=1.4,
                    marker="o", ms=3, label="validation mean")
    ax.set_ylabel("checkpoints")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=4, frameon=False)
    ax.grid(alpha=0.3)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 2.5, 5, 10]))
    if len(history) == 1:
        ax.set_xlim(x[0] - 1, x[0] + 1)
    if title:
        fig.suptitle(title)
    bottom = ax
    if ax_wall is not None:
        minutes = np.cumsum(history.column("wall_s")) / 60.0
        ax_wall.plot(x, minutes, color="tab:gray", lw=1.5, marker=marker)
        ax_wall.set_ylabel("wall time (min)")
        ax_wall.grid(alpha=0.3)
        bottom = ax_wall
    bottom.set_xlabel(x_label or "generation")
    atomic_write(path, lambda temp: fig.savefig(temp, format="png"), suffix=".png")
