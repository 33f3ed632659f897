"""A race of what you trained: saved models of every kind, the pursuit driver and you, one
car each on one track, over a number of laps (``racer race``; the window's Race mode).

A car finishes when it completes the laps; the race ends when every car has finished or
crashed, or at its time limit (``TIME_PER_LAP`` s a lap). Positions: finished cars by
finishing time, then the others by checkpoints (ties: closer to the next checkpoint).
:class:`RaceRecord` keeps that score for any world (the window's Session's too);
:class:`HeadlessRace` drives a line-up through one race headless.
"""

from __future__ import annotations

import math

import numpy as np

from racer.car.score import laps, rank
from racer.errors import RacerError
from racer.race.lap_times import LapTimes
from racer.race.lineup import Lineup
from racer.track import Track
from racer.world import TICKS_PER_SECOND, World

TIME_PER_LAP = 45.0
"""Seconds a lap the race allows (the pursuit driver laps a track in 10 to 15 s)."""


def time_limit(n_laps: int) -> int:
    """Ticks a race of ``n_laps`` laps may last."""
    return int(math.ceil(n_laps * TIME_PER_LAP * TICKS_PER_SECOND))


class RaceRecord:
    """Who has finished a race of ``n_laps`` laps, when, and the lap times, tick by tick."""

    def __init__(self, names: list[str], n_laps: int) -> None:
        if n_laps < 1:
            raise RacerError(f"--laps {n_laps}: must be 1 or more")
        self.names, self.n_laps = list(names), n_laps
        self.lap_times = LapTimes()
        self.finished_at = np.zeros(0, dtype=np.int64)
        self.final_score = np.zeros(0, dtype=np.int64)

    def start(self, world: World) -> None:
        self.lap_times.start(world)
        self.finished_at = np.full(world.n_cars, -1, dtype=np.int64)
        """The tick each car completed its laps, -1 while it has not."""
        self.final_score = np.zeros(world.n_cars, dtype=np.int64)
        """Each finished car's checkpoints when it finished (it drives on; they count not)."""

    def update(self, world: World) -> None:
        """After each tick."""
        self.lap_times.update(world)
        done = (laps(world.score, len(world.checkpoints)) >= self.n_laps) & (self.finished_at < 0)
        self.finished_at[done] = world.tick
        self.final_score[done] = world.score[done]

    def over(self, world: World) -> bool:
        return bool(world.tick >= world.max_ticks
                    or not (world.alive & (self.finished_at < 0)).any())

    def order(self, world: World) -> list[int]:
        """Cars, first place first."""
        finished = np.flatnonzero(self.finished_at >= 0)
        first = finished[np.argsort(self.finished_at[finished], kind="stable")]
        rest = [int(c) for c in rank(world.score, world.next_checkpoint_distance)
                if self.finished_at[c] < 0]
        return [int(c) for c in first] + rest

    def results(self, world: World) -> list[dict]:
        """Per car, in finishing order: position, name, checkpoints, laps, best lap (s),
        finishing time (s; None if it did not finish) and whether it crashed."""
        k, rows = len(world.checkpoints), []
        for position, car in enumerate(self.order(world), start=1):
            best, finished = self.lap_times.best_lap[car], self.finished_at[car]
            score = self.final_score[car] if finished >= 0 else world.score[car]
            rows.append({
                "position": position, "name": self.names[car],
                "checkpoints": int(score), "laps": int(laps(score, k)),
                "best_lap": None if math.isnan(best) else round(float(best), 3),
                "finish_s": round(finished / TICKS_PER_SECOND, 3) if finished >= 0 else None,
                "crashed": bool(not world.alive[car] and finished < 0),
            })
        return rows


class HeadlessRace:
    """One race of ``lineup`` on ``track`` over ``n_laps`` laps, a tick at a time."""

    def __init__(self, lineup: Lineup, track: Track, n_laps: int = 3) -> None:
        self.record = RaceRecord(lineup.names, n_laps)
        self.lineup = lineup
        self.world = World(track, lineup.n_cars, lineup.params, max_ticks=time_limit(n_laps))
        self.record.start(self.world)
        self.lineup.start(self.world)
        self._obs = self.world.observe()

    def step(self) -> bool:
        """One tick; True when the race is over."""
        if self.record.over(self.world):
            return True
        self._obs = self.world.step(self.lineup.act(self._obs)).obs
        self.record.update(self.world)
        return self.record.over(self.world)

    def run(self) -> list[dict]:
        while not self.step():
            pass
        return self.record.results(self.world)


def results_table(rows: list[dict]) -> str:
    """The results as a text table (the finish screen and ``racer race`` without --json)."""
    lines = [f"{'#':>2}  {'driver':<22} {'laps':>4} {'checkpoints':>11} {'best lap':>9} "
             f"{'time':>8}"]
    for r in rows:
        best = "-" if r["best_lap"] is None else f"{r['best_lap']:.2f} s"
        time = ("crashed" if r["crashed"] else "-" if r["finish_s"] is None
                else f"{r['finish_s']:.2f} s")
        lines.append(f"{r['position']:>2}  {r['name'][:22]:<22} {r['laps']:>4} "
                     f"{r['checkpoints']:>11} {best:>9} {time:>8}")
    return "\n".join(lines)
