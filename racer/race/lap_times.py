"""Lap times and standings of a race, as a viewer expects them.

A lap closes when ``racer.car.score.laps(score, K)`` rises: at scores K + 1, 2K + 1, ... (the
spawn's own checkpoint counts first, on tick 1). A lap's time is the ticks since the car's
previous lap closed (the first lap: since tick 0, the start) divided by TICKS_PER_SECOND,
in seconds. Arrays over cars, (N,); no per-car Python loops on the per-tick path.
"""

from __future__ import annotations

import numpy as np

from racer.car.score import laps, rank
from racer.world import TICKS_PER_SECOND


class LapTimes:
    """Lap times of every car of a world, race after race.

    Call ``start(world)`` when a race (a round, on a world just reset) begins and
    ``update(world)`` after every tick. Arrays over cars (N,): ``laps`` int64 laps
    completed, ``last_lap`` and ``best_lap`` float64 s (NaN: no lap yet). ``race_best``:
    (seconds, car) of the best lap of this race, or None; ``run_best``: the best lap in
    seconds of every race since construction, or None.
    """

    def __init__(self) -> None:
        self.laps = np.zeros(0, dtype=np.int64)
        self.last_lap = np.zeros(0)
        self.best_lap = np.zeros(0)
        self.race_best: tuple[float, int] | None = None
        self.run_best: float | None = None
        self._closed_at = np.zeros(0, dtype=np.int64)  # (N,) tick of each car's last close

    def start(self, world) -> None:
        """A race begins: every car at 0 laps and no times; ``run_best`` is kept."""
        n = world.n_cars
        self.laps = np.zeros(n, dtype=np.int64)
        self.last_lap = np.full(n, np.nan)
        self.best_lap = np.full(n, np.nan)
        self.race_best = None
        self._closed_at = np.full(n, int(world.tick), dtype=np.int64)

    def update(self, world) -> None:
        """Record the laps closed since the last call (call it after every tick). Should
        calls be skipped so that a car closed several laps at once, each gets their mean."""
        if len(self.laps) != world.n_cars:  # never started, or another world
            self.start(world)
        done = laps(world.score, len(world.checkpoints))
        closed = np.flatnonzero(done > self.laps)
        if closed.size == 0:
            return
        count = done[closed] - self.laps[closed]
        seconds = (world.tick - self._closed_at[closed]) / TICKS_PER_SECOND / count
        self.laps[closed] = done[closed]
        self._closed_at[closed] = world.tick
        self.last_lap[closed] = seconds
        self.best_lap[closed] = np.fmin(self.best_lap[closed], seconds)
        fastest = int(np.argmin(seconds))
        best = float(seconds[fastest])
        if self.race_best is None or best < self.race_best[0]:
            self.race_best = (best, int(closed[fastest]))
        if self.run_best is None or best < self.run_best:
            self.run_best = best


def standings(world, lap_times: LapTimes | None = None, top: int | None = None,
              also: int | None = None) -> list[dict]:
    """The race order, best first (``racer.car.score.rank``: checkpoints, then closest to the
    next): one dict a car, {"rank": 1.., "car": index, "checkpoints": score, "lap": laps
    completed, "gap": checkpoints behind the first row (0 for it), "crashed": bool,
    "best_lap": seconds or None}. ``top``: only the first ``top`` rows; ``also``: a car
    (the selected one) whose row is added after them when it is not among them."""
    order = rank(world.score, world.next_checkpoint_distance)
    keep = order if top is None else order[:top]
    if also is not None and also not in keep:
        keep = np.append(keep, also)
    where = np.empty(len(order), dtype=np.int64)
    where[order] = np.arange(1, len(order) + 1)  # car -> rank
    score = np.asarray(world.score)
    lap = laps(score, len(world.checkpoints))
    best = lap_times.best_lap if lap_times is not None and len(lap_times.best_lap) == len(
        score) else np.full(len(score), np.nan)
    lead = int(score[order[0]])
    return [{"rank": int(where[i]), "car": int(i), "checkpoints": int(score[i]),
             "lap": int(lap[i]), "gap": lead - int(score[i]), "crashed": not world.alive[i],
             "best_lap": None if np.isnan(best[i]) else float(best[i])}
            for i in keep.tolist()]
