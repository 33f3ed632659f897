"""What the network panel is shown of a brain (racer.agents.inspect): the activations are
the brain's own computation, so the last layer gives the very actions the brain drives
with; TD3's critics' values are the learner's; the EA's lineage names real parents."""

from dataclasses import replace

import numpy as np
import pytest

from racer.agents.evolution import Evolution
from racer.agents.inspect import lineage, network_of, q_values
from racer.agents.mlp import MLPPopulation
from racer.agents.network import NetworkBrain
from racer.agents.pursuit import PursuitBrain
from racer.config import EvolutionConfig, TD3Config
from racer.training import Session

OBS = np.random.default_rng(7).random((8, 6), dtype=np.float32)


def small_ea(**changes) -> Evolution:
    return Evolution(replace(EvolutionConfig(population=8, tracks_per_generation=1),
                             **changes), seed=3)


@pytest.mark.parametrize("hidden", ["linear", "tanh", "relu", "sigmoid"])
@pytest.mark.parametrize("biases", [False, True])
def test_the_ea_view_of_each_car_ends_in_that_cars_actions(hidden, biases):
    brain = small_ea(hidden=hidden, biases=biases, shape=(6, 5, 3, 2))
    actions = brain.act(OBS)
    for car in range(brain.n_cars):
        view = network_of(brain, car, OBS[car])
        assert view.sizes == (6, 5, 3, 2)
        assert [w.shape for w in view.weights] == [(6, 5), (5, 3), (3, 2)]
        assert all((b is not None) == biases for b in view.biases)
        np.testing.assert_allclose(view.activations[0], OBS[car])
        np.testing.assert_allclose(view.outputs, actions[car], rtol=0, atol=1e-12)
        sigmoid = view.activations[-1]
        np.testing.assert_allclose([2 * sigmoid[0] - 1, sigmoid[1]], actions[car], atol=1e-12)


def test_the_ea_view_reads_the_cars_own_genome():
    brain = small_ea()
    w0 = network_of(brain, 2, OBS[2]).weights[0]
    np.testing.assert_array_equal(w0.ravel(), brain.population.genomes[2, :24])
    assert not np.array_equal(w0, network_of(brain, 3, OBS[3]).weights[0])


def test_a_saved_ea_model_driving_many_cars_shows_its_one_network():
    rng = np.random.default_rng(0)
    brain = NetworkBrain(MLPPopulation.random(rng, 1, hidden="tanh", biases=True), n_cars=4)
    actions = brain.act(OBS[:4])
    for car in range(4):
        np.testing.assert_allclose(network_of(brain, car, OBS[car]).outputs, actions[car],
                                   atol=1e-12)


def test_brains_without_a_network_show_none():
    brain = PursuitBrain(1)
    assert network_of(brain, 0, OBS[0]) is None
    assert q_values(brain, OBS[0]) is None and lineage(brain, 0) is None
    assert q_values(small_ea(), OBS[0]) is None


def quiet_td3(**changes):
    """A TD3Brain whose exploration noise is zero, so that it drives its actor's actions."""
    from racer.agents.td3 import TD3Brain

    config = replace(TD3Config(), cars=8, warmup=0, noise="gaussian", ou_sigma=0.0,
                     **changes)
    return TD3Brain(config, seed=1)


def test_the_td3_view_is_the_actor_and_ends_in_the_brains_actions():
    brain = quiet_td3()
    actions = brain.act(OBS)
    hidden = brain.config.actor_hidden
    for car in range(brain.n_cars):
        view = network_of(brain, car, OBS[car])
        assert view.sizes == (6, *hidden, 2)
        assert all(a.min() >= 0 for a in view.activations[1:-1])  # ReLU
        np.testing.assert_allclose(view.outputs, actions[car], rtol=0, atol=1e-6)
        np.testing.assert_allclose(view.activations[-1], brain.learner.act(OBS)[car],
                                   atol=1e-6)  # tanh space


def test_a_saved_actor_view_ends_in_its_actions():
    from racer.agents.td3 import ActorBrain

    brain = quiet_td3(actor_hidden=(40, 12))
    driver = brain.driver()
    assert isinstance(driver, ActorBrain)
    actions = ActorBrain(driver.actor, driver.params, n_cars=8).act(OBS)
    for car in range(8):
        view = network_of(driver, car, OBS[car])
        assert view.sizes == (6, 40, 12, 2)
        np.testing.assert_allclose(view.outputs, actions[car], atol=1e-6)


