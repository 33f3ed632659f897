"""One World over several tracks: every car drives exactly as it would in a World of its own
track (cars never interact), the compiled tick and the numpy reference agree to 1e-9 on it,
the tracks of some cars can be put back on the start, or swapped, while others race, and
each track's race ends on its own ticks and its own cars."""

import numpy as np
import pytest
from conftest import assert_same_tick, corridor

from racer.agents.mlp import MLPPopulation
from racer.agents.pursuit import PursuitController
from racer.car import fast
from racer.track import generate_track
from racer.world import EPISODE_TICKS, MultipleTracksError, World

SEEDS = (0, 3, 7)
"""Tracks of different sizes: different checkpoint counts, wall counts and grids."""


def trace(world: World, cars=slice(None)) -> list[np.ndarray]:
    return [world.x[cars], world.y[cars], world.angle[cars], world.speed[cars],
            world.score[cars], world.alive[cars], world.next_checkpoint[cars],
            world.next_checkpoint_distance[cars]]


def assert_same(a: list[np.ndarray], b: list[np.ndarray]) -> None:
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


def test_each_car_drives_as_in_a_world_of_its_own_track(backend):
    tracks = [generate_track(s) for s in SEEDS]
    assert len({len(t.checkpoints) for t in tracks}) > 1  # K differs per track
    n = 6  # cars per track
    together = World(tracks, n * len(tracks), backend=backend)
    alone = [World(t, n, backend=backend) for t in tracks]
    brains = MLPPopulation.random(np.random.default_rng(1), n * len(tracks))
    assert np.array_equal(together.observe(), np.concatenate([w.observe() for w in alone]))
    obs = together.observe()
    for _ in range(EPISODE_TICKS):
        actions = brains.act(obs)
        result = together.step(actions)
        parts = [w.step(actions[i * n:(i + 1) * n]) for i, w in enumerate(alone)]
        for i, (w, part) in enumerate(zip(alone, parts, strict=True)):
            cars = slice(i * n, (i + 1) * n)
            assert_same(trace(together, cars), trace(w))
            assert np.array_equal(result.obs[cars], part.obs)
            assert np.array_equal(result.gained[cars], part.gained)
            assert np.array_equal(result.crashed[cars], part.crashed)
        assert result.done == all(p.done for p in parts)
        obs = result.obs
        if result.done:
            break
    assert together.score.max() > 1  # they drove somewhere


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_numba_and_numpy_agree_on_several_tracks_at_every_tick():
    tracks = [generate_track(s) for s in SEEDS]
    # cars interleaved over the tracks, not in blocks
    index = np.arange(18) % 3
    worlds = [World(tracks, 18, track_index=index, backend=b) for b in ("numpy", "numba")]
    drivers = [PursuitController(t, corner_margin=1.5) for t in tracks]
    wobble = np.random.default_rng(0).uniform(0.8, 1.0, (18, 2))
    for _ in range(EPISODE_TICKS):
        a = worlds[0]
        actions = np.empty((18, 2))
        for t, driver in enumerate(drivers):
            cars = np.flatnonzero(index == t)
            actions[cars] = driver.act(a.x[cars], a.y[cars], a.angle[cars], a.speed[cars])
        actions *= wobble
        results = [w.step(actions) for w in worlds]
        b = worlds[1]
        assert_same_tick(a, b, results)
    assert a.score.min() > 30 and not a.alive.all()  # far round, some crashed


def test_reset_tracks_restarts_only_those_cars_on_their_new_track(backend):
    tracks = [generate_track(s) for s in SEEDS]
    world = World(tracks, 6, backend=backend)  # 2 cars per track
    full = np.tile([0.0, 1.0], (6, 1))
    for _ in range(30):
        world.step(full)
    before = trace(world, slice(0, 4))
    new = generate_track(11)
    obs = world.reset_tracks([2], [new])
    assert world.tracks[2] is new and world.tick == 30
    assert world.track_ticks.tolist() == [30, 30, 0]
    assert_same(trace(world, slice(0, 4)), before)
    fresh = World(new, 2, backend=backend)
    assert_same(trace(world, slice(4, 6)), trace(fresh))
    assert np.array_equal(obs[4:], fresh.observe())
    for _ in range(20):
        world.step(full)
        fresh.step(full[:2])
    assert_same(trace(world, slice(4, 6)), trace(fresh))
    assert world.track_view(2).tick == fresh.tick == 20
    view = world.track_view(2)
    assert view.track is new and view.n_cars == 2
    assert np.array_equal(view.score, fresh.score)
    assert np.array_equal(view.observe(), fresh.observe())
    with pytest.raises(MultipleTracksError, match="races 3 tracks"):
        world.track  # noqa: B018


def test_reset_puts_every_track_back_or_onto_new_ones(backend):
    world = World([generate_track(1), generate_track(2)], 4, backend=backend)
    first = world.observe()
    for _ in range(25):
        world.step(np.tile([0.2, 1.0], (4, 1)))
    assert np.array_equal(world.reset(), first) and world.tick == 0
    one = generate_track(5)
    world.reset(one)  # one track for every car
    assert world.track is one and world.checkpoints.shape == one.checkpoints.shape
    assert np.array_equal(world.observe(), World(one, 4, backend=backend).observe())


def test_a_track_larger_than_its_slot_is_packed_again():
    small, big = corridor(), generate_track(4)
    world = World([small, small], 2)
    world.reset_tracks([1], [big])  # the corridor's region cannot hold a generated track
    alone = [World(small, 1), World(big, 1)]
    for _ in range(30):  # both slots moved in the arrays: the cars read their own tracks
        for car, own in enumerate(alone):
            assert np.array_equal(world.observe()[car], own.observe()[0])
            assert_same(trace(world, slice(car, car + 1)), trace(own))
        world.step(np.tile([0.1, 1.0], (2, 1)))
        for own in alone:
            own.step([[0.1, 1.0]])


