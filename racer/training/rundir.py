"""The run directory: everything a training run leaves behind, written as it goes.

    config.toml    every setting the run used
    history.csv    one row per generation or episode, flushed at once
    history.png    the reward history (redrawn every few generations and at the end)
    model.npz      the latest model (EA: the best network of the last generation), or
    model.pt       TD3 / DDPG's: the brain's model_file
    best.npz       the model of the best validation score so far (history's val_mean), or
    best.pt        best.pt: what racer eval and racer play --load use unless --final
    state.npz      what --resume needs to continue exactly (EA: the whole population)
    track.json     with --track (run.track): the run's copy of it, which a resume races on
    .lock          while a run lives there: its pid and host (racer.training.lock)

After each generation the row goes to history.csv first, then the model and the state,
each atomically. A run killed at any moment resumes from its last saved state; rows past
it are dropped and run again, and since every random draw derives from the run seed and
the index, they come out the same.

A live run holds the directory's .lock (racer.training.lock): a second run there is
refused. A new run starts only in an empty directory, or with force in one that holds
nothing but a run's files, which are deleted first: two runs never mix. A start or a
resume deletes the temp files that a killed atomic write left behind.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racer.agents import registry
from racer.agents.base import Brain, saved_count, saved_text, shown
from racer.agents.registry import best_file
from racer.config import Config, load_config, write_config
from racer.errors import RacerError
from racer.files import atomic_write, read_npz, temp_of
from racer.training.history import History, HistoryWriter, plot_history
from racer.training.lock import LOCK, RunLock, alive, take
from racer.training.session import VALIDATION_COLUMN

CONFIG, HISTORY, FIGURE, STATE = "config.toml", "history.csv", "history.png", "state.npz"
BRAIN_KEY = "run_brain"
"""state.npz's record of the brain that wrote it (a resume refuses another)."""
TRACK = "track.json"
"""The run's copy of its own track (run.track), which a resume races on."""
RUN_FILE = re.compile(r"(model|best|history|state|memory)\.[^/]+|config\.toml|track\.json")
"""The names of the files a run writes (the registry's model files are a run's too)."""


def default_run_dir(brain: str, seed: int, runs: Path = Path("runs")) -> Path:
    return runs / f"{brain}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


