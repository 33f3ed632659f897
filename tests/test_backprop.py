"""The numpy learner computes what torch's autograd and Adam compute: the critics' and the
actor's gradients on the same weights and batch, and Adam's steps."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from racer.agents.backprop import Adam, Group
from racer.agents.learner import TD3, critics_state, mlp, torch_actor
from racer.config import TD3Config


def torch_critics(group: Group) -> list[torch.nn.Sequential]:
    """Each critic of the group as a torch network with the same weights."""
    state = critics_state(group)
    nets = []
    for k in range(group.k):
        net = mlp(list(group.sizes))
        for i in range(len(group.sizes) - 1):
            net[2 * i].weight.data = state[f"weights.{i}"][k].T.clone()
            net[2 * i].bias.data = state[f"biases.{i}"][k, 0].clone()
        nets.append(net)
    return nets


def flat_grad(net: torch.nn.Sequential) -> np.ndarray:
    """net's gradients in Group's flat layout: per layer weights (in, out), then biases."""
    parts = []
    for layer in net:
        if isinstance(layer, torch.nn.Linear):
            parts += [layer.weight.grad.T.reshape(-1), layer.bias.grad]
    return torch.cat(parts).numpy()


@pytest.mark.parametrize("hidden", [[32, 32], [16], [8, 8, 8]])
def test_critic_gradients_are_autograds(hidden):
    rng = np.random.default_rng(1)
    group = Group(2, [8, *hidden, 1], rng=rng)
    x = rng.standard_normal((64, 8)).astype(np.float32)
    target = rng.standard_normal((64, 1)).astype(np.float32)
    weight = rng.random((64, 1)).astype(np.float32)
    grad, layers = group.gradients()
    for net, net_grad in zip(group.nets, layers, strict=True):
        q, inputs = net.forward_keep(x)
        net.backward(inputs, 2.0 / 64 * weight * (q - target), net_grad)
    expected = []
    for net in torch_critics(group):
        loss = (torch.from_numpy(weight) * (net(torch.from_numpy(x))
                                            - torch.from_numpy(target)) ** 2).mean()
        loss.backward()
        expected.append(flat_grad(net))
    np.testing.assert_allclose(grad, np.concatenate(expected), rtol=1e-4, atol=1e-6)


def test_the_actors_gradient_through_q1_and_the_tanh_penalty_is_autograds():
    config = replace(TD3Config(), tanh_penalty=0.05, policy_delay=1)
    learner = TD3(config, seed=2)
    obs = np.random.default_rng(3).random((32, 6), dtype=np.float32)
    learner._actor_step(obs)  # one Adam step: its first step moves by lr * sign(grad)
    actor = torch_actor(learner.actor)  # the weights after the step...
    before = TD3(config, seed=2)    # ...and before it, built the same way
    theirs = torch_actor(before.actor)
    q1 = torch_critics(before.critics)[0]
    pre = theirs[:-1](torch.from_numpy(obs))
    loss = -q1(torch.cat([torch.from_numpy(obs), torch.tanh(pre)], dim=1)).mean()
    loss = loss + 0.05 * (pre**2).mean()
    optimizer = torch.optim.Adam(theirs.parameters(), lr=config.actor_lr)
    loss.backward()
    optimizer.step()
    for ours, expected in zip(actor.parameters(), theirs.parameters(), strict=True):
        torch.testing.assert_close(ours, expected, rtol=1e-5, atol=1e-6)


def test_adam_steps_as_torchs_adam():
    rng = np.random.default_rng(4)
    params = rng.standard_normal(50).astype(np.float32)
    theirs = torch.nn.Parameter(torch.from_numpy(params.copy()))
    ours = Adam(params, lr=1e-2)
    optimizer = torch.optim.Adam([theirs], lr=1e-2)
    for _ in range(20):
        grad = rng.standard_normal(50).astype(np.float32)
        ours.step(grad)
        theirs.grad = torch.from_numpy(grad.copy())
        optimizer.step()
    np.testing.assert_allclose(params, theirs.detach().numpy(), rtol=1e-5, atol=1e-6)
    assert ours.steps == 20


def test_a_group_starts_as_torchs_linear_layers_do():
    """Weights and biases uniform in +-1/sqrt(fan_in), a different draw for each network."""
    group = Group(2, [8, 64, 1], rng=np.random.default_rng(5))
    (w0, b0), _ = group.nets[0].layers
    assert np.abs(w0).max() <= 1 / np.sqrt(8) and np.abs(w0).max() > 0.9 / np.sqrt(8)
    assert np.abs(b0).max() <= 1 / np.sqrt(8)
    assert not np.array_equal(w0, group.nets[1].layers[0][0])
    assert np.shares_memory(w0, group.params)
