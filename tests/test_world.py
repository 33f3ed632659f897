"""Crash, scoring, episode end and determinism of the World."""

import pickle

import numpy as np
import pytest
from conftest import Arena, corridor
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.agents.mlp import MLPPopulation
from racer.car.score import laps
from racer.track import generate_track
from racer.world import EPISODE_TICKS, StepResult, World


def test_crash_when_closer_than_30_px_to_a_wall(backend):
    # Heading straight at a wall 40 px ahead, at 0.95 px per tick.
    walls = np.array([[[40.0, -500.0], [40.0, 500.0]]])
    world = World(Arena(walls), 1, backend=backend)
    crashed_at = None
    for tick in range(1, 30):
        result = world.step(np.array([[0.0, 0.0 if world.x[0] > 9.0 else 1.0]]))
        if result.crashed[0]:
            crashed_at = tick
            break
        assert 40.0 - world.x[0] >= 30.0
    assert crashed_at is not None
    assert 40.0 - world.x[0] < 30.0
    assert not world.alive[0] and world.speed[0] == 0.0


def test_a_car_30_5_px_from_a_wall_is_alive_and_29_5_crashed(backend):
    world = World(corridor(half_width=30.5), 1, backend=backend)
    assert not world.step(np.array([[0.0, 1.0]])).crashed[0]
    world = World(corridor(half_width=30.5, spawn=(0.0, 1.0, 0.0)), 1, backend=backend)
    assert world.step(np.array([[0.0, 1.0]])).crashed[0]


def test_a_crashed_car_stays_put_and_inactive(backend):
    world = World(corridor(half_width=40.0, spawn=(0.0, 0.0, 90.0)), 2, backend=backend)
    crashed = np.zeros(2, dtype=bool)
    for _ in range(20):
        result = world.step(np.array([[0.0, 1.0], [0.0, 0.0]]))
        crashed |= result.crashed
        assert result.crashed.sum() <= 1
    assert crashed.tolist() == [True, False]
    where = (world.x[0], world.y[0])
    obs = world.observe()[0]
    for _ in range(5):
        result = world.step(np.array([[1.0, 1.0], [0.0, 0.0]]))
        assert not result.crashed[0] and result.gained[0] == 0
    assert (world.x[0], world.y[0]) == where and world.speed[0] == 0.0
    assert np.array_equal(world.observe()[0], obs) and obs[5] == 0.0


