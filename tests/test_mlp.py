"""The batched population of networks equals each network run on its own."""

import numpy as np
import pytest

from racer.agents import mlp
from racer.agents.mlp import HIDDEN, MLPPopulation, genome_size


def single_forward(genome, shape, biases, hidden, x):
    """One network, one observation, by plain loops over the genome's layout."""
    offset, h = 0, np.asarray(x, dtype=np.float64)
    layers = list(zip(shape[:-1], shape[1:], strict=True))
    for i, (a, b) in enumerate(layers):
        w = genome[offset:offset + a * b].reshape(a, b)
        offset += a * b
        h = h @ w
        if biases:
            h = h + genome[offset:offset + b]
            offset += b
        if i < len(layers) - 1:
            h = {"linear": h, "tanh": np.tanh(h), "relu": np.maximum(h, 0),
                 "sigmoid": 1 / (1 + np.exp(-h))}[hidden]
    return 1 / (1 + np.exp(-h))


@pytest.mark.parametrize("hidden", HIDDEN)
@pytest.mark.parametrize("shape,biases", [((6, 4, 4, 2), False), ((6, 8, 2), True),
                                          ((6, 16, 16, 16, 2), True)])
def test_batched_forward_equals_each_networks_own(shape, biases, hidden):
    rng = np.random.default_rng(1)
    population = MLPPopulation.random(rng, 40, shape, biases=biases, hidden=hidden)
    obs = rng.random((40, 6)).astype(np.float32)
    batched, reference = population.forward(obs), population.forward_numpy(obs)
    for i in range(40):
        own = single_forward(population.genomes[i], shape, biases, hidden, obs[i])
        np.testing.assert_allclose(batched[i], own, rtol=0, atol=1e-12)
        np.testing.assert_allclose(reference[i], own, rtol=0, atol=1e-12)


def test_actions_map_sigmoid_outputs_to_steer_and_throttle():
    rng = np.random.default_rng(2)
    population = MLPPopulation.random(rng, 10)
    obs = rng.random((10, 6))
    out, actions = population.forward(obs), population.act(obs)
    np.testing.assert_allclose(actions[:, 0], 2 * out[:, 0] - 1, atol=1e-15)
    np.testing.assert_allclose(actions[:, 1], out[:, 1], atol=1e-15)
    assert (np.abs(actions[:, 0]) < 1).all() and ((actions[:, 1] > 0) & (actions[:, 1] < 1)).all()


def test_random_weights_are_uniform_in_the_scale():
    population = MLPPopulation.random(np.random.default_rng(3), 200, scale=0.5)
    assert population.genomes.shape == (200, genome_size((6, 4, 4, 2), False)) == (200, 48)
    assert population.genomes.min() >= -0.5 and population.genomes.max() <= 0.5
    assert abs(population.genomes.mean()) < 0.02


def test_genomes_that_do_not_fit_the_shape_are_refused():
    with pytest.raises(ValueError, match="do not fit"):
        MLPPopulation(np.zeros((4, 47)))


KERNEL_SHAPES = [((6, 4, 4, 2), False), ((6, 4, 4, 2), True), ((6, 8, 2), True),
                 ((6, 16, 16, 16, 2), True), ((6, 5, 3, 2), False), ((6, 2), False)]


@pytest.mark.skipif(not mlp.NUMBA, reason="the compiled kernels need numba")
@pytest.mark.parametrize("hidden", HIDDEN)
@pytest.mark.parametrize("shape,biases", KERNEL_SHAPES)
def test_the_shape_kernels_equal_the_generic_loop_bit_for_bit(shape, biases, hidden):
    rng = np.random.default_rng(7)
    population = MLPPopulation.random(rng, 64, shape, scale=2.0, biases=biases, hidden=hidden)
    sizes = np.array(shape, dtype=np.int64)
    for dtype, order in ((np.float32, "C"), (np.float64, "C"), (np.float32, "F")):
        obs = np.asarray(rng.random((64, 6)), dtype=dtype, order=order)
        for as_actions in (False, True):
            generic = np.empty((64, shape[-1]))
            mlp._forward(population.genomes, sizes, biases, HIDDEN.index(hidden), obs, generic,
                         as_actions)
            ours = population.act(obs) if as_actions else population.forward(obs)
            assert ours.tobytes() == generic.tobytes()
    with np.errstate(over="ignore"):  # exp of a large sum: a sigmoid of 0, as in the loops
        reference = population.forward_numpy(obs)
    np.testing.assert_allclose(population.forward(obs), reference, rtol=0, atol=1e-12)


@pytest.mark.parametrize("shape,biases", KERNEL_SHAPES)
def test_live_rows_act_as_all_rows_and_the_others_get_zeros(shape, biases, monkeypatch):
    rng = np.random.default_rng(8)
    population = MLPPopulation.random(rng, 50, shape, biases=biases)
    obs = rng.random((50, 6)).astype(np.float32)
    live = rng.random(50) < 0.6
    for numba_on in (mlp.NUMBA, False):  # the kernels, then the numpy path
        monkeypatch.setattr(mlp, "NUMBA", numba_on)
        every = population.act(obs)
        some = population.act(obs, live)
        assert some[live].tobytes() == every[live].tobytes()
        assert (some[~live] == 0.0).all()
        assert population.act(obs, np.ones(50, bool)).tobytes() == every.tobytes()


def test_a_live_mask_of_the_wrong_shape_or_type_is_refused():
    population = MLPPopulation.random(np.random.default_rng(9), 5)
    obs = np.zeros((5, 6))
    for bad in (np.ones(4, bool), np.ones(5), np.ones((5, 1), bool)):
        with pytest.raises(ValueError, match="live"):
            population.act(obs, bad)