class RunDir:
    """A run directory that records rows, models and state (``writer``: history.csv, open
    for appending; None for the window's snapshots, which rewrite it whole)."""

    def __init__(self, path: Path, config: Config, writer: HistoryWriter | None = None,
                 best: float | None = None, lock: RunLock | None = None) -> None:
        self.path = path
        self.config = config
        self._writer = writer
        self._lock = lock
        self._stale = False
        """Resumed with history.csv rows past the saved state (dropped by open_history)."""
        self.best = best
        """The best validation mean so far (the model kept as best.*), None before one."""

    @classmethod
    def create(cls, path: str | os.PathLike[str], config: Config, columns: tuple[str, ...],
               force: bool = False) -> RunDir:
        """A new run in directory path, locked: made when missing; an empty one, or with
        force one that holds only a run's files (deleted first). RacerError for a live run
        there, another run without force, or files of anything else."""
        path = _directory(path)
        if path.exists() and not path.is_dir():
            raise RacerError(f"{path}: exists and is not a directory")
        path.mkdir(parents=True, exist_ok=True)
        lock = take(path)
        try:
            _delete_dead_temps(path)
            _empty(path, force)
            write_config(config, path / CONFIG)
            writer = HistoryWriter(path / HISTORY, columns, overwrite=True)
        except BaseException:
            lock.release()
            raise
        return cls(path, config, writer, lock=lock)

    @classmethod
    def resume(cls, path: str | os.PathLike[str]) -> tuple[RunDir, History, dict]:
        """Reopen a run, locked: (run dir, the history up to the saved state, the state)."""
        path = _directory(path)
        if not path.is_dir():
            raise RacerError(f"{path}: no such run directory")
        lock = take(path)
        try:
            _delete_dead_temps(path)
            return cls._reopen(path, lock)
        except BaseException:
            lock.release()
            raise

    @classmethod
    def _reopen(cls, path: Path, lock: RunLock) -> tuple[RunDir, History, dict]:
        for name in (CONFIG, HISTORY, STATE):
            if not (path / name).is_file():
                raise RacerError(f"{path}: not a run directory that can resume (no {name})")
        config = load_config(path / CONFIG)
        kind = registry.trainer(config, str(path / CONFIG))
        state = load_state(path / STATE)
        saved = state.pop(BRAIN_KEY, kind.name)  # a state of before the key: unchecked
        try:
            saved = saved_text(saved, BRAIN_KEY)
            if saved not in registry.names(trains=True):
                raise ValueError(f"{BRAIN_KEY} = {shown(saved)}; allowed: "
                                 + ", ".join(registry.names(trains=True)))
        except ValueError as error:
            raise RacerError(f"{path / STATE}: {error}") from None
        if saved != kind.name:
            raise RacerError(f"{path / CONFIG}: run.brain = {kind.name!r}, but {STATE} is of "
                             f"{saved!r}; allowed: {saved!r}, the brain the run started with")
        done = int(state["index"])
        history = History.read_csv(path / HISTORY)
        if len(history) < done:
            raise RacerError(f"{path / HISTORY}: {len(history)} rows, but the saved state "
                             f"is after {done}")
        stale = len(history) > done
        history.truncate(done)
        scores = [r[VALIDATION_COLUMN] for r in history.rows
                  if r.get(VALIDATION_COLUMN) is not None]
        run_dir = cls(path, config, None, max(scores, default=None), lock)
        run_dir._stale = stale
        return run_dir, history, state

    def open_history(self, history: History, columns: tuple[str, ...]) -> None:
        """A resumed run's history.csv, opened for appending once its brain has loaded (so
        a run that cannot resume changes nothing): its header must be ``columns``; rows past
        the saved state are dropped first."""
        path = self.path / HISTORY
        if history.columns != columns:
            raise RacerError(f"{path}: line 1: header is {','.join(history.columns)!r}; "
                             f"allowed: {','.join(columns)!r}, this run's columns")
        if self._stale:
            HistoryWriter.rewrite(path, history)
        self._writer = HistoryWriter(path, history.columns, append=True)

    def record(self, row: dict, brain: Brain) -> None:
        """One finished generation or episode: its row, then the model and the state."""
        self._writer.write(row)
        self.save(brain, row.get(VALIDATION_COLUMN))

    def save(self, brain: Brain, score: float | None = None) -> Path | None:
        """The brain's model file (when it has one to write), copied to best.* when its
        validation ``score`` beats every earlier one, and, for a brain that trains, what
        resume needs. Returns the model's path."""
        model = None
        if brain.model_file is not None and brain.can_save:
            model = self.path / brain.model_file
            brain.save(model)
            if score is not None and (self.best is None or score > self.best):
                best = self.path / best_file(brain.model_file)
                atomic_write(best, lambda temp: shutil.copyfile(model, temp),
                             suffix=model.suffix)
                self.best = score
        if registry.of_config(self.config).trains:
            self.save_state(brain.state())
        return model

    def save_state(self, state: dict[str, np.ndarray]) -> None:
        brain = registry.of_config(self.config).name
        save_state(self.path / STATE, {**state, BRAIN_KEY: np.array(brain)})

    def plot(self, history: History) -> Path:
        figure = self.path / FIGURE
        kind = registry.of_config(self.config)
        plot_history(history, figure, title=f"{kind.name} - {self.path.name}", x_label=kind.unit)
        return figure

    @classmethod
    def snapshot(cls, path: Path, config: Config, history: History, brain: Brain) -> Path | None:
        """Everything a live session has so far (the window's S key): config, history,
        model and state, each written whole and atomically. Returns the model's path."""
        path.mkdir(parents=True, exist_ok=True)
        write_config(config, path / CONFIG)
        HistoryWriter.rewrite(path / HISTORY, history)
        return cls(path, config).save(brain)

    def close(self) -> None:
        """Close history.csv and release the lock (again: nothing)."""
        try:
            if self._writer is not None:
                self._writer.close()
        finally:
            if self._lock is not None:
                self._lock.release()


def _directory(path: str | os.PathLike[str]) -> Path:
    """path as a Path; "" (which Path would read as the current directory) is an error."""
    if os.fspath(path) == "":
        raise RacerError(f"'': {os.strerror(errno.ENOENT)} (an empty path names no directory)")
    return Path(path)


