"""The brains: one table that the command line, the window's picker, ``racer eval`` and the
run directory all ask. A brain kind's entry says its name (the word on the command line and
in config.toml's ``run.brain``), its card in the picker, what one history row is (its unit),
which config table sets it, how to build it and resume it, and its model file and how to
load that file back as a driver.

Adding a brain: one module with a Brain subclass, one BrainKind entry in BRAINS (or, from
outside the package, ``register(BrainKind(...))``). Building is lazy: importing this module
imports neither torch nor any brain's module.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from racer.agents.base import Brain
from racer.agents.models import NETWORK_FILE, TORCH_FILE, ModelError
from racer.config import Config
from racer.errors import ConfigError, RacerError


@dataclass(frozen=True)
class Inputs:
    """What some brains take from outside the config: the keyboard (drive yourself) and a
    saved model (watch)."""

    read_keys: Callable[[], tuple[float, float]] | None = None
    """The window's arrow keys as (steer, throttle)."""
    model: str | os.PathLike[str] | None = None
    """A run directory or model file to drive with."""
    final: bool = False
    """A run directory's latest model rather than its best by validation."""
    lineup: Brain | None = None
    """A race's drivers, one car each (racer.race.lineup builds them: saved models, the
    pursuit driver, you)."""


@dataclass(frozen=True)
class BrainKind:
    name: str
    """The word on the command line (``--brain``) and in config.toml (``run.brain``)."""
    title: str
    """The picker's card title."""
    description: str
    """The picker's card text."""
    build: Callable[[Config, int, Inputs], Brain]
    """A new brain from the run's settings and seed."""
    trains: bool = False
    """A brain that learns: ``racer train`` runs it and a run directory resumes it."""
    unit: str = "race"
    """What one history row is: "generation", "episode", or "race" (a brain that does not
    learn). ``racer train`` counts generations with --generations, episodes with --episodes."""
    cars: tuple[str, str] | None = None
    """The config (table, key) that ``--cars`` sets, e.g. ("evolution", "population")."""
    model_file: str | None = None
    """The file its save() writes in a run directory: model.npz or model.pt."""
    load_model: Callable[[Path, int], Brain] | None = None
    """A driver (a Brain that does not learn) from a saved model file, for n cars."""
    reads: tuple[str, ...] = ()
    """File endings that load_model reads, besides model_file's."""
    keyboard: bool = False
    """It drives with the window's arrow keys (the key map leaves them to it)."""
    watches: bool = False
    """It drives with a saved model (``racer play --load PATH``)."""
    races: bool = False
    """A race of several drivers, one car each, over laps (``racer race``)."""

    @property
    def endings(self) -> tuple[str, ...]:
        """The file endings load_model reads."""
        return ((Path(self.model_file).suffix,) if self.model_file else ()) + self.reads

    @property
    def runs_key(self) -> str:
        """The run setting that says how many units to train: generations or episodes."""
        return "generations" if self.unit == "generation" else "episodes"


def _evolution(config: Config, seed: int, inputs: Inputs) -> Brain:
    from racer.agents.evolution import Evolution

    return Evolution(config.evolution, seed, config.car)


def _td3(ddpg: bool) -> Callable[[Config, int, Inputs], Brain]:
    def build(config: Config, seed: int, inputs: Inputs) -> Brain:
        import torch
        from threadpoolctl import threadpool_limits

        from racer.agents.td3 import TD3Brain

        # small networks: threads cost more than they bring (BLAS's: 10x on one core)
        torch.set_num_threads(1)
        threadpool_limits(1, user_api="blas")
        settings = config.td3.as_ddpg() if ddpg else config.td3
        return TD3Brain(settings, seed, config.car)

    return build


def _pursuit(config: Config, seed: int, inputs: Inputs) -> Brain:
    from racer.agents.pursuit import PursuitBrain

    return PursuitBrain(1, config.car)


def _human(config: Config, seed: int, inputs: Inputs) -> Brain:
    from racer.agents.human import HumanBrain

    if inputs.read_keys is None:
        raise RacerError("drive yourself needs the window's keyboard: racer play --brain human")
    return HumanBrain(inputs.read_keys, config.car)


def _saved(config: Config, seed: int, inputs: Inputs) -> Brain:
    if inputs.model is None:
        raise RacerError("no saved model to watch: train one first (racer train), or start "
                         "racer play --load PATH")
    return load_brain(inputs.model, final=inputs.final)


def _race(config: Config, seed: int, inputs: Inputs) -> Brain:
    if inputs.lineup is None:
        raise RacerError("a race needs its drivers: racer race MODEL... [--pursuit] [--human]")
    return inputs.lineup


def _network_driver(path: Path, n_cars: int) -> Brain:
    from racer.agents.models import load_network
    from racer.agents.network import NetworkBrain

    networks, params = load_network(path)
    return NetworkBrain(networks.subset(slice(0, 1)), params, n_cars)


def _actor_driver(path: Path, n_cars: int) -> Brain:
    from racer.agents.learner import numpy_actor
    from racer.agents.td3 import ActorBrain, load_actor

    actor, params = load_actor(path)
    return ActorBrain(numpy_actor(actor), params, n_cars)


