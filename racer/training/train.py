"""One training run, as ``racer train`` and every trial of a sweep make it: a run directory
created from a checked config (or reopened to resume), then the loop that records every
generation or episode into it as it ends."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from racer.agents import registry
from racer.config import Config
from racer.track import Track
from racer.training.evaluate import Validation
from racer.training.rundir import TRACK, RunDir
from racer.training.session import VALIDATION_COLUMN, Session, history_columns

PLOT_EVERY = 25
"""While a run goes on, history.png is redrawn after every PLOT_EVERY-th row that comes
PLOT_SECONDS or more after the last redraw."""
PLOT_SECONDS = 10.0
"""A redraw takes about 0.15 s: 5% of the time of 25 EA generations at 8 a second."""


@dataclass
class Run:
    """A run ready to go: its session, its directory, and how many units it runs in all."""

    session: Session
    run_dir: RunDir
    total: int
    unit: str
    """"generation" or "episode"."""


def settled(config: Config, source: str) -> Config:
    """The config with its brain named (the default one when run.brain is empty), checked."""
    kind = registry.trainer(config, source)
    return config.with_overrides("run", brain=kind.name).check(source)


def start(config: Config, out: str | os.PathLike[str], force: bool = False) -> Run:
    """A new run of ``config`` (settled) in directory ``out``. A bad track (run.track) fails
    before the directory is made; a good one is copied into it (run.track becomes the
    copy's name), so a resume races on the same track from any working directory."""
    track = Track.from_file(config.run.track) if config.run.track else None
    if track is not None:
        config = config.with_overrides("run", track=TRACK)
    brain = registry.build(config)
    run_dir = RunDir.create(out, config, history_columns(brain, config.run.validate_every > 0),
                            force=force)
    with _closed_on_error(run_dir):
        if track is not None:
            track.save(run_dir.path / TRACK)
        run_dir.save_state(brain.state())  # resumable from the very start
        return _ready(config, brain, run_dir, None, _track(config, run_dir.path), 0)


def resume(path: str | os.PathLike[str], generations: int | None = None,
           episodes: int | None = None) -> Run:
    """The run in ``path``, continuing from its saved state (to a new total when given).
    Everything loads before the first write: a run that cannot resume is left as it was."""
    run_dir, history, state = RunDir.resume(path)
    with _closed_on_error(run_dir):
        config = run_dir.config.with_overrides("run", generations=generations,
                                               episodes=episodes)
        run_dir.config = config
        brain = registry.resume(config, state, run_dir.path)
        track = _track(config, run_dir.path)
        validates = bool(config.run.validate_every) and VALIDATION_COLUMN in history.columns
        run_dir.open_history(history, history_columns(brain, validates))  # the first write
        return _ready(config, brain, run_dir, history, track, int(state["index"]))


def _track(config: Config, folder: Path) -> Track | None:
    """The run's track: its own copy (run.track = "track.json"), or, for a run of an older
    racer, the file run.track names."""
    if not config.run.track:
        return None
    return Track.from_file(folder / TRACK if config.run.track == TRACK else config.run.track)


@contextmanager
def _closed_on_error(run_dir: RunDir) -> Iterator[None]:
    """Close run_dir (releasing its lock) when the block fails."""
    try:
        yield
    except BaseException:
        run_dir.close()
        raise


def _ready(config: Config, brain, run_dir: RunDir, history, track: Track | None,
           start_index: int) -> Run:
    kind = registry.of_config(config)
    validates = config.run.validate_every and (history is None
                                               or VALIDATION_COLUMN in history.columns)
    validation = (Validation(config.run.validate_every, config.run.validation_tracks)
                  if validates else None)
    session = Session(brain, config.run.seed, track=track, max_ticks=config.run.max_ticks,
                      start_index=start_index, history=history,
                      validation=validation, parallel_rounds=True)
    return Run(session, run_dir, getattr(config.run, kind.runs_key), kind.unit)


def go(run: Run, on_row: Callable[[dict], None] | None = None,
       should_stop: Callable[[], bool] = lambda: False) -> Path:
    """Run to the total (or until should_stop() between two units), recording each row,
    its model and state; history.png is redrawn now and then and at the end, and then the
    directory's lock is released, however the run ends."""
    session, run_dir = run.session, run.run_dir
    plotted = time.perf_counter()

    def record(row: dict) -> None:
        nonlocal plotted
        run_dir.record(row, session.brain)
        if (row["index"] % PLOT_EVERY == PLOT_EVERY - 1
                and time.perf_counter() - plotted >= PLOT_SECONDS):
            run_dir.plot(session.history)
            plotted = time.perf_counter()
        if on_row is not None:
            on_row(row)

    failed = True
    try:
        session.run(max(0, run.total - session.index), on_row=record, should_stop=should_stop)
        failed = False
    finally:
        try:
            if len(session.history):
                _plot(run_dir, session, quiet=failed)
        finally:
            run_dir.close()  # the lock goes last
    return run_dir.path


def _plot(run_dir: RunDir, session: Session, quiet: bool) -> None:
    """Redraw history.png; quiet: a run that failed (a full disk, say) keeps its own error
    rather than the figure's."""
    try:
        run_dir.plot(session.history)
    except OSError:
        if not quiet:
            raise
