"""The scripted pursuit driver: the reference a learned driver is measured against."""

import numpy as np
import pytest

from racer.agents.pursuit import PursuitController
from racer.track import generate_track
from racer.world import World


@pytest.mark.parametrize("seeds", [range(0, 25), range(25, 50)])
def test_pursuit_completes_a_lap_on_50_random_tracks_without_crashing(seeds):
    for seed in seeds:
        track = generate_track(seed)
        world, driver = World(track, 1), PursuitController(track)
        while not world.step(driver.act_world(world)).done:
            pass
        assert world.alive[0], f"crashed on seed {seed}"
        assert world.score[0] >= len(track.checkpoints), f"no full lap on seed {seed}"


def test_pursuit_drives_many_cars_at_once():
    track = generate_track(7)
    world, driver = World(track, 5), PursuitController(track)
    for _ in range(200):
        actions = driver.act_world(world)
        assert actions.shape == (5, 2)
        assert np.all(np.abs(actions[:, 0]) <= 1) and np.all((0 <= actions[:, 1]) <= 1)
        world.step(actions)
    assert world.alive.all() and (world.score == world.score[0]).all() and world.score[0] > 10


def test_the_pursuit_brain_plans_afresh_for_each_race_of_one_world():
    """The Session reuses its World from race to race; the driver must see each new track
    (it once kept the first track's plan and crashed from race 2 on)."""
    from racer.agents.pursuit import PursuitBrain
    from racer.training import Session

    rows = Session(PursuitBrain(1), seed=0).run(4)
    assert all(row["max"] >= 40 for row in rows), [row["max"] for row in rows]
