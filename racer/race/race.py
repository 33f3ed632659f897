"""A race of what you trained: saved models of every kind, the pursuit driver and you, one
car each on one track, over a number of laps (``racer race``; the window's Race mode).

A car finishes when it completes the laps: it stops at once where it is, just past the
line (``World.park``), and counts no more. The race ends when every car has finished or
crashed, ``grace_s`` seconds after the winner finished (``GRACE_S`` by default: a stalled
car does not hold the others at the line), or at its time limit (``TIME_PER_LAP`` s a lap
unless told: ``racer race --time-limit``, the Race card's, at most ``MAX_TIME_LIMIT_S``).
Positions: finished cars by finishing time, then the others by checkpoints (ties: closer
to the next checkpoint).
:class:`RaceRecord` keeps that score for any world (the window's Session's too);
:class:`HeadlessRace` drives a line-up through one race headless.
"""

from __future__ import annotations

import math

import numpy as np

from racer.car.score import laps, rank
from racer.config import RaceConfig
from racer.errors import RacerError
from racer.race.lap_times import LapTimes, standings
from racer.race.lineup import Lineup
from racer.track import Track
from racer.world import TICKS_PER_SECOND, World

TIME_PER_LAP = 45.0
"""Seconds a lap the race allows (the pursuit driver laps a track in 10 to 15 s)."""
GRACE_S = RaceConfig().grace_s
"""Seconds the race goes on after the winner finishes, for the others to finish (10)."""
MIN_TIME_LIMIT_S, MAX_TIME_LIMIT_S = 1.0, 3600.0
"""The time limits a race may be given, s (those RaceConfig.check allows: [race]
time_limit_s)."""


def time_limit(n_laps: int) -> int:
    """Ticks a race of ``n_laps`` laps may last unless told (TIME_PER_LAP s a lap)."""
    return int(math.ceil(n_laps * TIME_PER_LAP * TICKS_PER_SECOND))


def limit_ticks(seconds: float, option: str = "--time-limit") -> int:
    """The ticks of a time limit of ``seconds`` (rounded up to a whole tick); RacerError,
    naming ``option``, unless it is a number of seconds from MIN_TIME_LIMIT_S to
    MAX_TIME_LIMIT_S."""
    if not (math.isfinite(seconds) and MIN_TIME_LIMIT_S <= seconds <= MAX_TIME_LIMIT_S):
        raise RacerError(f"{option} {seconds:g}: must be a number of seconds from "
                         f"{MIN_TIME_LIMIT_S:g} to {MAX_TIME_LIMIT_S:g}")
    return int(math.ceil(round(seconds * TICKS_PER_SECOND, 6)))


