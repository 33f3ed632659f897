"""TD3.update() as a whole is the torch reference's update (tests/td3_torch_reference.py):
on the same weights, batches and smoothing noise, six updates (three policy-delay cycles)
leave the same critic losses, critics, actor, targets and, with prioritized replay, the
same priorities, everywhere in memory.

tests/test_backprop.py holds the pieces (gradients, Adam) to torch; this holds what they
make together: the loss scale, the importance weights, priorities from Q1's error alone,
the policy delay, the smoothing noise and its clips, Polyak's tau.

The reference computes in float64. The learner runs twice:
- in float64 (its arrays swapped for float64 copies, its code unchanged), to 1e-9
  relative: rounding alone is 1e-16 (measured: weights, losses and TD errors at most 5e-16
  apart over the six updates), so 1e-9 leaves no room for a wrong constant, weight, delay
  or clip to hide in;
- as it trains, in float32, to 1e-6 absolute (1e-5 relative) on weights of up to 1.4 that
  Adam moves by about lr = 1e-3 a step: float32's spacing there is 1.2e-7 (measured: weights
  at most 1.8e-7 apart, TD errors 2e-7, losses 4e-8 relative).
The config's constants are binary fractions near the defaults (gamma 127/128, tau 1/128,
target noise 1/4, tanh penalty 1/128, batch 64): float32 holds them exactly, so the
learner's float32 casts of them (np.float32(gamma), ...) are no rounding of their own.
"""

import copy
from dataclasses import replace

import numpy as np
import pytest
import torch
from td3_torch_reference import ReferenceTD3, group_params

from racer.agents.backprop import Adam, Group
from racer.agents.learner import TD3
from racer.config import TD3Config

CONFIG = replace(TD3Config(), batch_size=64, memory=1000, actor_lr=1e-3, critic_lr=1e-3,
                 gamma=0.9921875, tau=0.0078125, target_noise=0.25, target_noise_clip=0.5,
                 tanh_penalty=0.0078125, policy_delay=2, per_alpha=0.6, per_beta=0.4,
                 per_beta_steps=10)
UPDATES = 6
TOLERANCE = {"float64": {"rtol": 1e-9, "atol": 1e-12}, "float32": {"rtol": 1e-5, "atol": 1e-6}}


def in_float64(learner: TD3) -> TD3:
    """The learner with float64 networks and optimizers, before its first update."""
    for name in ("actor", "critics", "actor_target", "critics_target"):
        group = getattr(learner, name)
        setattr(learner, name, Group(group.k, group.sizes, group.params.astype(np.float64)))
    learner.actor_adam = Adam(learner.actor.params, learner.config.actor_lr)
    learner.critic_adam = Adam(learner.critics.params, learner.config.critic_lr)
    learner._actor_grad, (learner._actor_grad_layers,) = learner.actor.gradients()
    learner._critic_grad, learner._critic_grad_layers = learner.critics.gradients()
    return learner


def filled(learner: TD3, n: int = 500, seed: int = 7) -> TD3:
    """n random transitions, a fifth of them crashes; prioritized: random priorities too,
    so that the first batch's importance weights are not all 1."""
    rng = np.random.default_rng(seed)
    learner.memory.add(rng.random((n, 6)), rng.uniform(-1, 1, (n, 2)),
                       rng.standard_normal(n), rng.random((n, 6)), rng.random(n) < 0.2)
    learner.memory.update_priorities(np.arange(n), rng.exponential(1.0, n))
    return learner


def saturated(learner: TD3, gain: float = 8.0) -> TD3:
    """The actor's last weights, and its target's, times gain: on some states |mu'(s')| is
    above 0.5, where the smoothed target action may leave [-1, 1] and be clipped."""
    learner.actor.nets[0].layers[-1][0][:] *= gain
    learner.actor_target.params[:] = learner.actor.params
    return learner


def td_errors(priorities: np.ndarray, c: TD3Config) -> np.ndarray:
    """|delta| of priorities p = (|delta| + epsilon) ** alpha. Priorities are compared as
    these: p is steep near delta = 0 (dp/d|delta| = 24 at 1e-4), where it would magnify a
    float32 TD error's rounding past any tolerance that float32 justifies."""
    return priorities ** (1 / c.per_alpha) - c.per_epsilon


@pytest.fixture
def one_thread():
    """Small networks: torch's threads cost more than they bring (racer.agents.registry
    says so too): on a busy two-core machine one layer's forward and backward took 20 ms
    with them, 0.3 ms on one thread."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("prioritized", [False, True], ids=["uniform", "prioritized"])
def test_td3_updates_as_the_torch_reference_does(prioritized, dtype, monkeypatch, one_thread):
    learner = TD3(replace(CONFIG, prioritized=prioritized), seed=3)
    learner = saturated(filled(in_float64(learner) if dtype == "float64" else learner))
    tolerance, c, memory = TOLERANCE[dtype], learner.config, learner.memory
    reference = ReferenceTD3(learner)  # the same weights
    # the same noise: the learner draws N(0, 1) as one float32 (B, 2) array an update from
    # its generator; a copy of that generator gives the reference the same draws
    noise_rng = copy.deepcopy(learner.rng)
    batches = []  # the same batch: the learner's own draw from its memory, recorded
    sample = memory.sample
    monkeypatch.setattr(memory, "sample", lambda n: batches.append(sample(n)) or batches[-1])
    rows = np.arange(len(memory))
    if prioritized:
        priorities = memory.priorities(rows)  # the reference's copy of them
    # some mu'(s') within the noise's clip of +-1: the clip of mu'(s') + noise to [-1, 1] acts
    next_actions = learner.act_target(memory.next_obs[:len(memory)])
    assert (np.abs(next_actions) > 1 - c.target_noise_clip).mean() > 0.1
    clipped = 0

    for _ in range(UPDATES):
        if prioritized:  # what this update's sample draws by, and its beta
            drawn_by, beta = memory.priorities(rows), memory.beta
        loss = learner.update()
        batch = batches[-1]
        normal = noise_rng.standard_normal((c.batch_size, 2), dtype=np.float32)
        clipped += int((np.abs(normal * c.target_noise) > c.target_noise_clip).sum())
        if prioritized:  # w_i = (N P(i))^-beta / max_j w_j, as float32
            weights = (len(memory) * drawn_by[batch.indices] / drawn_by.sum()) ** -beta
            np.testing.assert_allclose(batch.weights, weights / weights.max(), rtol=1e-6)
            assert batch.weights.min() < 0.9  # they weigh: not all 1
        else:
            assert np.all(batch.weights == 1)
        expected_loss, new_priorities = reference.update(batch, normal)

        assert loss == pytest.approx(expected_loss, rel=tolerance["rtol"])
        expected = reference.groups()
        for name, params in group_params(learner).items():
            np.testing.assert_allclose(params, expected[name], **tolerance, err_msg=name)
        if prioritized:  # a row drawn twice keeps its last TD error, as the buffer says
            for row, priority in zip(batch.indices, new_priorities, strict=True):
                priorities[row] = priority
            np.testing.assert_allclose(td_errors(memory.priorities(rows), c),
                                       td_errors(priorities, c), **tolerance)

    assert learner.critic_updates == UPDATES and learner.actor_updates == UPDATES // 2
    assert clipped > 0  # the noise's clip was exercised
