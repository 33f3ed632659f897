"""The run directory: everything a training run leaves behind, written as it goes.

    config.toml    every setting the run used
    history.csv    one row per generation or episode, flushed at once
    history.png    the reward history (redrawn every few generations and at the end)
    model.npz      the latest model (EA: the best network of the last generation)
    state.npz      what --resume needs to continue exactly (EA: the whole population)

After each generation the row goes to history.csv first, then the model and the state,
each atomically. A run killed at any moment resumes from its last saved state; rows past
it are dropped and run again, and since every random draw derives from the run seed and
the index, they come out the same.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from racer.config import Config, load_config, write_config
from racer.errors import RacerError
from racer.files import atomic_write, read_npz
from racer.training.history import History, HistoryWriter, plot_history

CONFIG, HISTORY, FIGURE, STATE = "config.toml", "history.csv", "history.png", "state.npz"


def default_run_dir(agent: str, seed: int) -> Path:
    return Path("runs") / f"{agent}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


class RunDir:
    """An open run directory that records rows, models and state."""

    def __init__(self, path: Path, config: Config, writer: HistoryWriter) -> None:
        self.path = path
        self.config = config
        self._writer = writer

    @classmethod
    def create(cls, path: str | os.PathLike[str], config: Config, columns: tuple[str, ...],
               force: bool = False) -> RunDir:
        """A new run directory; an existing run there is kept unless force."""
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise RacerError(f"{path}: exists and is not a directory")
        if (path / HISTORY).exists() and not force:
            raise RacerError(f"{path}: holds a run already; --resume it, pick another --out, "
                             "or --force to overwrite it")
        path.mkdir(parents=True, exist_ok=True)
        for name in (STATE, FIGURE):
            (path / name).unlink(missing_ok=True)
        write_config(config, path / CONFIG)
        writer = HistoryWriter(path / HISTORY, columns, overwrite=True)
        return cls(path, config, writer)

    @classmethod
    def resume(cls, path: str | os.PathLike[str]) -> tuple[RunDir, History, dict]:
        """Reopen a run: (run dir, the history up to the saved state, the saved state)."""
        path = Path(path)
        if not path.is_dir():
            raise RacerError(f"{path}: no such run directory")
        for name in (CONFIG, HISTORY, STATE):
            if not (path / name).is_file():
                raise RacerError(f"{path}: not a run directory that can resume (no {name})")
        config = load_config(path / CONFIG)
        state = load_state(path / STATE)
        done = int(state["index"])
        history = History.read_csv(path / HISTORY)
        if len(history) < done:
            raise RacerError(f"{path / HISTORY}: {len(history)} rows, but the saved state "
                             f"is after {done}")
        if len(history) > done:
            history.truncate(done)
            HistoryWriter.rewrite(path / HISTORY, history)
        writer = HistoryWriter(path / HISTORY, history.columns, append=True)
        return cls(path, config, writer), history, state

    def record(self, row: dict, brain, state: dict[str, np.ndarray]) -> None:
        """One finished generation: its row, then the model and the state."""
        self._writer.write(row)
        brain.save(self.path / brain_model_name(brain))
        self.save_state(state)

    def save_state(self, state: dict[str, np.ndarray]) -> None:
        save_state(self.path / STATE, state)

    def plot(self, history: History) -> Path:
        figure = self.path / FIGURE
        plot_history(history, figure, title=f"{self.config.run.agent} - {self.path.name}",
                     x_label="generation" if self.config.run.agent == "ea" else "episode")
        return figure

    def close(self) -> None:
        self._writer.close()


def brain_model_name(brain) -> str:
    """Networks of the EA are numpy arrays (model.npz); TD3 and DDPG are torch (model.pt)."""
    return "model.npz" if brain.name in ("ea", "network") else "model.pt"


def save_state(path: Path, state: dict[str, np.ndarray]) -> None:
    atomic_write(path, lambda temp: np.savez(temp, **state), suffix=".npz")


def load_state(path: Path) -> dict[str, np.ndarray]:
    state = read_npz(path, "a saved state")
    if "index" not in state:
        raise RacerError(f"{path}: the saved state has no 'index'")
    return state
