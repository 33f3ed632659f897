"""Where the window saves a run: each run into a run directory of its own, named when it
first saves, never one that another run holds (two runs named in the same second get
``window-ea-<time>`` and ``window-ea-<time>-2``)."""

from __future__ import annotations

import time
from pathlib import Path

from racer.config import Config
from racer.training import Session
from racer.training.rundir import RunDir


def new_run_dir(runs: Path, brain: str) -> Path:
    """A new, empty directory in ``runs`` for a window run of ``brain``, made at once so
    that no later run takes its name: window-<brain>-<time>, -2, -3 ... if it is taken."""
    runs.mkdir(parents=True, exist_ok=True)
    name = f"window-{brain}-{time.strftime('%Y%m%d-%H%M%S')}"
    n = 1
    while True:
        path = runs / (name if n == 1 else f"{name}-{n}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            n += 1


def save_run(path: Path, config: Config, session: Session) -> Path | None:
    """Everything ``session`` has so far (config, history, model, state) into its own run
    directory ``path``; the model's path, or None while its brain has no model to write."""
    brain = session.brain
    if brain.model_file is None or not brain.can_save:
        return None
    return RunDir.snapshot(path, config, session.history, brain)
