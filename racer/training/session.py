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
from collections import deque
from collections.abc import Callable

import numpy as np

from racer.agents.base import Brain
from racer.car.params import CarParams
from racer.errors import ActionError, RacerError
from racer.track import Track, generate_track
from racer.training.history import History
from racer.world import EPISODE_TICKS, World

TRAIN_SEED_BASE = 2**30
FINISH_SLICE = 0.004
"""Seconds of a brain's finishing work (TD3's owed updates) one tick() call does at most
(a Session that does not defer its learning)."""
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

    parallel_rounds: a brain that races several rounds (tracks) a generation and can race
    them at once (``brain.parallel_rounds``, the EA) races them in one World over all its
    tracks, ``rounds * n_cars`` cars, and finishes them one by one, in order, on each
    round's cars (``World.track_view``): the same rows and models as rounds one after
    another, in fewer ticks. Headless training turns it on; the window, which shows one
    track at a time (``world``, ``round``), leaves it off.

    defer_learning: the window's schedule. Headless (off), a round that ends does the
    brain's work on it (TD3's owed updates) before the next begins: the reproducible order
    ``racer train`` keeps. On, the round's row is written at once (``Brain.finish_later``:
    its values count the work as done), the next round begins on the next tick with the
    current model, and the work waits for ``learn(seconds)``, which the window calls with
    each frame's spare time: the car never stops for it. The same updates, interleaved with
    the next episode's own.
    """

    def __init__(self, brain: Brain, seed: int = 0, *, track: Track | None = None,
                 max_ticks: int = EPISODE_TICKS, start_index: int = 0,
                 history: History | None = None, backend: str = "auto",
                 validation=None, parallel_rounds: bool = False) -> None:
        self.brain = brain
        self.validation = validation
        self.seed = seed
        self.fixed_track = track
        self.index = start_index
        self.history = (History(history_columns(brain, validation is not None))
                        if history is None else history)
        self.parallel = (parallel_rounds and brain.rounds > 1
                         and getattr(brain, "parallel_rounds", False))
        """Whether the rounds of a generation race at once."""
        self._next_track: Track | None = self.track_for(start_index)
        self._tracks: list[Track] | None = None  # the tracks of the generation racing
        if self.parallel:
            self._tracks = self._round_tracks()
            n, params = brain.n_cars * brain.rounds, _repeated(brain.params, brain.rounds)
            self.world = World(self._tracks, n, params, max_ticks=max_ticks, backend=backend)
        else:
            self.world = World(self._next_track, brain.n_cars, brain.params,
                               max_ticks=max_ticks, backend=backend)
        self._obs: np.ndarray | None = None
        self.last_actions: np.ndarray | None = None
        """The actions (N, 2) of the latest tick, for the window's debug view."""
        self.round = 0
        """Round of the current generation: a brain may race several tracks per generation."""
        self._rounds: list[dict] = []
        self._finishing = None  # the brain's finishing() of a round that ended, in pieces
        self.defer_learning = False
        """Whether a round's finishing work waits for learn() (the window; see above)."""
        self._owed: deque = deque()  # defer_learning: ended rounds' work, oldest first
        self._wall_s = 0.0  # the generation's, over its rounds finished
        self._car_steps = 0
        self._round_steps = 0  # the round's (a restarted round's are dropped)
        self.races: list[dict] = []
        """Every race (round) finished: its track's seed (None for a file's without one),
        the best and the mean score of its cars (``racer play --headless --json``)."""

    def track_for(self, index: int, round_: int = 0) -> Track:
        return self.fixed_track or generate_track(track_seed(self.seed, index, round_))

    def restart(self, track: Track | None = None) -> None:
        """Start the current generation's round over, on ``track`` when given (the window's
        "new track" key); the cars' progress in this round is dropped. (Parallel rounds:
        every round over, the first on ``track``.)"""
        while self._finishing is not None:  # the round that ended ends first, whole
            self._finish_some()
        self._next_track = track
        self._tracks = None
        self._obs = None

    def _round_tracks(self) -> list[Track]:
        """The tracks of every round of the current generation (parallel rounds)."""
        first = self._next_track or self.track_for(self.index, 0)
        return [first] + [self.track_for(self.index, r) for r in range(1, self.brain.rounds)]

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
        if self._finishing is not None:
            return self._finish_some()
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
        self._round_steps += live
        self._obs = result.obs
        if not result.done:
            return None
        if self.parallel:
            return self._end(self._finish_rounds())
        if self.defer_learning:
            extra, work = self.brain.finish_later(self.world)
            if work is not None:
                self._owed.append(work)
            return self._end(self._record_round(self.world, extra))
        self._finishing = self.brain.finishing(self.world)
        return self._finish_some()

    @property
    def owed(self) -> int:
        """defer_learning: the rounds whose finishing work learn() has not yet done."""
        return len(self._owed)

    def learn(self, seconds: float) -> bool:
        """defer_learning: do the owed finishing work of ended rounds, oldest first, for
        about ``seconds`` (at least one piece when any is owed). Whether any is left."""
        deadline = time.perf_counter() + seconds
        while self._owed:
            if next(self._owed[0], _DONE) is _DONE:
                self._owed.popleft()
            elif time.perf_counter() >= deadline:
                break
        return bool(self._owed)

    def settle(self) -> None:
        """Do every owed piece of finishing work now (for a caller that needs the updates
        done, whatever the wait)."""
        while self._owed:
            self.learn(60.0)

    @property
    def finishing(self) -> bool:
        """Whether the round has ended and the brain is still at its work on it (TD3's owed
        updates): tick() then does FINISH_SLICE seconds of it a call, so a window keeps its
        frame rate; the same work in the same order as all at once."""
        return self._finishing is not None

    def _finish_some(self) -> dict | None:
        deadline = time.perf_counter() + FINISH_SLICE
        while True:
            try:
                next(self._finishing)
            except StopIteration as done:
                self._finishing = None
                return self._end(self._record_round(self.world, done.value))
            if time.perf_counter() >= deadline:
                return None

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
        if self.parallel:
            tracks = self._tracks or self._round_tracks()
            self._next_track = self._tracks = None
            self._obs = self.world.reset(tracks)  # a track it already holds keeps its grid
        else:
            track = self._next_track or self.track_for(self.index, self.round)
            self._next_track = None
            # The same track again (a fixed one): keep the world's wall grid.
            self._obs = self.world.reset(None if track is self.world.track else track)
        self.brain.start(self.world)
        self._started = time.perf_counter()
        self._round_steps = 0

    def _finish_round(self, world) -> dict | None:
        """The brain's finish() of one round raced on ``world`` (the World or, for parallel
        rounds, one round's view of it), and the round's record."""
        return self._record_round(world, self.brain.finish(world))  # its time counts

    def _record_round(self, world, extra: dict | None) -> dict | None:
        self._rounds.append({
            "score": world.score.copy(),
            "alive": int(world.alive.sum()),
            "track_seed": -1 if self.fixed_track else world.track.seed,
        })
        self.races.append({"track_seed": world.track.seed, "max": int(world.score.max()),
                           "mean": round(float(world.score.mean()), 3)})
        return extra

    def _finish_rounds(self) -> dict | None:
        """Parallel rounds: finish() each round on its cars, in order, as one after another."""
        extra = None
        for r in range(self.brain.rounds):
            extra = self._finish_round(self.world.track_view(r))
        return extra

    def _end(self, extra: dict | None) -> dict | None:
        """A round has ended (all of them, for parallel rounds) and the brain has finished it
        (``extra``): the history row when the generation is over too, else None."""
        self._wall_s += time.perf_counter() - self._started
        self._car_steps += self._round_steps
        self._obs = None
        if extra is None:  # the brain races another track before this generation ends
            self.round += 1
            return None
        rounds, self._rounds, self.round = self._rounds, [], 0
        wall_s, car_steps, self._wall_s, self._car_steps = self._wall_s, self._car_steps, 0.0, 0
        # A car's score over several rounds is its mean score per round.
        score = np.mean([r["score"] for r in rounds], axis=0)
        row = {
            "index": self.index,
            "max": float(score.max()) if len(rounds) > 1 else int(score.max()),
            "mean": float(score.mean()),
            "alive": rounds[-1]["alive"],
            "wall_s": wall_s,
            "car_steps": car_steps,
            "track_seed": rounds[0]["track_seed"],
        }
        row.update(extra)
        if self.validation is not None:
            row[VALIDATION_COLUMN] = self.validation.score(self.index, self.brain)
        self.history.append(row)
        self.index += 1
        return row


_DONE = object()
"""next()'s default: the owed work ran out."""


def _repeated(params, k: int):
    """A brain's car params for k rounds of its cars at once: one CarParams, or its list k
    times over."""
    return params if params is None or isinstance(params, CarParams) else list(params) * k


def _diverged(actions) -> bool:
    """Whether a brain's (numeric) actions hold NaN or infinity: its learning diverged."""
    try:
        return not np.isfinite(np.asarray(actions, dtype=np.float64)).all()
    except (TypeError, ValueError):
        return False
