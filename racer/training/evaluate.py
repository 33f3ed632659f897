"""`racer eval`: one car, 30 s, on each of N tracks that training never saw; and validation,
the same scoring on a fixed set of other tracks while a run trains. The tracks race
CHUNK at a time, one car on each, in one World; each chunk's tracks are built when it is
its turn, so 10,000 tracks cost no more memory than 64."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator

import numpy as np

from racer.agents.base import Brain
from racer.agents.network import NetworkBrain
from racer.agents.pursuit import PursuitBrain
from racer.car.score import laps as world_laps
from racer.track import Track, generate_track
from racer.training.session import TRAIN_SEED_BASE
from racer.world import EPISODE_TICKS, World

MAX_EVAL_TRACKS = 10_000
"""The most tracks one evaluation drives (racer eval --tracks, a sweep's eval_tracks;
default 30). A track takes 3 ms to build and, a car that lasts its 30 s, up to 0.6 s to
drive (the pursuit driver, its planning included, on a busy core): 10,000 take 1.5 hours."""
CHUNK = 64
"""Tracks that race at once, in one World: a car drives on its track as it would alone,
so the scores are the same in chunks of any size (tests/test_parallel.py)."""
VALIDATION_SEED_BASE = 2**29
"""Validation tracks have seeds 2**29, 2**29 + 1, ...: above racer eval's 0..29 (and any
--seed a user is likely to give it) and below the training seeds (2**30 and up)."""


def evaluation_tracks(n: int, seed: int = 0) -> list[Track]:
    """Tracks of seeds seed .. seed + n - 1, all below the training seeds."""
    return list(seeded_tracks(n, seed))


def seeded_tracks(n: int, seed: int = 0) -> Iterator[Track]:
    """The tracks of evaluation_tracks, each built when it is asked for; n and the seeds
    are checked at once (ValueError)."""
    if not 1 <= n <= MAX_EVAL_TRACKS:
        raise ValueError(f"{n:,} evaluation tracks; allowed: 1 to {MAX_EVAL_TRACKS:,}")
    if seed < 0 or seed + n > TRAIN_SEED_BASE:
        raise ValueError(f"evaluation seeds must lie in [0, {TRAIN_SEED_BASE})")
    return (generate_track(s) for s in range(seed, seed + n))


def evaluate(brain: Brain, tracks: Iterable[Track], max_ticks: int = EPISODE_TICKS) -> dict:
    """Drive ``brain`` (one car) on each track for max_ticks; the checkpoints it reached.
    The tracks race CHUNK at a time, in one World of one car per track (``tracks`` is read
    a chunk at a time: an iterator's tracks are built as they race): a car drives there as
    it would alone, so the scores are those of one track after another.

    Returns mean, median, min, max (checkpoints), lap_share (tracks with a full lap),
    crash_share, tracks, and the per-track scores."""
    scores: list[int] = []
    lapped: list[bool] = []
    crashed: list[bool] = []
    tracks = iter(tracks)
    while chunk := list(itertools.islice(tracks, CHUNK)):
        world = World(chunk, len(chunk), brain.params, max_ticks=max_ticks)
        act = _one_car_each(brain, len(chunk))
        brain.start(world)
        obs = world.observe()
        done = False
        while not done:
            obs, _, _, done = world.step(act(obs, world.alive))
        scores += world.score.tolist()
        lapped += (world_laps(world.score, world.checkpoint_count) >= 1).tolist()
        crashed += (~world.alive).tolist()
    if not scores:
        raise ValueError("no tracks to evaluate on")
    values = np.array(scores, dtype=float)
    return {
        "mean": float(values.mean()),
        "median": float(np.median(values)),
        "min": int(values.min()),
        "max": int(values.max()),
        "lap_share": float(np.mean(lapped)),
        "crash_share": float(np.mean(crashed)),
        "tracks": len(scores),
        "scores": scores,
    }


def _one_car_each(brain: Brain, n: int):
    """act(obs (n, 6), alive (n,)) -> actions (n, 2) of ``brain`` driving one car on each of
    n tracks, each row what the brain does for that car alone. A network is copied once per
    track and runs in one call (its forward is row by row); the pursuit driver reads the
    world, each car on its track's plan; any other brain (a TD3 actor's float32 matmul rounds
    a batch differently from one row) acts row by row, on the cars still racing."""
    if isinstance(brain, NetworkBrain) and len(brain.networks) == 1:
        fleet = NetworkBrain(brain.networks, brain.params, n_cars=n)
        return lambda obs, alive: fleet.act(obs)
    if isinstance(brain, PursuitBrain):
        return lambda obs, alive: brain.act(obs)

    def row_by_row(obs: np.ndarray, alive: np.ndarray) -> np.ndarray:
        actions = np.zeros((n, 2))
        for i in np.flatnonzero(alive).tolist():
            actions[i] = brain.act(obs[i:i + 1])[0]
        return actions

    return row_by_row


class Validation:
    """Scores a brain's current model (``Brain.driver()``) on ``n_tracks`` fixed validation
    tracks every ``every`` generations or episodes: the mean checkpoints, as racer eval."""

    def __init__(self, every: int, n_tracks: int, max_ticks: int = EPISODE_TICKS) -> None:
        self.every = every
        self.tracks = [generate_track(VALIDATION_SEED_BASE + i) for i in range(n_tracks)]
        self.max_ticks = max_ticks

    def score(self, index: int, brain: Brain) -> float | None:
        """The validation mean after generation or episode ``index``, when one is due and
        the brain has a model; else None."""
        if (index + 1) % self.every:
            return None
        driver = brain.driver()
        return None if driver is None else evaluate(driver, self.tracks, self.max_ticks)["mean"]
