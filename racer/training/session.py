"""Session: the generation / episode loop that every brain learns in, headless or in the
window. The desktop app calls ``tick()`` once per simulated tick; headless training
calls ``run(n)``. No learning logic lives anywhere else.

Each generation (EA) or episode (TD3) runs on a fresh track whose seed comes from the
run seed and the index, so a run is reproducible and a resumed run sees the same tracks.
Training seeds lie in [2**30, 2**31); evaluation uses seeds below 2**30, so ``racer eval``
tests on tracks that training never saw.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from racer.agents.base import Brain
from racer.errors import ActionError, RacerError
from racer.track import Track, generate_track
from racer.training.history import History
from racer.world import EPISODE_TICKS, World

TRAIN_SEED_BASE = 2**30
COLUMNS = ("index", "max", "mean", "alive", "wall_s", "car_steps", "track_seed")
"""History columns every run has; a brain may add its own after them."""
VALIDATION_COLUMN = "val_mean"
"""The column of a run that validates: the validation mean, empty on rows without one."""


def history_columns(brain: Brain, validates: bool) -> tuple[str, ...]:
    """The history columns of a run of ``brain``: COLUMNS, the brain's own, val_mean."""
    return COLUMNS + tuple(brain.extra_columns) + ((VALIDATION_COLUMN,) if validates else ())


def track_seed(run_seed: int, index: int, round_: int = 0) -> int:
    """The seed of the training track of generation or episode ``index``, round ``round_``."""
    mixed = int(np.random.SeedSequence([run_seed, index, round_]).generate_state(1)[0])
    return TRAIN_SEED_BASE + mixed % TRAIN_SEED_BASE


class Session:
    """Drives ``brain`` through generations or episodes, one tick at a time.

    track: a fixed track for every generation (a user's own file), else a fresh seeded one.
    start_index: the first generation's index (a resumed run starts past 0), and history
    the rows before it. validation: scores the model now and then (training/evaluate.py)
    into the row's val_mean.
    """

    def __init__(self, brain: Brain, seed: int = 0, *, track: Track | None = None,
                 max_ticks: int = EPISODE_TICKS, start_index: int = 0,
                 history: History | None = None, backend: str = "auto",
                 validation=None) -> None:
        self.brain = brain
        self.validation = validation
        self.seed = seed
        self.fixed_track = track
        self.index = start_index
        self.history = (History(history_columns(brain, validation is not None))
                        if history is None else history)
        self._next_track: Track | None = self.track_for(start_index)
        self.world = World(self._next_track, brain.n_cars, brain.params, max_ticks=max_ticks,
                           backend=backend)
        self._obs: np.ndarray | None = None
        self.last_actions: np.ndarray | None = None
        """The actions (N, 2) of the latest tick, for the window's debug view."""
        self.round = 0
        """Round of the current generation: a brain may race several tracks per generation."""
        self._rounds: list[dict] = []
        self.races: list[dict] = []
        """Every race (round) finished: its track's seed (None for a file's without one),
        the best and the mean score of its cars (``racer play --headless --json``)."""

    def track_for(self, index: int, round_: int = 0) -> Track:
        return self.fixed_track or generate_track(track_seed(self.seed, index, round_))

    def restart(self, track: Track | None = None) -> None:
        """Start the current generation's round over, on ``track`` when given (the window's
        "new track" key); the cars' progress in this round is dropped."""
        self._next_track = track
        self._obs = None

    @property
    def begun(self) -> bool:
        """Whether the current round has begun (its world reset on its track)."""
        return self._obs is not None

    def begin(self) -> None:
        """Begin the current round now, if it has not begun (the window, after restart(),
        so that it shows the new track at once)."""
        if self._obs is None:
            self._begin()

    def tick(self) -> dict | None:
        """One tick of the current generation (starting it, or its next round, when
        needed). Returns the history row when this tick ended the generation, else None."""
        if self._obs is None:
            self._begin()
        obs = self._obs
        actions = self.brain.act(obs)
        live = self.world.n_alive
        try:
            result = self.world.step(actions)
        except ActionError as error:
            if not _diverged(actions):
                raise
            raise RacerError(
                f"training diverged at generation or episode {self.index}, tick "
                f"{self.world.tick}: the brain's actions are not finite ({error}); lower its "
                "learning rates (td3.actor_lr, td3.critic_lr) or its mutation_rate") from None
        self.last_actions = actions
        self.brain.observe(obs, actions, result)
        self._car_steps += live
        self._obs = result.obs
        return self._end() if result.done else None

    def run(self, n: int, on_row: Callable[[dict], None] | None = None,
            should_stop: Callable[[], bool] = lambda: False) -> list[dict]:
        """Run n whole generations (or fewer, when should_stop() turns true between two)."""
        rows = []
        while len(rows) < n and not should_stop():
            row = None
            while row is None:
                row = self.tick()
            rows.append(row)
            if on_row is not None:
                on_row(row)
        return rows

    def _begin(self) -> None:
        track = self._next_track or self.track_for(self.index, self.round)
        self._next_track = None
        # The same track again (a fixed one): keep the world's wall grid.
        self._obs = self.world.reset(None if track is self.world.track else track)
        self.brain.start(self.world)
        self._started = time.perf_counter()
        self._car_steps = 0

    def _end(self) -> dict | None:
        world = self.world
        extra = self.brain.finish(world)  # its time counts: breeding, TD3's updates
        self._rounds.append({
            "score": world.score.copy(),
            "alive": int(world.alive.sum()),
            "wall_s": time.perf_counter() - self._started,
            "car_steps": self._car_steps,
            "track_seed": -1 if self.fixed_track else world.track.seed,
        })
        self.races.append({"track_seed": world.track.seed, "max": int(world.score.max()),
                           "mean": round(float(world.score.mean()), 3)})
        self._obs = None
        if extra is None:  # the brain races another track before this generation ends
            self.round += 1
            return None
        rounds, self._rounds, self.round = self._rounds, [], 0
        # A car's score over several rounds is its mean score per round.
        score = np.mean([r["score"] for r in rounds], axis=0)
        row = {
            "index": self.index,
            "max": float(score.max()) if len(rounds) > 1 else int(score.max()),
            "mean": float(score.mean()),
            "alive": rounds[-1]["alive"],
            "wall_s": sum(r["wall_s"] for r in rounds),
            "car_steps": sum(r["car_steps"] for r in rounds),
            "track_seed": rounds[0]["track_seed"],
        }
        row.update(extra)
        if self.validation is not None:
            row[VALIDATION_COLUMN] = self.validation.score(self.index, self.brain)
        self.history.append(row)
        self.index += 1
        return row


def _diverged(actions) -> bool:
    """Whether a brain's (numeric) actions hold NaN or infinity: its learning diverged."""
    try:
        return not np.isfinite(np.asarray(actions, dtype=np.float64)).all()
    except (TypeError, ValueError):
        return False
