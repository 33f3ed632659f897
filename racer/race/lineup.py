"""Several drivers on one track, one car each, as one Brain: saved models of every kind,
the pursuit driver and you (``racer race``, the window's Race mode). Each car keeps the
dynamics its driver learned with (World takes a CarParams per car). Cars do not collide:
they pass through one another, as in training."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racer.agents.base import Brain
from racer.errors import RacerError


@dataclass(frozen=True)
class Entrant:
    name: str
    """What the leaderboard and the results call it: the model's file or run name."""
    brain: Brain
    """A brain that drives one car."""


class Lineup(Brain):
    """Entrant i drives car i. A driver that reads the world rather than its sensors (the
    pursuit driver) answers for every car of the world; its own row is taken."""

    def __init__(self, entrants: list[Entrant]) -> None:
        if not entrants:
            raise ValueError("a race needs at least one entrant")
        self.entrants = list(entrants)
        self.names = [e.name for e in self.entrants]
        self.n_cars = len(self.entrants)
        self.params = [e.brain.params for e in self.entrants]
        self.skipped: list[str] = []
        """The saved models left out because they did not load ("name: why")."""

    @property
    def keyboard_car(self) -> int | None:
        """The car you drive (the arrow keys), if you race."""
        from racer.agents.human import HumanBrain

        return next((i for i, e in enumerate(self.entrants)
                     if isinstance(e.brain, HumanBrain)), None)

    def start(self, world) -> None:
        for entrant in self.entrants:
            entrant.brain.start(world)

    def act(self, obs: np.ndarray) -> np.ndarray:
        actions = np.empty((self.n_cars, 2), dtype=np.float64)
        for i, entrant in enumerate(self.entrants):
            answer = np.asarray(entrant.brain.act(obs[i:i + 1]), dtype=np.float64)
            actions[i] = answer[i] if len(answer) == self.n_cars > 1 else answer[0]
        return actions


def unique_names(names: list[str]) -> list[str]:
    """The names, a number added where one repeats: best, best (2), ..."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} ({seen[name]})")
    return out


def model_name(path: str | Path) -> str:
    """A saved model's short name on the leaderboard: for a run directory (or a model file
    in one), its brain, generations or episodes done and seed, as "EA g50 s3" or
    "TD3 e300 s1" (read from its config.toml and history.csv); for another file, its
    name without the suffix."""
    from racer.agents import registry
    from racer.config import load_config

    path = Path(path)
    run = path if path.is_dir() else path.parent
    try:
        config = load_config(run / "config.toml")
        kind = registry.of_config(config)
        with open(run / "history.csv", encoding="utf-8") as file:
            rows = max(0, sum(1 for line in file if line.strip()) - 1)  # after the header
    except (RacerError, OSError, ValueError):
        return path.name if path.is_dir() else path.stem
    return f"{kind.name.upper()} {(kind.unit or 'row')[0]}{rows} s{config.run.seed}"


def entrants(models: list[tuple[str, Brain]], pursuit: bool = False,
             read_keys=None) -> list[Entrant]:
    """The line-up: the loaded models (name, brain driving one car), then the pursuit
    driver, then you (``read_keys``: the window's arrow keys); names made unique."""
    from racer.agents.human import HumanBrain
    from racer.agents.pursuit import PursuitBrain

    found = list(models)
    if pursuit:
        found.append(("pursuit", PursuitBrain(1)))
    if read_keys is not None:
        found.append(("you", HumanBrain(read_keys)))
    if not found:
        raise RacerError("a race needs at least one driver: MODEL paths, --pursuit or --human")
    names = unique_names([name for name, _ in found])
    return [Entrant(name, brain) for name, (_, brain) in zip(names, found, strict=True)]


def lineup(models, pursuit: bool = False, read_keys=None, skip_unreadable: bool = False
           ) -> Lineup:
    """A race's Lineup: the saved models (each loaded as racer eval does), the pursuit
    driver, you (``read_keys``: the window's arrow keys). A model that does not load raises
    its RacerError; with ``skip_unreadable`` it is left out instead, and said in the
    Lineup's ``skipped`` ("name: why", one a model)."""
    from racer.agents.registry import load_brain

    loaded, skipped = [], []
    for model in models:
        try:
            loaded.append((model_name(model), load_brain(model)))
        except RacerError as error:
            if not skip_unreadable:
                raise
            skipped.append(f"{Path(model).name}: {error}")
    built = Lineup(entrants(loaded, pursuit, read_keys))
    built.skipped = skipped
    return built