def test_track_index_is_checked():
    tracks = [generate_track(0), generate_track(1)]
    with pytest.raises(ValueError, match="do not split evenly"):
        World(tracks, 3)
    with pytest.raises(ValueError, match=r"track_index must be \(3,\) ints in \[0, 2\)"):
        World(tracks, 3, track_index=[0, 1, 2])
    world = World(tracks, 3, track_index=[1, 0, 1])
    assert world.checkpoint_count.tolist() == [len(tracks[1].checkpoints),
                                               len(tracks[0].checkpoints),
                                               len(tracks[1].checkpoints)]


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_cars_put_on_the_start_read_what_each_reads_alone():
    # The cars at one spawn share one reading (sense_cars copies it): each car sensed on
    # its own, with no car before it, reads the same.
    on = [0, 0, 0, 1, 1, 2, 2, 2, 2, 0, 1, 2]  # runs of cars on one track, and single ones
    world = World([generate_track(s) for s in SEEDS], 12, track_index=on)
    together = world.reset()
    p = world.raced_tracks.pack
    alone = np.zeros_like(together)
    for i in range(world.n_cars):
        fast.sense_cars(np.array([i]), world._state, world.params, world.track_index, p.meta,
                        p.segments, p.cell_start, p.cell_segs, p.sections, p.quad_start,
                        p.quad_list, np.full(world.n_cars, -1), alone, world._scratch)
    assert together.tobytes() == alone.tobytes()


def test_a_track_reset_late_ends_on_its_own_ticks(backend):
    # Track 1 is put back on the start at tick 10: its race lasts 50 ticks from there, so
    # at tick 50 only track 0's time is up, and the World is done at tick 60.
    world = World([corridor(half_width=5000), corridor(half_width=5000)], 4, max_ticks=50,
                  backend=backend)
    still = np.zeros((4, 2))
    for _ in range(10):
        assert world.step(still).tracks_done.tolist() == [False, False]
    world.reset_tracks([1])
    for tick in range(11, 61):
        result = world.step(still)
        assert world.track_ticks.tolist() == [tick, tick - 10]
        assert result.tracks_done.tolist() == [tick >= 50, tick >= 60]
        assert result.done == (tick == 60)
    assert world.alive.all()


def test_a_track_whose_cars_all_crashed_is_done_while_the_others_race(backend):
    # Track 0's cars face a wall 40 px off; track 1's drive down an open corridor.
    wall = corridor(half_width=40.0, spawn=(0.0, 0.0, 90.0))
    world = World([wall, corridor(half_width=5000)], 4, backend=backend)
    full = np.tile([0.0, 1.0], (4, 1))
    result = world.step(full)
    while world.alive[:2].any():
        assert result.tracks_done.tolist() == [False, False] and not result.done
        result = world.step(full)
    assert result.tracks_done.tolist() == [True, False] and not result.done
    world.reset_tracks([0])  # back on the start: racing again
    assert world.step(full).tracks_done.tolist() == [False, False]


def test_one_track_reset_late_ends_on_its_own_ticks(backend):
    world = World(corridor(half_width=5000), 2, max_ticks=30, backend=backend)
    for _ in range(20):
        world.step(np.zeros((2, 2)))
    world.reset_tracks([0])
    done = [world.step(np.zeros((2, 2))).done for _ in range(30)]
    assert done == [False] * 29 + [True] and world.tick == 50


def test_tracks_done_is_every_tracks_own_end_at_every_tick(backend):
    # Interleaved cars, random networks (most crash), tracks put back on the start at
    # staggered ticks: each flag is its track's cars all crashed or its time up.
    tracks = [generate_track(s) for s in SEEDS]
    index = np.arange(12) % 3
    world = World(tracks, 12, track_index=index, max_ticks=150, backend=backend)
    brains = MLPPopulation.random(np.random.default_rng(4), 12)
    obs, flags = world.observe(), []
    for tick in range(400):
        result = world.step(brains.act(obs))
        own = [not world.alive[index == t].any() or world.track_ticks[t] >= 150
               for t in range(3)]
        assert result.tracks_done.tolist() == own and result.done == all(own)
        assert not result.tracks_done.flags.writeable
        flags.append(own)
        obs = result.obs
        ended = np.flatnonzero(result.tracks_done).tolist()
        if ended and tick % 50 == 0:
            obs = world.reset_tracks(ended)
    assert [False, False, False] in flags and [True, True, True] in flags
    assert any(len(set(f)) == 2 for f in flags)  # some ticks with tracks over and racing


def test_one_track_readings_of_a_world_of_several_say_what_to_read(backend):
    world = World([generate_track(s) for s in SEEDS], 3, backend=backend)
    for name in ("track", "grid", "checkpoints"):
        with pytest.raises(MultipleTracksError) as caught:
            getattr(world, name)
        message = str(caught.value)
        assert f"World.{name}" in message and "races 3 tracks" in message
        assert "world.tracks[t]" in message and "track_index" in message
        assert "track_view(t)" in message
    # not an AttributeError, which hasattr would take for a missing attribute
    assert issubclass(MultipleTracksError, ValueError)
    assert not issubclass(MultipleTracksError, AttributeError)
    with pytest.raises(MultipleTracksError):
        hasattr(world, "track")
    view = world.track_view(1)
    assert view.track is world.tracks[1] and view.tracks == [view.track]
    assert view.track_index.tolist() == [0] and view.n_tracks == 1
    same = generate_track(0)
    world = World([same, same], 2, backend=backend)  # one track twice: that track
    assert world.track is same and world.checkpoints.shape == same.checkpoints.shape
