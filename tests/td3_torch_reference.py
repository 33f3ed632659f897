"""One TD3 update in torch, as CleanRL's td3_continuous_action.py writes it and as Fujimoto,
van Hoof and Meger (2018) Algorithm 1 reads: the reference that tests/test_td3_reference.py
holds racer's numpy learner (racer.agents.learner.TD3) to.

Written for reading, not speed: autograd and torch.optim.Adam do the calculus, in float64
whatever the learner's dtype. What it adds to CleanRL is what racer's learner adds to the
paper: prioritized replay's importance weights on the critic losses and the new
priorities, and the penalty on the actor's pre-tanh outputs.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from racer.agents.backprop import Dense
from racer.agents.learner import TD3, mlp
from racer.agents.replay import Batch


def torch_net(dense: Dense) -> nn.Sequential:
    """A numpy network as torch's Linear layers with ReLU between them, in float64."""
    net = mlp(list(dense.sizes)).double()
    linears = [m for m in net if isinstance(m, nn.Linear)]
    for linear, (w, b) in zip(linears, dense.layers, strict=True):
        linear.weight.data = tensor(w.T)  # torch's (out, in)
        linear.bias.data = tensor(b)
    return net


def tensor(a: np.ndarray) -> torch.Tensor:
    return torch.tensor(a, dtype=torch.float64)


def flat(*nets: nn.Sequential) -> np.ndarray:
    """The nets' parameters in Group's flat layout: per layer weights (in, out), then biases."""
    parts = [p.T.reshape(-1) if p.ndim == 2 else p
             for net in nets for p in net.parameters()]
    return torch.cat(parts).detach().numpy()


class ReferenceTD3:
    """The actor mu, critics Q1 and Q2, their targets and two Adams, copied from a learner."""

    def __init__(self, learner: TD3) -> None:
        self.config = c = learner.config
        actor, critics = learner.actor.nets[0], learner.critics.nets
        self.actor, self.actor_target = torch_net(actor), torch_net(actor)
        self.qf1, self.qf2 = torch_net(critics[0]), torch_net(critics[1])
        self.qf1_target, self.qf2_target = torch_net(critics[0]), torch_net(critics[1])
        # racer's Adam is torch's defaults: betas (0.9, 0.999), eps 1e-8, no weight decay
        self.q_optimizer = torch.optim.Adam(
            [*self.qf1.parameters(), *self.qf2.parameters()], lr=c.critic_lr)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=c.actor_lr)
        self.global_step = 0

    def update(self, batch: Batch, normal: np.ndarray) -> tuple[float, np.ndarray]:
        """One critic step on batch (and, every policy_delay, an actor step and the soft
        target update); normal (B, 2): the N(0, 1) draws of target policy smoothing.
        Returns the critic loss and the batch's new priorities (B,)."""
        c = self.config
        obs, actions, next_obs = (tensor(a) for a in (batch.obs, batch.actions, batch.next_obs))
        rewards, dones, weights = (tensor(a)[:, None]
                                   for a in (batch.rewards, batch.dones, batch.weights))
        with torch.no_grad():
            clipped_noise = (tensor(normal) * c.target_noise).clamp(
                -c.target_noise_clip, c.target_noise_clip)
            next_state_actions = (torch.tanh(self.actor_target(next_obs))
                                  + clipped_noise).clamp(-1.0, 1.0)
            x_next = torch.cat([next_obs, next_state_actions], 1)
            min_qf_next_target = torch.min(self.qf1_target(x_next), self.qf2_target(x_next))
            next_q_value = rewards + (1 - dones) * c.gamma * min_qf_next_target

        x = torch.cat([obs, actions], 1)
        qf1_a_values, qf2_a_values = self.qf1(x), self.qf2(x)
        # prioritized replay's importance weights (all ones for uniform replay)
        qf1_loss = (weights * (qf1_a_values - next_q_value) ** 2).mean()
        qf2_loss = (weights * (qf2_a_values - next_q_value) ** 2).mean()
        qf_loss = qf1_loss + qf2_loss
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()
        # new priorities from Q1's TD error alone (Q1: the critic the actor ascends), as it
        # was before the step; racer's choice (racer/agents/learner.py says why)
        td_error = (qf1_a_values - next_q_value).detach()[:, 0]
        priorities = (td_error.abs() + c.per_epsilon) ** c.per_alpha

        self.global_step += 1
        if self.global_step % c.policy_delay == 0:
            pre = self.actor(obs)  # the actor's outputs before its tanh
            actor_loss = (-self.qf1(torch.cat([obs, torch.tanh(pre)], 1)).mean()
                          + c.tanh_penalty * (pre**2).mean())
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
            for net, target in ((self.actor, self.actor_target), (self.qf1, self.qf1_target),
                                (self.qf2, self.qf2_target)):
                for param, target_param in zip(net.parameters(), target.parameters(),
                                               strict=True):
                    target_param.data.copy_(c.tau * param.data + (1 - c.tau) * target_param.data)
        return qf_loss.item(), priorities.numpy()

    def groups(self) -> dict[str, np.ndarray]:
        """Flat parameters named as the learner's Groups: actor, critics and their targets."""
        return {"actor": flat(self.actor), "actor_target": flat(self.actor_target),
                "critics": flat(self.qf1, self.qf2),
                "critics_target": flat(self.qf1_target, self.qf2_target)}


def group_params(learner: TD3) -> dict[str, np.ndarray]:
    """The learner's flat parameters, named as ReferenceTD3.groups names them."""
    return {name: getattr(learner, name).params
            for name in ("actor", "actor_target", "critics", "critics_target")}

