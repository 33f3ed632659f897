"""The compiled tick (car/fast.py) and its numpy reference (car/reference.py) agree to 1e-9
at every tick of a rollout: as World backends, and as functions over the same arrays."""

import numpy as np
import pytest
from conftest import assert_same_tick

from racer.agents.mlp import MLPPopulation
from racer.agents.pursuit import PursuitController
from racer.car import fast, reference
from racer.car.wallgrid import WallGrid
from racer.track import generate_track
from racer.world import EPISODE_TICKS, World

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")


def mixed_actions(world, driver, brains, wobble):
    """Half the cars follow the pursuit driver (each a little off), half random networks."""
    half = world.n_cars // 2
    actions = np.empty((world.n_cars, 2))
    actions[:half] = driver.act_world(world)[:half] * wobble
    actions[half:] = brains.act(world.observe()[half:])
    return actions


@pytest.mark.parametrize("seed", [0, 1])
def test_numba_and_numpy_agree_at_every_tick_of_a_1200_tick_rollout(seed):
    track = generate_track(seed)
    worlds = [World(track, 20, backend=b) for b in ("numpy", "numba")]
    driver = PursuitController(track)
    brains = MLPPopulation.random(np.random.default_rng(seed), 10)
    wobble = np.random.default_rng(seed).uniform(0.85, 1.0, (10, 2))
    for _ in range(EPISODE_TICKS):
        # Both worlds take the actions computed from the numpy world's state.
        actions = mixed_actions(worlds[0], driver, brains, wobble)
        results = [w.step(actions) for w in worlds]
        a, b = worlds
        assert_same_tick(a, b, results)
    assert worlds[0].alive[:10].any() and not worlds[0].alive.all()  # both paths exercised


def test_numba_and_numpy_observations_agree_to_1e9_in_float64():
    # obs are float32; compare the float64 readings the two paths compute.
    from racer.car.sensors import read_sensors

    track = generate_track(5)
    world = World(track, 1, backend="numba")
    rng = np.random.default_rng(0)
    x = track.centerline[:, 0] + rng.uniform(-50, 50, len(track.centerline))
    y = track.centerline[:, 1] + rng.uniform(-50, 50, len(track.centerline))
    angle = rng.uniform(0, 360, len(x))
    expected = read_sensors(world.grid, x, y, angle)
    state = np.ascontiguousarray(np.stack([x, y, angle, np.zeros_like(x)]))
    params = np.repeat(world.params, len(x), axis=1)
    obs = np.zeros((len(x), 6), dtype=np.float64)
    g = world.grid
    fast.sense(state, params, g.segments, g.cell_start, g.cell_segs, g.meta, obs)
    np.testing.assert_allclose(obs[:, :5], expected, rtol=0, atol=1e-9)
    assert (expected < 1).any()


def test_compiled_and_numpy_grid_builds_are_identical(monkeypatch):
    walls = generate_track(11).walls
    compiled = WallGrid.build(walls)
    monkeypatch.setattr(fast, "AVAILABLE", False)
    reference = WallGrid.build(walls)
    for name in ("segments", "cell_start", "cell_segs"):
        assert np.array_equal(getattr(compiled, name), getattr(reference, name)), name
    assert (compiled.origin_x, compiled.origin_y, compiled.nx, compiled.ny) == (
        reference.origin_x, reference.origin_y, reference.nx, reference.ny)


def test_the_reference_tick_agrees_from_the_compiled_worlds_own_state_at_every_tick():
    # Each tick, the reference function runs on a copy of the compiled World's arrays
    # (two tracks, interleaved cars): no drift carries over, every tick is held alone.
    tracks = [generate_track(2), generate_track(9)]
    index = np.arange(16) % 2
    world = World(tracks, 16, track_index=index, backend="numba")
    raced = world.raced_tracks
    drivers = [PursuitController(t, corner_margin=1.5) for t in tracks]
    wobble = np.random.default_rng(3).uniform(0.7, 1.0, (16, 2))
    for _ in range(EPISODE_TICKS):
        actions = np.empty((16, 2))
        for t, driver in enumerate(drivers):
            cars = np.flatnonzero(index == t)
            actions[cars] = driver.act(world.x[cars], world.y[cars], world.angle[cars],
                                       world.speed[cars])
        actions *= wobble
        state, alive, score = world._state.copy(), world.alive.copy(), world.score.copy()
        obs, gained, crashed = world.observe(), np.empty(16, np.int64), np.empty(16, bool)
        n_alive = reference.tick(state, alive, score, world.params, actions, index,
                                 world.grids, raced.checkpoint_count, raced.checkpoint_base,
                                 raced.pack.checkpoints, obs, gained, crashed)
        result = world.step(actions)
        np.testing.assert_allclose(state, world._state, rtol=0, atol=1e-9)
        np.testing.assert_allclose(obs, result.obs, rtol=0, atol=1e-6)
        assert n_alive == world.n_alive and np.array_equal(alive, world.alive)
        assert np.array_equal(score, world.score) and np.array_equal(gained, result.gained)
        assert np.array_equal(crashed, result.crashed)
    assert world.score.min() > 30 and not world.alive.all()  # far round, some crashed


def test_both_ticks_refuse_a_row_that_is_not_finite_and_change_nothing():
    world = World(generate_track(0), 4, backend="numba")
    raced = world.raced_tracks
    actions = np.tile([0.1, 1.0], (4, 1))
    actions[2, 1] = np.nan
    before = world._state.copy()
    out = (world.observe(), np.zeros(4, np.int64), np.zeros(4, bool))
    p = raced.pack
    assert fast.tick(world._state, world.alive, world.score, world.params, actions,
                     world.track_index, p.meta, p.segments, p.cell_start, p.cell_segs,
                     p.sections, p.quad_start, p.quad_list, world._quads, p.checkpoints,
                     *out, world._scratch) == -3
    assert reference.tick(world._state, world.alive, world.score, world.params, actions,
                          world.track_index, world.grids, raced.checkpoint_count,
                          raced.checkpoint_base, p.checkpoints, *out) == -3
    assert np.array_equal(world._state, before) and world.alive.all()


def test_the_tracks_ends_agree_with_their_reference():
    rng = np.random.default_rng(0)
    for _ in range(300):
        n, t = int(rng.integers(1, 40)), int(rng.integers(1, 9))
        alive = rng.random(n) < rng.choice([0.0, 0.1, 0.5])
        index = rng.integers(0, t, n)
        started = rng.integers(0, 100, t)
        tick, max_ticks = int(rng.integers(100, 200)), int(rng.integers(1, 150))
        ends = [np.empty(t, dtype=bool), np.empty(t, dtype=bool)]
        got = [f(alive, index, started, tick, max_ticks, e)
               for f, e in zip((fast.track_ends, reference.track_ends), ends, strict=True)]
        assert got[0] == got[1] and np.array_equal(*ends)
        own = [not alive[index == k].any() or tick - started[k] >= max_ticks for k in range(t)]
        assert ends[0].tolist() == own and got[0][0] == sum(own)
        pending = [started[k] + max_ticks for k in range(t) if not own[k]]
        assert got[0][1] == (min(pending) if pending else fast.NEVER)
