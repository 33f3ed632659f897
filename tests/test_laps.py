"""Lap times and standings: on a square of 4 checkpoints, 1000 px apart, where the test
moves each car onto its next checkpoint on the ticks it chooses, so every lap's closing
tick is known; and a real race of the pursuit driver."""

from __future__ import annotations

import numpy as np
from conftest import corridor

from racer.car.score import laps, rank
from racer.race.lap_times import LapTimes, standings
from racer.world import World

SQUARE = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])
K = len(SQUARE)


def square_world(n_cars: int) -> World:
    """Cars at rest on the spawn (checkpoint 0) of the square, walls 5000 px away."""
    return World(corridor(half_width=5000.0, checkpoints=SQUARE.copy()), n_cars)


def tick(world: World, lap_times: LapTimes, hop) -> None:
    """Put the cars ``hop`` (bool (N,)) on their next checkpoint, step standing still."""
    target = world.checkpoints[world.next_checkpoint]
    world.x[hop], world.y[hop] = target[hop, 0], target[hop, 1]
    world.step(np.zeros((world.n_cars, 2)))
    lap_times.update(world)


def test_a_car_reaching_a_checkpoint_every_tick_laps_in_k_plus_1_then_k_ticks():
    world, lap_times = square_world(1), LapTimes()
    lap_times.start(world)
    closes, times = [], []
    for _ in range(3 * K + 1):
        before = int(lap_times.laps[0])
        tick(world, lap_times, np.array([True]))
        if lap_times.laps[0] > before:
            closes.append(world.tick)
            times.append(lap_times.last_lap[0])
    assert world.score[0] == 3 * K + 1  # one checkpoint a tick, the spawn's first
    assert closes == [K + 1, 2 * K + 1, 3 * K + 1]
    assert times == [(K + 1) / 40, K / 40, K / 40]
    assert lap_times.laps[0] == 3 == laps(world.score, K)[0]
    assert lap_times.best_lap[0] == K / 40 and lap_times.race_best == (K / 40, 0)


def test_lap_times_are_the_ticks_between_closes_over_40():
    rng = np.random.default_rng(5)
    n = 12
    world, lap_times = square_world(n), LapTimes()
    lap_times.start(world)
    eager = rng.uniform(0.05, 0.6, n)  # each car's chance of moving on, each tick
    closes: list[list[int]] = [[0] for _ in range(n)]  # tick 0: the start
    times: list[list[float]] = [[] for _ in range(n)]
    race_best = None
    for _ in range(400):
        before = laps(world.score, K)
        tick(world, lap_times, rng.random(n) < eager)
        for car in np.flatnonzero(laps(world.score, K) > before):
            times[car].append((world.tick - closes[car][-1]) / 40)
            closes[car].append(world.tick)
            assert lap_times.last_lap[car] == times[car][-1]  # exactly: same ints over 40
        assert lap_times.laps.tolist() == laps(world.score, K).tolist()
        done = [(min(t), car) for car, t in enumerate(times) if t]
        race_best = min(done, default=None, key=lambda d: d[0])
        if race_best is not None:
            assert lap_times.race_best[0] == race_best[0]
            assert lap_times.race_best[1] in {car for t, car in done if t == race_best[0]}
        else:
            assert lap_times.race_best is None and lap_times.run_best is None
    assert lap_times.laps.sum() > 3 * n  # plenty of laps to compare
    for car in range(n):
        assert lap_times.best_lap[car] == min(times[car])
    assert lap_times.run_best == race_best[0]


def test_no_lap_yet_reads_nan_and_none():
    world, lap_times = square_world(3), LapTimes()
    lap_times.start(world)
    for _ in range(K):  # up to score K: one short of closing the lap
        tick(world, lap_times, np.array([True, False, True]))
    assert lap_times.laps.tolist() == [0, 0, 0]
    assert np.isnan(lap_times.last_lap).all() and np.isnan(lap_times.best_lap).all()
    assert lap_times.race_best is None and lap_times.run_best is None
    assert [row["best_lap"] for row in standings(world, lap_times)] == [None] * 3


