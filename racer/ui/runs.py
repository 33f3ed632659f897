"""A run the window drives (``WindowRun``): a brain's Session with its config, its lap
clocks and, once it has saved, a run directory of its own; ``new_run`` builds one from
what the picker or the command line chose.

Saving is the run's own: ``WindowRun.save`` writes only into the directory that run named
for itself, made fresh when it first saves (two runs named in the same second get
``window-ea-<time>`` and ``window-ea-<time>-2``), so no run, kept or current, is ever
written into another's directory. No pyglet here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from racer.agents import registry
from racer.config import Config
from racer.race.lap_times import LapTimes
from racer.race.lineup import lineup
from racer.race.race import RaceRecord, limit_ticks, time_limit
from racer.training import Session
from racer.training.rundir import RunDir, newest_run
from racer.ui.options import AppOptions, RaceSetup

RACE_MODELS = 3
"""A race from the picker: the newest saved models it lines up, besides pursuit and you,
where its card chose none."""


@dataclass
class WindowRun:
    """One run of a brain in the window, from its start until the window closes (a run
    that learns is kept for the picker when left, to resume)."""

    kind: registry.BrainKind
    config: Config
    """The settings it was built from (the picker's changes applied): its config.toml."""
    session: Session
    runs: Path
    """The folder its run directory goes in (AppOptions.runs)."""
    lap_times: LapTimes = field(default_factory=LapTimes)
    model: Path | None = None
    """The saved model it drives (a brain that watches), shown on screen."""
    record: RaceRecord | None = None
    """A race of several drivers: who finished, when (None for other brains)."""
    run_dir: Path | None = None
    """Its own run directory, made when it first saves or plots; None before."""

    @property
    def learning(self) -> bool:
        """A run that learns and has begun: leaving it keeps it, to resume."""
        return self.kind.trains and bool(len(self.session.history) or self.session.world.tick)

    @property
    def can_save(self) -> bool:
        brain = self.session.brain
        return brain.model_file is not None and brain.can_save

    def directory(self) -> Path:
        """Its run directory, made on the first call (a new one, see new_run_dir)."""
        if self.run_dir is None:
            self.run_dir = new_run_dir(self.runs, self.kind.name)
        return self.run_dir

    def save(self) -> Path | None:
        """Everything its session has so far (config, history, model, state) into its own
        run directory; the model's path, or None while the brain has no model to write. The
        updates its ended episodes still owe (the window learns behind the drive) are done
        first, so the saved state resumes as the run it records."""
        if not self.can_save:
            return None
        self.session.settle()
        return RunDir.snapshot(self.directory(), self.config, self.session.history,
                               self.session.brain)

    def plot(self) -> Path:
        """Its history's figure, history.png in its run directory."""
        return RunDir(self.directory(), self.config).plot(self.session.history)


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


def new_run(options: AppOptions, brain: str, read_keys: Callable[[], tuple[float, float]],
            model: Path | None = None, overrides: dict[str, dict[str, object]] | None = None,
            saved: Sequence[Path] = ()) -> WindowRun:
    """A new run of the registry's ``brain`` built from the window's ``options``, with
    ``overrides`` (the picker's changed settings: {section: {key: value}}). ``read_keys``:
    the keyboard's (steer, throttle) for a car you drive; ``model``: the run directory to
    watch (None: --load, else the newest in options.runs); ``saved``: the saved runs
    that a race from the picker lines up (its card's choice, Menu.race_models). RacerError
    if it cannot be built (a setting Config.check refuses, no model to watch, a model that
    does not load; in a race from the picker, such a model is left out instead)."""
    kind = registry.kind(brain)
    config = options.config
    for section, values in (overrides or {}).items():
        config = config.with_overrides(section, **values)
    config = config.with_overrides("run", brain=kind.name)
    model = model or options.load or newest_run(options.runs)
    inputs = registry.Inputs(read_keys=read_keys, model=model, final=options.final)
    setup = None
    if kind.races:
        setup = options.race or RaceSetup(tuple(str(p) for p in saved),
                                          grace_s=config.race.grace_s)
        seconds = setup.time_limit_s if options.race else config.race.time_limit_s
        ticks = time_limit(setup.laps) if seconds is None else limit_ticks(
            seconds, "race.time_limit_s")  # racer race --time-limit, the card's time limit
        config = config.with_overrides("run", max_ticks=ticks)
    config.check()
    if setup is not None:  # from the picker, a saved run that does not load is left out
        inputs = replace(inputs, lineup=lineup(setup.models, setup.pursuit,
                                               read_keys if setup.human else None,
                                               skip_unreadable=options.race is None))
    shown = registry.model_path(model, options.final) if kind.watches and model else None
    built = kind.build(config, config.run.seed, inputs)
    session = Session(built, config.run.seed, track=options.track,
                      max_ticks=config.run.max_ticks)
    record = RaceRecord(built.names, setup.laps, setup.grace_s) if setup is not None else None
    return WindowRun(kind, config, session, options.runs,
                     lap_times=record.lap_times if record else LapTimes(), model=shown,
                     record=record)