class RaceRecord:
    """Who has finished a race of ``n_laps`` laps, when, and the lap times, tick by tick;
    a finished car is parked (``World.park``); the race ends ``grace_s`` s after the first
    finish at the latest."""

    def __init__(self, names: list[str], n_laps: int, grace_s: float = GRACE_S) -> None:
        if n_laps < 1:
            raise RacerError(f"--laps {n_laps}: must be 1 or more")
        if not (math.isfinite(grace_s) and grace_s >= 0):
            raise RacerError(f"--grace {grace_s}: must be a number of seconds, 0 or more")
        self.names, self.n_laps, self.grace_s = list(names), n_laps, float(grace_s)
        self.lap_times = LapTimes()
        self.finished_at = np.zeros(0, dtype=np.int64)
        self.final_score = np.zeros(0, dtype=np.int64)

    def start(self, world: World) -> None:
        self.lap_times.start(world)
        self.finished_at = np.full(world.n_cars, -1, dtype=np.int64)
        """The tick each car completed its laps, -1 while it has not."""
        self.final_score = np.zeros(world.n_cars, dtype=np.int64)
        """Each finished car's checkpoints when it finished (it is parked: they stay)."""

    @property
    def finished(self) -> np.ndarray:
        """(N,) bool: the cars that have completed the laps."""
        return self.finished_at >= 0

    @property
    def first_finish(self) -> int | None:
        """The tick the winner finished, or None while no car has."""
        return int(self.finished_at[self.finished].min()) if self.finished.any() else None

    def update(self, world: World) -> None:
        """After each tick: lap times; the cars that finished on it are parked."""
        self.lap_times.update(world)
        done = (laps(world.score, len(world.checkpoints)) >= self.n_laps) & (self.finished_at < 0)
        if done.any():
            self.finished_at[done] = world.tick
            self.final_score[done] = world.score[done]
            world.park(done)

    def over(self, world: World) -> bool:
        """Every car finished or crashed, the grace after the winner spent, or time up."""
        first = self.first_finish
        return bool(world.tick >= world.max_ticks
                    or not (world.alive & ~self.finished).any()
                    or (first is not None
                        and world.tick - first >= round(self.grace_s * TICKS_PER_SECOND)))

    def order(self, world: World) -> list[int]:
        """Cars, first place first."""
        finished = np.flatnonzero(self.finished_at >= 0)
        first = finished[np.argsort(self.finished_at[finished], kind="stable")]
        rest = [int(c) for c in rank(world.score, world.next_checkpoint_distance)
                if self.finished_at[c] < 0]
        return [int(c) for c in first] + rest

    def standings(self, world: World, top: int | None = None,
                  also: int | None = None) -> list[dict]:
        """The leaderboard's rows (racer.race.lap_times.standings') in this record's order,
        the one results() gives: finished cars first, by finishing time, marked
        ``finished`` (not crashed, on their last lap), each row named. ``top`` and
        ``also`` as standings' (the first rows; a selected car's row after them)."""
        order = self.order(world)
        keep = order if top is None else order[:top]
        if also is not None and also not in keep:
            keep = keep + [also]
        rows = {r["car"]: r for r in standings(world, self.lap_times)}
        lead = int(world.score[order[0]])
        out = []
        for car in keep:
            row = rows[car]
            row["rank"], row["name"] = order.index(car) + 1, self.names[car]
            row["finished"] = bool(self.finished[car])
            row["gap"] = lead - int(world.score[car])
            if row["finished"]:
                row["crashed"], row["lap"] = False, self.n_laps - 1
            out.append(row)
        return out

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
    """One race of ``lineup`` on ``track`` over ``n_laps`` laps, a tick at a time, for at
    most ``time_limit_s`` seconds (None: TIME_PER_LAP a lap; ``max_ticks``: that many
    ticks instead)."""

    def __init__(self, lineup: Lineup, track: Track, n_laps: int = 3,
                 grace_s: float = GRACE_S, max_ticks: int | None = None,
                 time_limit_s: float | None = None) -> None:
        self.record = RaceRecord(lineup.names, n_laps, grace_s)
        self.lineup = lineup
        ticks = (max_ticks if max_ticks is not None else time_limit(n_laps)
                 if time_limit_s is None else limit_ticks(time_limit_s))
        self.world = World(track, lineup.n_cars, lineup.params, max_ticks=ticks)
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

    @property
    def duration_s(self) -> float:
        """Seconds the race has lasted (its whole length, once over)."""
        return round(self.world.tick / TICKS_PER_SECOND, 3)

    @property
    def time_limit_s(self) -> float:
        """Seconds the race may last at most."""
        return round(self.world.max_ticks / TICKS_PER_SECOND, 3)


def lasted(duration_s: float, time_limit_s: float) -> str:
    """How long a race lasted, and whether its time limit cut it: the results' last line."""
    cut = duration_s >= time_limit_s
    return (f"the race lasted {duration_s:.2f} s" + (f": its time limit, {time_limit_s:g} s, "
            "cut it" if cut else f" (time limit {time_limit_s:g} s)"))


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
