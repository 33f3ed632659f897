"""Racing at once what used to race one after another: the EA's rounds in one World over
all of a generation's tracks, and evaluation's tracks in one World of one car each. Cars
never interact, so the rows, the models and the scores are the same, bit for bit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from racer.agents.backprop import Group
from racer.agents.evolution import Evolution
from racer.agents.mlp import MLPPopulation
from racer.agents.network import NetworkBrain
from racer.agents.pursuit import PursuitBrain
from racer.car.params import CarParams
from racer.car.score import laps
from racer.config import EvolutionConfig
from racer.track import generate_track
from racer.training import Session
from racer.training.evaluate import Validation, evaluate, evaluation_tracks
from racer.world import World


def steady_driver() -> NetworkBrain:
    """A hand-made 6-4-4-2 network that steers for the open side and eases off when the
    road ahead closes: it laps most tracks and crashes on some (92 checkpoints a track on
    eval tracks 0..5, one crash)."""
    w1 = np.zeros((6, 4))
    w1[0, 0], w1[4, 0], w1[1, 1], w1[3, 1], w1[2, 2], w1[5, 3] = 1, -1, 1, -1, 1, 1
    w3 = np.zeros((4, 2))
    w3[0, 0], w3[1, 0], w3[2, 1], w3[3, 1] = 2.0, 8.0, 8.0, -10.0
    genome = np.concatenate([w1.ravel(), np.eye(4).ravel(), w3.ravel()])[None]
    return NetworkBrain(MLPPopulation(genome))


def one_track_after_another(brain, tracks, max_ticks: int = 1200) -> dict:
    """racer eval as it was: a World of one car per track, the tracks in turn."""
    scores, lapped, crashed = [], [], []
    for track in tracks:
        world = World(track, 1, brain.params, max_ticks=max_ticks)
        brain.start(world)
        obs, done = world.observe(), False
        while not done:
            obs, _, _, done = world.step(brain.act(obs))
        scores.append(int(world.score[0]))
        lapped.append(laps(scores[-1], len(track.checkpoints)) >= 1)
        crashed.append(not world.alive[0])
    values = np.array(scores, dtype=float)
    return {"mean": float(values.mean()), "median": float(np.median(values)),
            "min": int(values.min()), "max": int(values.max()),
            "lap_share": float(np.mean(lapped)), "crash_share": float(np.mean(crashed)),
            "tracks": len(scores), "scores": scores}


def rows_without_wall_time(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in rows]


def test_the_ea_races_its_rounds_at_once_with_the_same_rows_and_models():
    config = replace(EvolutionConfig(), population=12, tracks_per_generation=4)
    runs = {}
    for parallel in (False, True):
        brain = Evolution(config, seed=6)
        session = Session(brain, seed=6, parallel_rounds=parallel)
        assert session.parallel == parallel
        if parallel:
            assert session.world.n_cars == 48 and session.world.n_tracks == 4
        rows = session.run(4)
        runs[parallel] = (rows, brain, session)
    (rows_a, a, sa), (rows_b, b, sb) = runs[False], runs[True]
    assert rows_without_wall_time(rows_a) == rows_without_wall_time(rows_b)
    assert [r["car_steps"] for r in rows_b] == [r["car_steps"] for r in rows_a]
    assert np.array_equal(a.population.genomes, b.population.genomes)
    assert np.array_equal(a.best.genomes, b.best.genomes)
    assert sa.races == sb.races and len(sb.races) == 16
    assert max(r["max"] for r in rows_b) > 3  # some drove past the spawn's checkpoints


def test_parallel_rounds_on_a_fixed_track_and_a_brain_of_one_round_race_as_before():
    track = generate_track(12)
    config = replace(EvolutionConfig(), population=6, tracks_per_generation=3)
    rows = [Session(Evolution(config, seed=1), seed=1, track=track, max_ticks=200,
                    parallel_rounds=p).run(2) for p in (False, True)]
    assert rows_without_wall_time(rows[0]) == rows_without_wall_time(rows[1])
    one = Session(PursuitBrain(2), seed=0, parallel_rounds=True, max_ticks=50)
    assert not one.parallel and one.world.n_tracks == 1


def test_evaluate_races_every_track_at_once_with_the_scores_of_one_after_another():
    tracks = evaluation_tracks(6, 0)
    driver = steady_driver()
    ours = evaluate(driver, tracks)
    assert ours == one_track_after_another(driver, tracks)
    assert ours["mean"] > 50 and 0 < ours["crash_share"] < 1  # laps, and a crash
    pursuit = evaluate(PursuitBrain(1), tracks[:3])
    assert pursuit == one_track_after_another(PursuitBrain(1), tracks[:3])
    assert pursuit["lap_share"] == 1.0


def test_a_brain_that_acts_row_by_row_scores_as_before():
    from racer.agents.td3 import ActorBrain

    actor = ActorBrain(Group(1, [6, 32, 32, 2], rng=np.random.default_rng(0)), CarParams())
    tracks = evaluation_tracks(3, 4)
    assert evaluate(actor, tracks, 300) == one_track_after_another(actor, tracks, 300)


def test_validation_scores_the_driver_on_its_tracks_at_once():
    validation = Validation(every=1, n_tracks=4)

    class Trained(Evolution):
        def driver(self):
            return steady_driver()

    brain = Trained(EvolutionConfig())
    expected = one_track_after_another(steady_driver(), validation.tracks)["mean"]
    assert validation.score(0, brain) == expected > 0
