"""Replay memory: the uniform ring buffer, the sum tree, and proportional prioritized replay."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.agents.replay import Batch, PrioritizedReplayBuffer, ReplayBuffer
from racer.agents.sumtree import SumTree
from racer.car.fast import AVAILABLE as NUMBA

try:
    from scipy.stats import chisquare
except ImportError:  # scipy is not a dependency of racer
    chisquare = None

# the 0.999 quantile of the chi-square distribution with 7 degrees of freedom (8 items):
# scipy.stats.chi2.ppf(0.999, 7) = 24.322
CHI2_999_DF7 = 24.322


def rows(ids: np.ndarray) -> tuple[np.ndarray, ...]:
    """Transitions whose every field is a function of a row id, so a row is recognisable:
    obs (n, 6), actions (n, 2), rewards (n,), next_obs (n, 6), dones (n,)."""
    ids = np.asarray(ids, dtype=np.float32)
    obs = ids[:, None] + np.arange(6, dtype=np.float32) * 0.125
    actions = -ids[:, None] - np.array([0.25, 0.5], dtype=np.float32)
    rewards = 2 * ids + 0.5
    next_obs = obs + 1000
    dones = (ids % 3 == 0).astype(np.float32)
    return obs, actions, rewards, next_obs, dones


def assert_rows_consistent(batch: Batch) -> np.ndarray:
    """Every sampled row is a whole row that was added; returns the rows' ids (B,)."""
    ids = batch.obs[:, 0]
    for got, want in zip((batch.obs, batch.actions, batch.rewards, batch.next_obs,
                          batch.dones), rows(ids), strict=True):
        np.testing.assert_array_equal(got, want)
    return ids


def chi_square(counts: np.ndarray, probabilities: np.ndarray) -> float:
    """Pearson's goodness-of-fit statistic of `counts` (K,) against `probabilities` (K,)."""
    expected = counts.sum() * probabilities
    if chisquare is not None:
        return float(chisquare(counts, expected).statistic)
    return float(((counts - expected) ** 2 / expected).sum())


