"""The compiled tick and the numpy reference agree to 1e-9 at every tick of a rollout."""

import numpy as np
import pytest
from conftest import assert_same_tick

from racer.agents.mlp import MLPPopulation
from racer.agents.pursuit import PursuitController
from racer.car import fast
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