def _is_run_file(entry: Path) -> bool:
    """A file a run writes (or a temp file of one, or a lock), never a directory."""
    name = entry.name
    temp = temp_of(name)
    if temp is not None:
        name = temp[0]
    if entry.is_dir() and not entry.is_symlink():
        return False
    models = registry.model_files()
    return (name == LOCK or RUN_FILE.fullmatch(name) is not None
            or name in models or name in map(best_file, models))


def _empty(path: Path, force: bool) -> None:
    """Make sure the locked directory path holds no other run: with force, delete a run's
    files; RacerError for a run without force, or for files that no run writes."""
    entries = sorted((p for p in path.iterdir() if p.name != LOCK), key=lambda p: p.name)
    if not entries:
        return
    foreign = [p.name for p in entries if not _is_run_file(p)]
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise RacerError(f"{path}: not empty, and not a run's files ({shown}); pick another "
                         "--out (--force deletes only a run's files)")
    if not force:
        raise RacerError(f"{path}: holds a run already; --resume it, pick another --out, "
                         "or --force to delete it and start afresh")
    for entry in entries:
        entry.unlink(missing_ok=True)


def _delete_dead_temps(path: Path) -> None:
    """Delete the temp files of atomic writes whose process is gone (killed mid-write)."""
    for entry in path.iterdir():
        temp = temp_of(entry.name)
        if temp is not None and not alive(temp[1]) and entry.is_file():
            entry.unlink(missing_ok=True)


def newest_run(runs: Path) -> Path | None:
    """The run directory in ``runs`` whose model file is the newest, if any."""
    models = [p for name in registry.model_files() for p in runs.glob(f"*/{name}")
              if p.is_file()]
    return max(models, key=lambda p: p.stat().st_mtime).parent if models else None



@dataclass(frozen=True)
class RunInfo:
    """What the picker shows of a run directory that holds a model."""

    path: Path
    """The run directory."""
    brain: str
    """run.brain of its config.toml ("" where it has none that racer reads)."""
    unit: str
    """What its history rows are: generation, episode ("" for an unknown brain)."""
    rows: int
    """Rows in history.csv: the generations or episodes it has finished."""
    model: Path
    """The model file ``racer play --load`` would watch: the best by validation, else the
    latest (with ``final``: the latest)."""
    mtime: float
    """When its newest model file was written (seconds since the epoch)."""


def list_runs(runs: Path, final: bool = False) -> list[RunInfo]:
    """Every run directory directly in ``runs`` that holds a model file, the newest model
    first (as ``newest_run`` chooses); none when ``runs`` is missing. Reads only config.toml
    and counts history.csv's lines."""
    try:
        entries = [p for p in runs.iterdir() if p.is_dir()]
    except OSError:
        return []
    found = []
    for path in entries:
        names = registry.model_files()
        stamps = [(path / n).stat().st_mtime for n in names + [best_file(n) for n in names]
                  if (path / n).is_file()]
        if not stamps:
            continue
        try:
            model = registry.model_path(path, final)
        except RacerError:
            continue
        brain, unit = "", ""
        try:
            kind = registry.of_config(load_config(path / CONFIG))
            brain, unit = kind.name, kind.unit
        except RacerError:
            pass
        found.append(RunInfo(path, brain, unit, _rows(path / HISTORY), model, max(stamps)))
    return sorted(found, key=lambda r: (-r.mtime, r.path.name))


def _rows(history: Path) -> int:
    """history.csv's rows after its header (0 when there is none)."""
    try:
        lines = history.read_bytes().splitlines()
    except OSError:
        return 0
    return max(0, sum(1 for line in lines if line.strip()) - 1)


def save_state(path: Path, state: dict[str, np.ndarray]) -> None:
    atomic_write(path, lambda temp: np.savez(temp, **state), suffix=".npz")


def load_state(path: Path) -> dict[str, np.ndarray]:
    """state.npz's arrays, its ``index`` (the generation or episode about to run) checked;
    the brain's load_state checks the rest. RacerError naming the file and what is wrong."""
    state = read_npz(path, "a saved state")
    if "index" not in state:
        raise RacerError(f"{path}: the saved state has no 'index'")
    try:
        state["index"] = np.array(saved_count(state["index"], "index"), dtype=np.int64)
    except ValueError as error:
        raise RacerError(f"{path}: {error}") from None
    return state