def sample_counts(buffer: PrioritizedReplayBuffer, draws: int, batch: int = 500) -> np.ndarray:
    counts = np.zeros(len(buffer), dtype=np.int64)
    for _ in range(draws // batch):
        counts += np.bincount(buffer.sample(batch).indices, minlength=len(buffer))
    return counts


# --- uniform buffer ---------------------------------------------------------------------------


def test_chunks_wrap_around_and_newest_overwrite_oldest():
    buffer = ReplayBuffer(10)
    start = 0
    for n in (3, 4, 5, 7):  # 19 rows: the ring wraps once
        buffer.add(*rows(np.arange(start, start + n)))
        start += n
        assert len(buffer) == min(start, 10)
    assert len(buffer) == 10
    assert buffer.position == 19 % 10
    # slot j holds the newest id that is j mod 10: ids 9..18 survive, 0..8 are gone
    np.testing.assert_array_equal(buffer.obs[:, 0], [10, 11, 12, 13, 14, 15, 16, 17, 18, 9])
    np.testing.assert_array_equal(buffer.rewards, 2 * buffer.obs[:, 0] + 0.5)


def test_a_chunk_longer_than_capacity_equals_adding_one_row_at_a_time():
    at_once, one_by_one = ReplayBuffer(10), ReplayBuffer(10)
    at_once.add(*rows(np.arange(7)))
    one_by_one.add(*rows(np.arange(7)))
    at_once.add(*rows(np.arange(7, 32)))
    for i in range(7, 32):
        one_by_one.add(*rows([i]))
    assert len(at_once) == 10 and at_once.position == one_by_one.position
    for field in ("obs", "actions", "rewards", "next_obs", "dones"):
        np.testing.assert_array_equal(getattr(at_once, field), getattr(one_by_one, field))
    assert set(at_once.obs[:, 0]) == set(range(22, 32))


def test_uniform_sample_shapes_dtypes_and_whole_rows():
    buffer = ReplayBuffer(50, seed=3)
    buffer.add(*rows(np.arange(80)))  # ids 30..79 remain
    batch = buffer.sample(256)
    assert batch.obs.shape == (256, 6) and batch.next_obs.shape == (256, 6)
    assert batch.actions.shape == (256, 2)
    assert batch.rewards.shape == batch.dones.shape == batch.weights.shape == (256,)
    for array in (batch.obs, batch.actions, batch.rewards, batch.next_obs, batch.dones,
                  batch.weights):
        assert array.dtype == np.float32
    assert batch.indices.dtype == np.int64
    np.testing.assert_array_equal(batch.weights, 1.0)
    ids = assert_rows_consistent(batch)
    assert ids.min() >= 30 and ids.max() <= 79
    np.testing.assert_array_equal(buffer.obs[batch.indices], batch.obs)


def test_uniform_sample_only_reads_filled_rows():
    buffer = ReplayBuffer(1000)
    buffer.add(*rows(np.arange(5)))
    assert buffer.sample(2000).indices.max() < 5
    buffer.update_priorities(np.arange(5), np.ones(5))  # a no-op for uniform replay


def test_add_checks_shapes_and_sampling_an_empty_buffer_fails():
    buffer = ReplayBuffer(10)
    with pytest.raises(ValueError):
        buffer.sample(4)
    obs, actions, rewards, next_obs, dones = rows(np.arange(3))
    with pytest.raises(ValueError, match="actions"):
        buffer.add(obs, actions[:, :1], rewards, next_obs, dones)
    with pytest.raises(ValueError, match="obs"):
        buffer.add(obs[:2], actions, rewards, next_obs, dones)
    buffer.add(obs, actions, rewards, next_obs, dones.astype(bool))  # bool dones are fine
    np.testing.assert_array_equal(buffer.dones[:3], [1.0, 0.0, 0.0])


def test_million_transitions_fit_in_100_mb():
    assert ReplayBuffer(1_000_000).nbytes < 100e6
    prioritized = PrioritizedReplayBuffer(1_000_000)
    assert prioritized.nbytes < 100e6
    assert prioritized.nbytes >= 1_000_000 * 16 * 4 + 2 * 2**20 * 8  # arrays plus the tree


# --- sum tree -----------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(capacity=st.integers(1, 300), seed=st.integers(0, 2**32 - 1), compiled=st.booleans())
def test_sum_tree_total_and_find_match_the_leaves(capacity, seed, compiled):
    rng = np.random.default_rng(seed)
    tree = SumTree(capacity, compiled)
    leaves = np.zeros(capacity)
    for _ in range(4):
        # integer values keep every sum exact; repeated indices in one call: the last wins
        indices = rng.integers(0, capacity, size=rng.integers(1, 2 * capacity + 2))
        values = rng.integers(0, 6, size=len(indices)).astype(np.float64)
        tree.set(indices, values)
        for i, v in zip(indices, values, strict=True):
            leaves[i] = v
        assert tree.total == leaves.sum()
        np.testing.assert_array_equal(tree.get(np.arange(capacity)), leaves)
        if leaves.sum() == 0:
            continue
        cumsum = np.cumsum(leaves)
        boundaries = cumsum[cumsum < cumsum[-1]]  # each leaf's range starts exactly here
        prefix = np.concatenate([rng.random(200) * cumsum[-1], boundaries, [0.0]])
        np.testing.assert_array_equal(tree.find(prefix),
                                      np.searchsorted(cumsum, prefix, side="right"))


@pytest.mark.parametrize("compiled", [True, False])
def test_sum_tree_float_values_find_lands_in_the_range_of_each_sum(compiled):
    rng = np.random.default_rng(1)
    tree = SumTree(1000, compiled)
    values = rng.random(1000) ** 4
    values[rng.random(1000) < 0.2] = 0.0  # empty leaves in between are never found
    tree.set(np.arange(1000), values)
    assert tree.total == pytest.approx(values.sum(), rel=1e-12)
    prefix = rng.random(100_000) * tree.total
    found = tree.find(prefix)
    cumsum = np.cumsum(values)
    assert np.all(values[found] > 0)
    assert np.all(cumsum[found] - values[found] <= prefix + 1e-9)
    assert np.all(prefix < cumsum[found] + 1e-9)


@pytest.mark.skipif(not NUMBA, reason="numba is off: only numpy's path")
def test_the_compiled_sum_tree_is_numpys_bit_for_bit():
    """Float priorities with repeated indices, sets and finds interleaved (rounding carries
    some sums onto empty leaves, the guarded descent's case): the same tree, the same leaves."""
    rng = np.random.default_rng(2)
    trees = [SumTree(5000, compiled) for compiled in (True, False)]
    for step in range(30):
        indices = rng.integers(0, 5000, 600)
        values = rng.random(600) ** 6 * (rng.random(600) < 0.7)
        for tree in trees:
            tree.set(indices, values)
        assert np.array_equal(trees[0].tree, trees[1].tree), step
        prefix = np.concatenate([rng.random(512) * trees[0].total, [trees[0].total] * 3])
        assert np.array_equal(trees[0].find(prefix), trees[1].find(prefix)), step


@pytest.mark.parametrize("compiled", [True, False])
def test_sum_tree_sum_at_total_gives_the_last_nonempty_leaf(compiled):
    tree = SumTree(4, compiled)
    tree.set(np.arange(4), np.array([1.0, 2.0, 0.0, 0.0]))
    np.testing.assert_array_equal(tree.find(np.array([0.0, 0.999, 1.0, 2.999, 3.0, 5.0])),
                                  [0, 0, 1, 1, 1, 1])


def test_sum_tree_rejects_bad_input():
    tree = SumTree(8)
    with pytest.raises(IndexError):
        tree.set(np.array([8]), np.array([1.0]))
    with pytest.raises(ValueError):
        tree.set(np.array([0]), np.array([-1.0]))
    with pytest.raises(ValueError):
        tree.set(np.array([0]), np.array([np.nan]))


# --- prioritized buffer -------------------------------------------------------------------------


def prioritized(td_errors: np.ndarray, **kwargs) -> PrioritizedReplayBuffer:
    """A buffer holding len(td_errors) rows whose priorities come from `td_errors`."""
    buffer = PrioritizedReplayBuffer(len(td_errors), **kwargs)
    buffer.add(*rows(np.arange(len(td_errors))))
    buffer.update_priorities(np.arange(len(td_errors)), td_errors)
    return buffer


def test_sample_frequencies_follow_the_priorities_and_follow_updates():
    td = np.array([0.1, 0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 5.0])
    buffer = prioritized(td, seed=0)
    p = (np.abs(td) + buffer.epsilon) ** buffer.alpha
    old = p / p.sum()
    counts = sample_counts(buffer, 50_000)
    # stratified draws spread more evenly than independent ones, so the statistic runs
    # smaller than the chi-square law says: the test only errs on the safe side
    assert chi_square(counts, old) < CHI2_999_DF7

    buffer.update_priorities(np.arange(8), td[::-1])  # reverse the order of priority
    new = old[::-1]
    counts = sample_counts(buffer, 50_000)
    assert chi_square(counts, new) < CHI2_999_DF7
    assert chi_square(counts, old) > 100 * CHI2_999_DF7
    assert counts[0] > counts[7]


def test_stratified_sampling_draws_each_equal_item_once():
    buffer = prioritized(np.ones(512))
    np.testing.assert_array_equal(np.sort(buffer.sample(512).indices), np.arange(512))


def test_prioritized_sample_rows_are_whole_rows_and_filled():
    buffer = PrioritizedReplayBuffer(1000, seed=5)
    buffer.add(*rows(np.arange(37)))
    batch = buffer.sample(512)
    assert batch.indices.max() < 37
    assert batch.weights.dtype == np.float32 and batch.indices.dtype == np.int64
    ids = assert_rows_consistent(batch)
    np.testing.assert_array_equal(ids, batch.indices)


def test_priorities_are_abs_td_plus_epsilon_to_the_alpha():
    buffer = PrioritizedReplayBuffer(16, alpha=0.7, epsilon=1e-3)
    buffer.add(*rows(np.arange(6)))
    td = np.array([-2.0, 0.0, 0.5, -0.25, 3.0, 1e-9])
    buffer.update_priorities(np.arange(6), td)
    np.testing.assert_allclose(buffer.priorities(np.arange(6)), (np.abs(td) + 1e-3) ** 0.7,
                               rtol=1e-12)
    assert buffer.tree.total == pytest.approx(((np.abs(td) + 1e-3) ** 0.7).sum(), rel=1e-12)


def test_a_row_updated_twice_in_one_call_keeps_its_last_td_error():
    buffer = PrioritizedReplayBuffer(8)
    buffer.add(*rows(np.arange(8)))
    buffer.update_priorities(np.array([2, 5, 2, 2]), np.array([4.0, 1.0, 9.0, 0.5]))
    p = buffer.priorities(np.arange(8))
    assert p[2] == pytest.approx((0.5 + buffer.epsilon) ** buffer.alpha)
    assert p[5] == pytest.approx((1.0 + buffer.epsilon) ** buffer.alpha)
    assert buffer.tree.total == pytest.approx(p.sum())


def test_new_transitions_enter_with_the_largest_priority_seen():
    buffer = PrioritizedReplayBuffer(6)
    buffer.add(*rows(np.arange(4)))
    np.testing.assert_array_equal(buffer.priorities(np.arange(4)), 1.0)  # 1.0 at first
    buffer.update_priorities(np.arange(4), np.array([0.1, 7.0, 0.2, 0.3]))
    top = (7.0 + buffer.epsilon) ** buffer.alpha
    buffer.update_priorities(np.array([1]), np.array([0.0]))  # the maximum stays the maximum
    buffer.add(*rows(np.arange(4, 8)))  # rows 4, 5 and, wrapping, 0 and 1 (overwritten)
    np.testing.assert_allclose(buffer.priorities(np.array([4, 5, 0, 1])), top)
    assert buffer.priorities(np.array([2]))[0] == pytest.approx((0.2 + buffer.epsilon) ** 0.6)
    assert buffer.tree.total == pytest.approx(buffer.priorities(np.arange(6)).sum())


def expected_weights(buffer: PrioritizedReplayBuffer, indices: np.ndarray,
                     beta: float) -> np.ndarray:
    p = buffer.priorities(np.arange(len(buffer)))
    w = (len(buffer) * p[indices] / p.sum()) ** -beta
    return w / w.max()


def test_importance_weights_follow_the_formula():
    rng = np.random.default_rng(2)
    buffer = prioritized(rng.standard_normal(300) * 3, beta=0.4, beta_steps=10, seed=2)
    for _ in range(12):  # beta goes 0.4, 0.46, ..., 1.0, 1.0
        beta = buffer.beta
        batch = buffer.sample(64)
        np.testing.assert_allclose(batch.weights, expected_weights(buffer, batch.indices, beta),
                                   rtol=1e-6, atol=1e-6)
        assert batch.weights.max() == 1.0


def test_beta_anneals_linearly_from_04_to_1():
    buffer = prioritized(np.ones(4), beta=0.4, beta_final=1.0, beta_steps=10)
    assert buffer.beta == pytest.approx(0.4)
    for _ in range(5):
        buffer.sample(2)
    assert buffer.beta == pytest.approx(0.7)
    for _ in range(5):
        buffer.sample(2)
    assert buffer.beta == pytest.approx(1.0)
    for _ in range(20):
        buffer.sample(2)
    assert buffer.beta == pytest.approx(1.0)


def test_update_priorities_rejects_nan_and_unfilled_rows():
    buffer = PrioritizedReplayBuffer(8)
    buffer.add(*rows(np.arange(3)))
    with pytest.raises(ValueError):
        buffer.update_priorities(np.array([0]), np.array([np.nan]))
    with pytest.raises(IndexError):
        buffer.update_priorities(np.array([5]), np.array([1.0]))
    with pytest.raises(ValueError):
        buffer.update_priorities(np.array([0, 1]), np.array([1.0]))


# --- saving with a model --------------------------------------------------------------------


def saved_and_loaded(state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Through an .npz without pickle, as a model file would carry it."""
    file = io.BytesIO()
    np.savez(file, **state)
    file.seek(0)
    with np.load(file, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def assert_same_batch(a: Batch, b: Batch) -> None:
    for field in ("obs", "actions", "rewards", "next_obs", "dones", "indices", "weights"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


@pytest.mark.parametrize("kind", [ReplayBuffer, PrioritizedReplayBuffer])
def test_state_dict_round_trip_samples_the_same_batches(kind):
    rng = np.random.default_rng(4)
    buffer = kind(100, seed=4)
    buffer.add(*rows(np.arange(130)))  # wrapped
    for _ in range(3):
        batch = buffer.sample(32)
        buffer.update_priorities(batch.indices, rng.standard_normal(32))
    restored = kind(100, seed=99)
    restored.load_state_dict(saved_and_loaded(buffer.state_dict()))
    assert len(restored) == len(buffer) and restored.position == buffer.position
    for _ in range(3):
        assert_same_batch(restored.sample(32), buffer.sample(32))
    if kind is PrioritizedReplayBuffer:
        assert restored.beta == buffer.beta
        assert restored.tree.total == pytest.approx(buffer.tree.total, rel=1e-12)
    restored.add(*rows(np.arange(130, 140)))
    buffer.add(*rows(np.arange(130, 140)))
    assert_same_batch(restored.sample(32), buffer.sample(32))


def test_state_dict_of_another_capacity_is_refused():
    buffer = ReplayBuffer(10)
    buffer.add(*rows(np.arange(4)))
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(20).load_state_dict(buffer.state_dict())
