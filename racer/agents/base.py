"""The brain protocol: what the training Session calls, for every kind of driver.

A brain drives ``n_cars`` cars at once: ``act`` maps their observations ``(N, 6)`` float32
to actions ``(N, 2)`` (steer in [-1, 1], throttle in [0, 1]) in one call. The Session
calls the hooks in this order, for each generation (EA) or episode (TD3)::

    start(world)                          a new track; the world is reset
    act(obs) -> actions; observe(...)     once per tick, until the world is done
    finish(world) -> extra history values the brain learns here (EA: breeds), or
                     None to race one more round, on another track, first

``save(path)`` writes the model a user can load again (``racer eval``, ``racer play
--load``) as ``model_file`` in a run directory; ``state()`` and ``load_state()`` are what
``racer train --resume`` needs. Car dynamics travel with the brain (``params``), so a car
drives with the dynamics it learned on. Brains are listed in ``agents/registry.py``.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from racer.car.params import CarParams


class Brain:
    """Base class: no-op hooks; subclasses set ``n_cars`` and ``params`` and define act."""

    n_cars: int = 1
    params: CarParams = CarParams()
    extra_columns: tuple[str, ...] = ()
    """History columns this brain adds through finish(), after the Session's own."""
    model_file: str | None = None
    """The file save() writes in a run directory (model.npz, model.pt); None: no model."""
    best_column: str = "max"
    """The history column whose highest value the progress bar and the HUD call "best"."""
    rounds: int = 1
    """Rounds (tracks) a generation or episode races before finish() returns its values."""

    def start(self, world) -> None:
        """A generation or episode begins on ``world`` (already reset on its track)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions (N, 2) for observations (N, 6)."""
        raise NotImplementedError

    def observe(self, obs: np.ndarray, actions: np.ndarray, result) -> None:
        """After each tick: the observations before it, the actions, the StepResult."""

    def finish(self, world) -> dict[str, float] | None:
        """A round is over: returns values for ``extra_columns`` when the generation or
        episode is over too, or None to race another round (a fresh track) first."""
        return {}

    def finishing(self, world) -> Iterator[None]:
        """finish() in pieces the window can spread over frames: a generator that yields
        between pieces of work (TD3: the updates an episode still owes) and returns what
        finish() returns. The same work in the same order, so the same run."""
        return self.finish(world)
        yield  # a generator, though this one has no pieces

    def finish_later(self, world) -> tuple[dict[str, float] | None, Iterator[None] | None]:
        """finish() with its work left to be done later: the values finish() returns, now,
        and the work (TD3: the updates the episode still owes) as an iterator to run out
        whenever there is time, while the next episode already drives (the window's
        schedule; Session.defer_learning), or None for none. The values are those the work
        leaves behind."""
        return self.finish(world), None

    def driver(self) -> Brain | None:
        """A brain that drives one car with the current model and does not learn (what
        validation scores), or None while there is no model yet."""
        return None

    def status(self) -> list[str]:
        """Lines about the brain itself for the window's HUD (TD3: its replay memory)."""
        return []

    @property
    def can_save(self) -> bool:
        """Whether save() has a model to write now."""
        return self.model_file is not None

    def save(self, path: str | Path) -> None:
        raise NotImplementedError(f"{type(self).__name__} has no model to save")

    def state(self) -> dict[str, np.ndarray]:
        """What a resumed run needs besides the model file: at least ``index``, the
        generation or episode about to run."""
        raise NotImplementedError(f"{type(self).__name__} does not train, so it cannot resume")

    def load_state(self, state: dict[str, np.ndarray], model: Path | None) -> None:
        """Continue from ``state()``'s arrays and the model file a run directory holds
        (``model``, which may not exist yet); ValueError when they do not fit."""
        raise NotImplementedError(f"{type(self).__name__} does not train, so it cannot resume")


def finished(work: Iterator[None]):
    """Run a finishing() generator to its end; its return value."""
    while True:
        try:
            next(work)
        except StopIteration as done:
            return done.value