def critic_by_hand(brain, k: int, obs: np.ndarray, tanh_action: np.ndarray) -> float:
    x = np.concatenate([obs, tanh_action]).astype(np.float32)[None, :]
    return float(brain.learner.critics.nets[k].forward(x)[0, 0])


def test_q_values_are_the_critics_of_the_action_in_tanh_space():
    brain = quiet_td3()
    car_actions = brain.act(OBS)
    tanh_actions = brain._last  # what the memory stores and the critics learned on
    for car in range(3):
        q1, q2 = q_values(brain, OBS[car], car_actions[car])
        assert q1 == pytest.approx(critic_by_hand(brain, 0, OBS[car], tanh_actions[car]),
                                   abs=1e-6)
        assert q2 == pytest.approx(critic_by_hand(brain, 1, OBS[car], tanh_actions[car]),
                                   abs=1e-6)
        assert q1 != q2
        # without an action: the actor's own, which (no noise) is the one it drove
        assert q_values(brain, OBS[car]) == pytest.approx((q1, q2), abs=1e-6)
    assert q_values(brain, OBS[0], [0.0, 1.0])[0] == pytest.approx(
        critic_by_hand(brain, 0, OBS[0], np.array([0.0, 1.0])), abs=1e-6)  # full throttle


def test_ddpg_has_one_q_value_and_a_saved_actor_none():
    from racer.agents.td3 import TD3Brain

    brain = TD3Brain(replace(TD3Config(), cars=2, warmup=0).as_ddpg(), seed=0)
    q1, q2 = q_values(brain, OBS[0])
    assert q2 is None
    tanh_action = np.tanh(brain.learner.actor.nets[0].forward(OBS[:1]))[0]
    assert q1 == pytest.approx(critic_by_hand(brain, 0, OBS[0], tanh_action), abs=1e-6)
    assert q_values(brain.driver(), OBS[0]) is None


@pytest.mark.parametrize("elitism", [True, False])
def test_lineage_after_one_generation_names_parents_that_raced_before(elitism):
    brain = small_ea(elitism=elitism, mutation_rate=0.2)
    first = lineage(brain, 0)
    assert first["generation"] == 0 and first["parents"] == [] and not first["kept"]
    before = brain.population.genomes.copy()
    session = Session(brain, seed=3, max_ticks=60)
    session.run(1)
    fitness = np.array(session.history.last["max"])  # the best car's checkpoints
    for car in range(brain.n_cars):
        info = lineage(brain, car)
        assert info["generation"] == 1 and len(info["parents"]) == 1
        (parent,) = info["parents"]
        assert 0 <= parent < brain.n_cars
        step = np.abs(brain.population.genomes[car] - before[parent])
        if info["kept"]:
            assert elitism and car < 3 and step.max() == 0
        else:
            assert 0 < step.max() <= 0.1  # a mutated copy: up to rate / 2 a weight
        assert info["parent_fitness"] == [float(brain.parent_fitness[parent])]
    best = lineage(brain, 0)
    assert best["parent_fitness"][0] == fitness  # the first child copies the best car
    parents = {p for c in range(8) for p in lineage(brain, c)["parents"]}
    assert len(parents) == 3  # the three best of the generation before, and no other
    others = np.delete(brain.parent_fitness, sorted(parents))
    assert min(brain.parent_fitness[sorted(parents)]) >= others.max()


def test_fitness_so_far_counts_the_rounds_finished_and_the_one_racing_now():
    brain = small_ea(tracks_per_generation=3)
    session = Session(brain, seed=3, max_ticks=40)
    finished = np.zeros(8)
    while brain.generation == 0:
        races = len(session.races)
        session.tick()
        if brain.generation == 0:
            if len(session.races) > races:  # a round just ended: counted once, not twice
                finished += session.world.score
                np.testing.assert_array_equal(brain.fitness_so_far(), finished)
            else:
                np.testing.assert_array_equal(brain.fitness_so_far(),
                                              finished + session.world.score)
    assert len(session.races) == 3 and finished.min() >= 1  # the spawn's checkpoint counts
    np.testing.assert_array_equal(brain.parent_fitness, finished + session.world.score)
    assert lineage(brain, 0)["fitness_so_far"] == 0  # the new generation has not raced


def test_a_resumed_population_has_no_known_parents():
    brain = small_ea()
    Session(brain, seed=3, max_ticks=30).run(1)
    resumed = small_ea()
    resumed.load_state(brain.state(), None)
    info = lineage(resumed, 5)
    assert info["generation"] == 1 and info["parents"] == [] and info["parent_fitness"] == []
