"""The brain protocol: what the training Session calls, for every kind of driver.

A brain drives ``n_cars`` cars at once: ``act`` maps their observations ``(N, 6)`` float32
to actions ``(N, 2)`` (steer in [-1, 1], throttle in [0, 1]) in one call. The Session
calls the hooks in this order, for each generation (EA) or episode (TD3)::

    start(world)                          a new track; the world is reset
    act(obs) -> actions; observe(...)     once per tick, until the world is done
    finish(world) -> extra history values the brain learns here (EA: breeds), or
                     None to race one more round, on another track, first

``save(path)`` writes the model a user can load again (``racer eval``, ``racer play
--load``). Car dynamics travel with the brain (``params``), so a car drives with the
dynamics it learned on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racer.car.params import CarParams


class Brain:
    """Base class: no-op hooks; subclasses set ``n_cars`` and ``params`` and define act."""

    name: str = "brain"
    n_cars: int = 1
    params: CarParams = CarParams()
    extra_columns: tuple[str, ...] = ()
    """History columns this brain adds through finish(), after the Session's own."""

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

    def save(self, path: str | Path) -> None:
        raise NotImplementedError(f"{self.name} has no model to save")
