"""The Session: one loop for every brain, tick by tick or generation by generation."""

import numpy as np

from racer.agents.evolution import Evolution
from racer.agents.pursuit import PursuitBrain
from racer.config import EvolutionConfig
from racer.track import generate_track
from racer.training import COLUMNS, TRAIN_SEED_BASE, Session, track_seed


def test_training_tracks_are_seeded_from_the_run_and_the_index_above_evaluation_seeds():
    seeds = {track_seed(7, i) for i in range(200)}
    assert len(seeds) == 200 and min(seeds) >= TRAIN_SEED_BASE and max(seeds) < 2**31
    assert track_seed(7, 3) == track_seed(7, 3) != track_seed(8, 3)


def test_tick_by_tick_gives_the_same_rows_as_run():
    config = EvolutionConfig(tracks_per_generation=1)
    by_run = Session(Evolution(config, seed=3), seed=3).run(2)
    session, rows, ticks = Session(Evolution(config, seed=3), seed=3), [], 0
    while len(rows) < 2:
        row = session.tick()
        ticks += 1
        if row is not None:
            rows.append(row)
    keep = [c for c in COLUMNS if c != "wall_s"]
    assert [[r[c] for c in keep] for r in rows] == [[r[c] for c in keep] for r in by_run]


def test_a_row_records_the_generation():
    session = Session(Evolution(EvolutionConfig(tracks_per_generation=1), seed=0), seed=0)
    row = session.run(1)[0]
    assert tuple(row) == COLUMNS and row["index"] == 0
    assert row["track_seed"] == track_seed(0, 0) == session.world.track.seed
    assert row["max"] == session.world.score.max() and row["car_steps"] > 0
    assert len(session.history) == 1 and session.history.last["max"] == row["max"]


def test_a_fixed_track_is_raced_every_generation():
    track = generate_track(12)
    session = Session(PursuitBrain(2), seed=0, track=track, max_ticks=300)
    rows = session.run(2)
    assert session.world.track is track and all(r["track_seed"] == -1 for r in rows)
    assert rows[0]["max"] == rows[1]["max"] > 0


def test_should_stop_ends_the_run_between_generations():
    session = Session(PursuitBrain(1), seed=0, max_ticks=50)
    asked = iter([False, False, True])
    rows = session.run(10, should_stop=lambda: next(asked))
    assert len(rows) == 2 and session.index == 2


def test_observe_sees_every_tick():
    seen = []

    class Recorder(PursuitBrain):
        def observe(self, obs, actions, result):
            seen.append((obs.shape, actions.shape, result.obs.shape))

    Session(Recorder(3), seed=0, max_ticks=20).run(1)
    assert seen == [((3, 6), (3, 2), (3, 6))] * 20
    assert np.all(np.isfinite(seen[0][0]))


def test_a_brain_whose_actions_turn_nan_is_reported_as_diverged_training():
    """NaN actions from a learner: one line naming the episode and what to lower, not
    the world's bare "row 0 is [nan, nan]"."""
    import pytest

    from racer.agents.base import Brain
    from racer.errors import RacerError
    from racer.training import Session

    class Diverging(Brain):
        n_cars = 1

        def act(self, obs):
            return np.full((1, 2), np.nan)

    with pytest.raises(RacerError, match="training diverged at generation or episode 0"):
        Session(Diverging(), seed=0).run(1)


def test_td3_s_owed_updates_in_slices_give_the_same_run_as_all_at_once(monkeypatch):
    """The window spreads an episode's owed updates over frames (a slice a tick() call);
    headless, one call does them all: the same rows and the same actor."""
    from racer.agents import registry
    from racer.config import load_config
    from racer.training import session as session_module

    def run(slice_s: float):
        monkeypatch.setattr(session_module, "FINISH_SLICE", slice_s)
        config = load_config("td3").with_overrides("run", seed=5).with_overrides(
            "td3", learning_starts=64, batch_size=64, min_episode_updates=300)
        brain = registry.build(config)
        session = Session(brain, 5)
        calls = 0
        while len(session.history) < 4:
            session.tick()
            calls += 1
        rows = [{k: v for k, v in r.items() if k != "wall_s"} for r in session.history.rows]
        return rows, brain.learner.actor.params.copy(), calls

    sliced, actor_sliced, calls_sliced = run(0.0)  # one update a call
    whole, actor_whole, calls_whole = run(60.0)
    assert sliced == whole and np.array_equal(actor_sliced, actor_whole)
    assert calls_sliced > calls_whole  # the owed updates did take calls of their own
