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


# ------------------------------------------------------- checked reads of a saved state

MAX_COUNT = 2**53
"""The most a count of a saved state may be (generation, episode, transitions, updates):
past it (2**53 transitions are 285 years at a million a second) it is damage, not a run's."""


class Missing:
    """A key a saved state lacks (``state.get(key, MISSING)``), named as missing."""

    def __repr__(self) -> str:
        return "missing"


MISSING = Missing()


def shown(value) -> str:
    """A saved value as a message shows it: a number or a word itself, an array by its shape
    and type."""
    if isinstance(value, Missing):
        return "missing"
    if hasattr(value, "detach"):  # a torch tensor: as its numpy twin where it has one
        value = np.asarray(value.detach().cpu()) if _has_numpy(value) else value
    if isinstance(value, np.ndarray):
        if value.shape == () and value.dtype.kind in "biufU":
            return repr(value.item())[:40]
        return f"an array of shape {value.shape}, {value.dtype}"
    return repr(value)[:40]


def _has_numpy(tensor) -> bool:
    try:
        tensor.detach().cpu().numpy()
    except (TypeError, RuntimeError):
        return False
    return True


def saved_count(value, name: str, high: int = MAX_COUNT, low: int = 0) -> int:
    """A count or an index of a saved state, as an int: a whole number (a Python int or a
    0-d integer array, never a bool, a float or an array of several) in [low, high);
    ValueError naming it and what is allowed otherwise."""
    allowed = (f"a whole number in [{low}, 2**53)" if high == MAX_COUNT
               else f"a whole number from {low:,} to {high - 1:,}")
    number = value
    if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iu":
        number = value.item()
    if type(number) is not int or not low <= number < high:
        raise ValueError(f"{name} = {shown(value)}; allowed: {allowed}")
    return number


def saved_number(value, name: str, low: float = -np.inf, high: float = np.inf,
                 below: bool = False) -> float:
    """A floating-point number of a saved state as a float: a Python float or a 0-d float
    array, finite, in [low, high] ([low, high) with ``below``)."""
    number = value
    if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind == "f":
        number = value.item()
    inside = (type(number) is float and np.isfinite(number) and low <= number
              and (number < high if below else number <= high))
    if not inside:
        allowed = (f">= {low:g}" if high == np.inf
                   else f"in [{low:g}, {high:g}" + (")" if below else "]"))
        raise ValueError(f"{name} = {shown(value)}; allowed: a finite number {allowed}")
    return float(number)


def saved_floats(value, name: str, shape: tuple[int, ...], dtype=np.float32,
                 low: float = -np.inf, high: float = np.inf) -> np.ndarray:
    """An array of a saved state as ``dtype``: floating-point numbers (a numpy array or a
    torch tensor) of ``shape``, every one finite as ``dtype`` and in [low, high];
    ValueError naming it and what is wrong otherwise."""
    if hasattr(value, "detach") and _has_numpy(value):
        value = np.asarray(value.detach().cpu())
    if not isinstance(value, np.ndarray) or value.dtype.kind != "f":
        raise ValueError(f"{name} = {shown(value)}; allowed: an array of floating-point "
                         f"numbers of shape {shape}")
    if value.shape != tuple(shape):
        raise ValueError(f"{name} has shape {value.shape}; allowed: shape {tuple(shape)}")
    with np.errstate(over="ignore", invalid="ignore"):
        array = value.astype(dtype)
    if not np.isfinite(array).all():
        raise ValueError(f"{name} holds NaN or infinity (or numbers past {np.dtype(dtype)}'s "
                         "range); allowed: finite numbers")
    if array.size and (array.min() < low or array.max() > high):
        raise ValueError(f"{name} holds {array.min():g} to {array.max():g}; allowed: numbers "
                         f"in [{low:g}, {high:g}]")
    return array


def saved_bytes(value, name: str) -> bytes:
    """The bytes a saved state keeps as a 1-d uint8 array (torch.save's, a JSON text)."""
    if (not isinstance(value, np.ndarray) or value.dtype != np.uint8 or value.ndim != 1):
        raise ValueError(f"{name} = {shown(value)}; allowed: bytes (a 1-d uint8 array)")
    return value.tobytes()


def saved_text(value, name: str) -> str:
    """A text of a saved state: a str or a 0-d str array."""
    if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind == "U":
        value = value.item()
    if not isinstance(value, str):
        raise ValueError(f"{name} = {shown(value)}; allowed: a text")
    return value


def restore_random_state(rng: np.random.Generator, saved, name: str) -> None:
    """Set ``rng`` to a saved state of its bit generator: a JSON text (a str, or bytes as
    a 1-d uint8 array) of the state dict numpy gives, its keys and types the same as the
    generator's own and its whole numbers not negative; ValueError naming it otherwise."""
    import json

    kind = type(rng.bit_generator).__name__
    wrong = ValueError(f"{name}: not a random state of numpy's {kind} (damaged)")
    try:
        text = (saved if isinstance(saved, str)
                else saved_bytes(saved, name).decode("utf-8"))
        state = json.loads(text)
    except (ValueError, UnicodeDecodeError, RecursionError):
        raise wrong from None
    if not _like(state, rng.bit_generator.state):
        raise wrong
    try:
        rng.bit_generator.state = state
    except (ValueError, TypeError, KeyError, OverflowError):
        raise wrong from None


def _like(value, template) -> bool:
    """Whether value has template's structure: the same keys, ints (not negative) where it
    has ints, the same texts where it has texts."""
    if isinstance(template, dict):
        return (isinstance(value, dict) and value.keys() == template.keys()
                and all(_like(value[k], template[k]) for k in template))
    if isinstance(template, bool) or isinstance(template, str):
        return value == template and type(value) is type(template)
    if isinstance(template, int):
        return type(value) is int and value >= 0
    return False