BRAINS: list[BrainKind] = [
    BrainKind("ea", "Evolution (EA)", "40 networks learn to drive, generation after generation",
              _evolution, trains=True, unit="generation", cars=("evolution", "population"),
              model_file=NETWORK_FILE, load_model=_network_driver, reads=(".json",)),
    BrainKind("human", "Drive yourself", "arrow keys: Up to accelerate, Left / Right to steer",
              _human, keyboard=True),
    BrainKind("pursuit", "Pursuit", "the scripted reference driver", _pursuit),
    BrainKind("td3", "TD3", "one car learns by reinforcement, episode after episode",
              _td3(ddpg=False), trains=True, unit="episode", cars=("td3", "cars"),
              model_file=TORCH_FILE, load_model=_actor_driver),
    BrainKind("ddpg", "DDPG", "TD3's simpler parent: one critic, no smoothing, no delay",
              _td3(ddpg=True), trains=True, unit="episode", cars=("td3", "cars"),
              model_file=TORCH_FILE, load_model=_actor_driver),
    BrainKind("lineup", "Race what you trained",
              "your newest saved models, the pursuit driver and you, 3 laps",
              _race, keyboard=True, races=True),
    BrainKind("watch", "Watch a saved model",
              "a run from runs/ (pick it in the list), or play --load PATH", _saved,
              watches=True),
]
"""Every brain, in the picker's order; the first that trains is the default of racer train."""


def register(kind: BrainKind) -> None:
    """Add a brain kind (or replace the one of the same name)."""
    BRAINS[:] = [k for k in BRAINS if k.name != kind.name] + [kind]


def names(trains: bool | None = None) -> list[str]:
    """The brains' names (only those that train, or only those that do not)."""
    return [k.name for k in BRAINS if trains is None or k.trains == trains]


def kind(name: str, source: str = "--brain") -> BrainKind:
    """The brain kind called ``name``; ConfigError naming source and the allowed names."""
    for k in BRAINS:
        if k.name == name:
            return k
    raise ConfigError(f"{source} = {name!r}; allowed: {', '.join(names())}")


def trainer(config: Config, source: str) -> BrainKind:
    """The kind that ``config.run.brain`` names (none: the first that trains), which must
    train; ConfigError otherwise."""
    found = next((k for k in BRAINS if k.trains and config.run.brain in (k.name, "")), None)
    if found is None:
        raise ConfigError(f"{source}: run.brain = {config.run.brain!r}; allowed: "
                          + ", ".join(names(trains=True)))
    return found


def of_config(config: Config) -> BrainKind:
    """The kind that ``config.run.brain`` names (none: the first that trains)."""
    return kind(config.run.brain, "run.brain") if config.run.brain else trainer(config, "")


def build(config: Config, inputs: Inputs | None = None, name: str | None = None) -> Brain:
    """A new brain of kind ``name`` (default: the config's run.brain), seeded by run.seed."""
    found = kind(name) if name else trainer(config, "config")
    return found.build(config, config.run.seed, inputs or Inputs())


def watcher() -> BrainKind:
    """The kind that drives with a saved model."""
    return next(k for k in BRAINS if k.watches)


def resume(config: Config, state: dict, run_dir: Path) -> Brain:
    """The brain of a run directory, continuing from its saved state and model file."""
    found = trainer(config, str(run_dir / "config.toml"))
    brain = found.build(config, config.run.seed, Inputs())
    try:
        brain.load_state(state, run_dir / found.model_file if found.model_file else None)
    except ValueError as error:  # it names the array of state.npz and what is wrong
        raise RacerError(f"{run_dir / 'state.npz'}: {error}") from None
    return brain


def model_files() -> list[str]:
    """Every brain's model file name, once each, in the registry's order."""
    return list(dict.fromkeys(k.model_file for k in BRAINS if k.model_file))


def best_file(model_file: str) -> str:
    """Where a run keeps the best-by-validation copy of its model file: best.npz, best.pt."""
    return "best" + Path(model_file).suffix


def model_path(path: str | os.PathLike[str], final: bool = False) -> Path:
    """The model file a MODEL argument names: in a run directory the best by validation
    (best.*) when there is one and not ``final``, else its latest model (the file of the
    brain its config names, else the first model file of any brain found there); or the
    file itself."""
    path = Path(path)
    if path.is_dir():
        owner = _run_brain(path)
        files = [owner.model_file] if owner and owner.model_file else model_files()
        if not final:
            files = [best_file(f) for f in files] + files
        for name in files:
            if (path / name).is_file():
                return path / name
        raise ModelError(f"{path}: not a run directory with a model (no {' or '.join(files)})")
    if not path.exists():
        raise ModelError(f"{path}: no such file or run directory")
    return path


def load_brain(path: str | os.PathLike[str], n_cars: int = 1, final: bool = False) -> Brain:
    """A Brain that drives with a saved model (MODEL: a run directory, its best model unless
    ``final``, or a model file): the loader of the run's brain, or for a file of the first
    brain whose files end alike."""
    file = model_path(path, final)
    owner = _run_brain(Path(path)) if Path(path).is_dir() else None
    suffix = file.suffix.lower()
    for k in ([owner] if owner else BRAINS):
        if k.load_model is not None and suffix in k.endings:
            return k.load_model(file, n_cars)
    readable = sorted({e for k in BRAINS if k.load_model for e in k.endings})
    raise ModelError(f"{file}: not a model file racer reads; allowed: {', '.join(readable)}")


def _run_brain(run_dir: Path) -> BrainKind | None:
    """The brain kind a run directory's config.toml names, if it has one racer knows."""
    from racer.config import load_config

    if not (run_dir / "config.toml").is_file():
        return None
    try:
        return of_config(load_config(run_dir / "config.toml"))
    except RacerError:
        return None
