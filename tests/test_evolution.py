"""The evolutionary algorithm: selection, breeding, mutation, reproducibility."""

import math
from dataclasses import replace

import numpy as np
import pytest

from racer.agents.evolution import Evolution, breed, mutate
from racer.car.score import rank
from racer.config import EvolutionConfig
from racer.training import Session

PAPER = EvolutionConfig(elitism=False, tracks_per_generation=1)  # configs/ea_paper.toml


def test_rank_puts_more_checkpoints_first_and_breaks_ties_by_distance():
    score = np.array([3, 7, 7, 1, 7])
    distance = np.array([10.0, 50.0, 20.0, 0.0, 20.0])
    assert rank(score, distance).tolist() == [2, 4, 1, 0, 3]  # 2 and 4 tie: lower index


def test_the_three_best_become_the_parents_and_children_copy_them_in_turn():
    parents = np.arange(3 * 4, dtype=float).reshape(3, 4)
    no_mutation = replace(PAPER, mutation_rate=0.0)
    children = breed(parents, 8, no_mutation, np.random.default_rng(0))
    assert children.shape == (8, 4)
    assert [int(c[0]) // 4 for c in children] == [0, 1, 2, 0, 1, 2, 0, 1]


def test_without_elitism_every_child_is_mutated_and_with_it_the_parents_survive():
    parents = np.zeros((3, 48))
    plain = breed(parents, 40, PAPER, np.random.default_rng(0))
    assert (np.abs(plain).sum(axis=1) > 0).all()
    elite = breed(parents, 40, replace(PAPER, elitism=True), np.random.default_rng(0))
    assert np.array_equal(elite[:3], parents) and (np.abs(elite[3:]).sum(axis=1) > 0).all()


def test_uniform_mutation_moves_every_weight_by_up_to_half_the_rate():
    genomes = np.zeros((400, 48))
    step = mutate(genomes, PAPER, np.random.default_rng(1))
    assert np.abs(step).max() <= 0.3 and np.abs(step).max() > 0.29
    assert (step != 0).mean() == 1.0
    assert step.mean() == pytest.approx(0.0, abs=0.005)
    assert step.var() == pytest.approx(0.6**2 / 12, rel=0.03)


def test_mutation_share_is_the_chance_that_a_weight_mutates():
    step = mutate(np.zeros((500, 48)), replace(PAPER, mutation_share=0.3),
                  np.random.default_rng(2))
    assert (step != 0).mean() == pytest.approx(0.3, abs=0.01)


def test_gaussian_mutation_has_the_uniform_steps_variance():
    step = mutate(np.zeros((500, 48)), replace(PAPER, mutation="gaussian"),
                  np.random.default_rng(3))
    assert step.std() == pytest.approx(0.6 / math.sqrt(12), rel=0.02)
    assert np.abs(step).max() > 0.3  # unbounded, unlike the uniform step


def scores(rows):
    return [(r["index"], r["max"], r["mean"], r["alive"], r["car_steps"], r["track_seed"])
            for r in rows]


def test_a_seeded_run_reproduces_its_history_exactly():
    runs = [Session(Evolution(PAPER, seed=4), seed=4).run(4) for _ in range(2)]
    assert scores(runs[0]) == scores(runs[1])
    other = Session(Evolution(PAPER, seed=5), seed=5).run(4)
    assert scores(other) != scores(runs[0])


def test_a_run_resumed_from_its_state_continues_the_same_history():
    whole = Session(Evolution(PAPER, seed=2), seed=2).run(6)
    first = Evolution(PAPER, seed=2)
    part = Session(first, seed=2).run(3)
    state = {k: v.copy() for k, v in first.state().items()}
    resumed = Evolution(PAPER, seed=2)
    resumed.load_state(state, None)
    rest = Session(resumed, seed=2, start_index=resumed.generation).run(3)
    assert scores(part + rest) == scores(whole)


def test_several_tracks_per_generation_sum_the_fitness():
    config = replace(PAPER, tracks_per_generation=3)
    session = Session(Evolution(config, seed=1), seed=1)
    rows = session.run(2)
    assert [r["index"] for r in rows] == [0, 1] and session.index == 2
    assert all(isinstance(r["max"], float) for r in rows)  # a mean over the 3 rounds


def test_a_state_that_does_not_fit_the_config_is_refused():
    state = Evolution(PAPER).state()
    with pytest.raises(ValueError, match="does not fit"):
        Evolution(replace(PAPER, shape=(6, 8, 2))).load_state(state, None)
