"""Your ghost: the best lap you drove on a track, recorded tick by tick, kept only when
faster, replayed in step with your lap."""

import numpy as np
import pytest

from racer.agents.pursuit import PursuitController
from racer.car.score import laps
from racer.race.ghost import Ghost, GhostRecorder, ghost_dir, ghost_path
from racer.track import Track, generate_track
from racer.world import TICKS_PER_SECOND, World


def drive(track, recorder: GhostRecorder, ticks: int, slower: float = 1.0,
          one_lap: bool = False):
    """The pursuit driver drives car 0 (throttle times ``slower``), recorded; ``one_lap``:
    it stops when the first lap is kept."""
    world, driver = World(track, 1), PursuitController(track)
    recorder.start(world)
    kept = []
    for _ in range(ticks):
        actions = driver.act_world(world)
        actions[:, 1] *= slower
        world.step(actions)
        if recorder.update(world):
            kept.append(world.tick)
            if one_lap:
                break
    return world, kept


def test_a_lap_becomes_the_ghost_and_replays_where_the_car_drove():
    track = generate_track(3)
    recorder = GhostRecorder(0)
    world, kept = drive(track, recorder, 1200, one_lap=True)
    k = len(track.checkpoints)
    assert laps(world.score[0], k) == 1 and kept == [world.tick]  # the first lap was kept
    ghost = Ghost.load(track)
    assert ghost is not None and ghost_path(track).parent == ghost_dir()
    assert ghost.lap_s == pytest.approx(len(ghost.poses) / TICKS_PER_SECOND)
    # replayed from the car's start: where the same drive was, tick for tick
    replay = World(track, 1)
    driver, again = PursuitController(track), GhostRecorder(0)
    again.start(replay)
    assert len(ghost.poses) == kept[0]  # a pose a tick of the lap
    for _ in range(kept[0]):
        replay.step(driver.act_world(replay))
        x, y, _ = again.pose(replay)
        assert (x, y) == pytest.approx((replay.x[0], replay.y[0]))
    assert again.ghost.lap_s == ghost.lap_s


def test_a_slower_lap_does_not_replace_the_ghost():
    track = generate_track(5)
    drive(track, GhostRecorder(0), 1200)
    best = Ghost.load(track).lap_s
    _, kept = drive(track, GhostRecorder(0), 1200, slower=0.6)  # a slow first lap
    assert kept == [] and Ghost.load(track).lap_s == best


def test_a_track_file_has_its_own_ghost_and_a_bad_ghost_file_is_ignored(tmp_path):
    gates = generate_track(1).gates
    track = Track(gates[:, 0], gates[:, 1], gates)
    assert track.seed is None and ghost_path(track).name.startswith("gates-")
    ghost_path(track).parent.mkdir(parents=True, exist_ok=True)
    ghost_path(track).write_bytes(b"not a ghost")
    assert Ghost.load(track) is None
    Ghost(np.zeros((4, 3)), 0.1).save(track)
    assert Ghost.load(track).lap_s == 0.1