def test_checkpoints_count_in_order_once_each(backend):
    world = World(corridor(), 1, backend=backend)  # checkpoints every 200 px along +x
    gained_at = []
    for tick in range(200):
        x_before = world.x[0]
        result = world.step(np.array([[0.0, 1.0]]))
        if result.gained[0]:
            gained_at.append(tick)
            k = int(world.score[0]) - 1  # the checkpoint just reached: the spawn's is 0
            assert world.x[0] > 200 * k - 120 >= x_before or k == 0  # on first coming within
    assert gained_at[0] == 0  # the spawn's own checkpoint, on the first tick (the original's)
    assert len(gained_at) == world.score[0] >= 11
    assert world.score[0] == 1 + int((world.x[0] + 120) // 200)  # never skipped, never twice


def test_a_checkpoint_out_of_order_is_not_counted(backend):
    # Checkpoint 1 lies at x = 600, checkpoint 2 at x = 300 and checkpoint 3 at 900: passing
    # 300 first counts nothing, reaching 600 counts one, and checkpoint 3 is never counted
    # because checkpoint 2 now lies behind the car.
    arena = corridor(checkpoints=np.array([[0.0, 0.0], [600.0, 0.0], [300.0, 0.0],
                                           [900.0, 0.0]]))
    world = World(arena, 1, backend=backend)
    for _ in range(100):
        world.step(np.array([[0.0, 1.0]]))
        if world.x[0] < 480:
            assert world.score[0] == 1  # the spawn's own checkpoint only
    assert world.x[0] > 1200 and world.score[0] == 2


def test_score_goes_round_lap_after_lap(backend):
    checkpoints = np.array([[0.0, 0.0], [250.0, 0.0], [500.0, 0.0]])
    world = World(corridor(checkpoints=checkpoints, half_width=5000), 1, backend=backend)
    # Out along the line: 0 (the spawn's, on the first tick), 1, 2; next is 0 again, whose
    # reaching would close the lap at 4 = K + 1.
    for _ in range(40):
        world.step(np.array([[0.0, 1.0]]))
    assert world.score[0] == 3 and world.next_checkpoint[0] == 0
    assert world.next_checkpoint_distance[0] == pytest.approx(world.x[0])
    assert laps(np.array([0, 1, 3, 4, 6, 7]), 3).tolist() == [0, 0, 0, 1, 1, 2]


def test_episode_ends_at_1200_ticks(backend):
    world = World(corridor(half_width=5000), 2, backend=backend)
    for tick in range(1, EPISODE_TICKS + 1):
        result = world.step(np.zeros((2, 2)))
        assert result.done == (tick == EPISODE_TICKS)
    assert world.tick == 1200 and world.alive.all()


def test_episode_ends_when_every_car_has_crashed(backend):
    world = World(corridor(half_width=40.0, spawn=(0.0, 0.0, 90.0)), 3, backend=backend)
    for _ in range(50):
        result = world.step(np.tile([0.0, 1.0], (3, 1)))
        if result.done:
            break
    assert result.done and not world.alive.any() and world.tick < 50


def test_reset_puts_every_car_back_on_the_spawn(backend):
    track = generate_track(3)
    world = World(track, 4, backend=backend)
    first = world.observe()
    for _ in range(30):
        world.step(np.tile([0.3, 1.0], (4, 1)))
    obs = world.reset()
    assert np.array_equal(obs, first) and world.tick == 0 and world.alive.all()
    assert (world.x == track.spawn[0]).all() and (world.score == 0).all()
    world.reset(generate_track(4))
    assert world.track.seed == 4 and (world.x == world.track.spawn[0]).all()


def rollout(seed: int, backend: str, ticks: int = EPISODE_TICKS) -> list[np.ndarray]:
    world = World(generate_track(seed), 8, backend=backend)
    brains = MLPPopulation.random(np.random.default_rng(seed), 8)
    obs, trace = world.observe(), []
    for _ in range(ticks):
        obs = world.step(brains.act(obs)).obs
        trace.append(np.concatenate([world.x, world.y, world.angle, world.speed,
                                     world.score, obs.ravel()]))
    return trace


@settings(max_examples=5, deadline=None, database=None)
@given(st.integers(0, 2**31 - 1))
def test_same_seed_same_1200_tick_rollout_bit_for_bit(seed):
    a, b = rollout(seed, "auto"), rollout(seed, "auto")
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_a_step_result_is_the_4_tuple_with_each_tracks_end_beside_it(backend):
    world = World(corridor(half_width=5000), 2, max_ticks=3, backend=backend)
    for tick in range(1, 4):
        result = world.step(np.zeros((2, 2)))
        obs, gained, crashed, done = result  # the stable interface unpacks as four
        assert len(result) == 4 and done is result.done and obs is result.obs
        assert result.tracks_done.tolist() == [done] == [tick == 3]
    assert "tracks_done=array([ True])" in repr(result)
    made = StepResult(obs, gained, crashed, True)  # as others build one
    assert made.tracks_done.tolist() == [True]
    again = pickle.loads(pickle.dumps(made))
    assert again.done and again.tracks_done.tolist() == [True]


def test_a_longer_time_limit_set_later_counts_from_the_reset(backend):
    world = World(corridor(half_width=5000), 1, max_ticks=5, backend=backend)
    assert [world.step([[0.0, 0.0]]).done for _ in range(5)][-1]
    world.max_ticks = 8
    assert [world.step([[0.0, 0.0]]).done for _ in range(3)] == [False, False, True]