def test_run_best_is_kept_over_a_new_race_and_race_best_starts_afresh():
    world, lap_times = square_world(2), LapTimes()
    lap_times.start(world)
    for _ in range(2 * K + 1):  # car 0: two laps, the second K ticks long
        tick(world, lap_times, np.array([True, False]))
    assert lap_times.run_best == K / 40 and lap_times.race_best == (K / 40, 0)
    world.reset()
    lap_times.start(world)
    assert lap_times.race_best is None and lap_times.run_best == K / 40
    assert lap_times.laps.tolist() == [0, 0] and np.isnan(lap_times.best_lap).all()
    for t in range(1, 40):  # a slower race: car 1 moves every other tick
        tick(world, lap_times, np.array([False, t % 2 == 1]))
    assert lap_times.race_best[1] == 1 and lap_times.race_best[0] > K / 40
    assert lap_times.run_best == K / 40


def test_update_starts_by_itself_on_a_world_of_another_size():
    lap_times = LapTimes()
    world = square_world(4)
    tick(world, lap_times, np.ones(4, dtype=bool))
    assert lap_times.laps.shape == (4,)


# ----------------------------------------------------------------------------- standings


def test_standings_follow_rank_with_gaps_laps_and_crashes():
    rng = np.random.default_rng(2)
    n = 9
    world, lap_times = square_world(n), LapTimes()
    lap_times.start(world)
    for _ in range(60):
        tick(world, lap_times, rng.random(n) < 0.4)
    world.x[3], world.y[3] = 0.0, 4990.0  # on the wall: crashes on the next tick
    tick(world, lap_times, np.zeros(n, dtype=bool))
    assert not world.alive[3]
    rows = standings(world, lap_times)
    order = rank(world.score, world.next_checkpoint_distance)
    assert [r["car"] for r in rows] == order.tolist()
    assert [r["rank"] for r in rows] == list(range(1, n + 1))
    lead = world.score[order[0]]
    for r in rows:
        car = r["car"]
        assert r["checkpoints"] == world.score[car]
        assert r["gap"] == lead - world.score[car] >= 0
        assert r["lap"] == laps(world.score[car], K) == lap_times.laps[car]
        assert r["crashed"] is (car == 3)
        best = lap_times.best_lap[car]
        assert r["best_lap"] == (None if np.isnan(best) else best)
    assert rows[0]["gap"] == 0


def test_standings_top_rows_and_the_selected_car_after_them():
    rng = np.random.default_rng(3)
    world, lap_times = square_world(12), LapTimes()
    for _ in range(50):
        tick(world, lap_times, rng.random(12) < np.linspace(0.1, 0.9, 12))
    order = rank(world.score, world.next_checkpoint_distance).tolist()
    rows = standings(world, lap_times, top=8, also=order[10])
    assert [r["car"] for r in rows] == order[:8] + [order[10]]
    assert rows[-1]["rank"] == 11
    assert len(standings(world, top=8, also=order[2])) == 8
    assert all(r["best_lap"] is None for r in standings(world))  # no lap times given


def test_a_pursuit_race_times_its_laps():
    from racer.agents.pursuit import PursuitController
    from racer.track import generate_track

    track = generate_track(4)
    world, driver, lap_times = World(track, 6), PursuitController(track), LapTimes()
    lap_times.start(world)
    k, closes = len(track.checkpoints), []
    for _ in range(1200):
        before = laps(world.score, k)
        world.step(driver.act_world(world))
        lap_times.update(world)
        if (laps(world.score, k) > before).any():
            closes.append(world.tick)
    assert lap_times.laps.tolist() == laps(world.score, k).tolist()
    assert (lap_times.laps >= 1).all()  # identical cars: identical laps
    expected = min(b - a for a, b in zip([0, *closes[:-1]], closes, strict=True)) / 40
    assert lap_times.race_best[0] == expected == lap_times.run_best
