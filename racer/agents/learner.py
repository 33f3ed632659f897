"""TD3's learner (Fujimoto, van Hoof and Meger 2018), and DDPG's: the actor, the critics,
their targets and optimizers, the replay memory, and the update.

The update (``TD3.update``) follows the paper's Algorithm 1 line by line:
- target policy smoothing: a' = clip(mu'(s') + clip(N(0, sigma), -c, c), -1, 1);
- clipped double-Q target: y = r + gamma * (1 - done) * min(Q1'(s', a'), Q2'(s', a'));
- both critics regress on y (weighted by the importance weights of prioritized replay, whose
  new priorities come from Q1's TD error alone: see the line that writes them);
- every d critic updates: the actor ascends Q1(s, mu(s)) and the targets follow, softly
  (tau) or by a hard copy.
DDPG is the same machinery with one critic, no smoothing and d = 1.
tests/test_td3_reference.py holds the whole update to a short torch reference of it
(tests/td3_torch_reference.py, CleanRL's td3_continuous_action.py with these additions).

The networks are numpy (``racer.agents.backprop``: why there). ``state_dict`` speaks
torch's layout, so that a saved model.pt is the torch actor that eval, play and a user's own
code drive: the actor as ``nn.Sequential`` keys ("0.weight" (out, in), ...), the critics'
layers stacked ("weights.i" (k, in, out), "biases.i" (k, 1, out)).
"""

from __future__ import annotations

import json

import numpy as np
import torch
from torch import nn

from racer.agents.backprop import Adam, Group
from racer.agents.base import (
    MISSING,
    restore_random_state,
    saved_count,
    saved_floats,
    saved_text,
    shown,
)
from racer.agents.replay import PrioritizedReplayBuffer, ReplayBuffer
from racer.car.params import OBS_SIZE
from racer.config import TD3Config


def mlp(sizes: list[int], out_activation: type[nn.Module] | None = None) -> nn.Sequential:
    """The torch network of a saved actor: Linear layers with ReLU between them."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if out_activation is not None:
        layers.append(out_activation())
    return nn.Sequential(*layers)


class TD3:
    """The learner: actor, critics, their targets and optimizers, and the memory."""

    def __init__(self, config: TD3Config, seed: int = 0) -> None:
        self.config = c = config
        self.rng = np.random.default_rng([seed, 0x1EA2])  # initialization and smoothing
        self.actor = Group(1, [OBS_SIZE, *c.actor_hidden, 2], rng=self.rng)
        self.critics = Group(2 if c.twin_critics else 1, [OBS_SIZE + 2, *c.critic_hidden, 1],
                             rng=self.rng)
        self.actor_target, self.critics_target = self.actor.copy(), self.critics.copy()
        self.actor_adam = Adam(self.actor.params, c.actor_lr)
        self.critic_adam = Adam(self.critics.params, c.critic_lr)
        self._actor_grad, (self._actor_grad_layers,) = self.actor.gradients()
        self._critic_grad, self._critic_grad_layers = self.critics.gradients()
        if c.prioritized:
            self.memory: ReplayBuffer = PrioritizedReplayBuffer(
                c.memory, alpha=c.per_alpha, beta=c.per_beta, beta_steps=c.per_beta_steps,
                epsilon=c.per_epsilon, seed=seed)
        else:
            self.memory = ReplayBuffer(c.memory, seed=seed)
        self.critic_updates = 0
        self.actor_updates = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The actor's tanh-space actions (N, 2) for obs (N, 6), without noise."""
        return drive(self.actor, obs)

    def act_target(self, obs: np.ndarray) -> np.ndarray:
        """The target actor's actions (N, 2), without noise."""
        return drive(self.actor_target, obs)

    def smoothing_noise(self, shape: tuple[int, ...]) -> np.ndarray:
        """Target policy smoothing: N(0, target_noise^2) clipped to +-target_noise_clip."""
        c = self.config
        noise = self.rng.standard_normal(shape, dtype=np.float32) * np.float32(c.target_noise)
        return np.clip(noise, -c.target_noise_clip, c.target_noise_clip, out=noise)

    def target_values(self, reward: np.ndarray, next_obs: np.ndarray,
                      done: np.ndarray) -> np.ndarray:
        """y = r + gamma * (1 - done) * min_k Q_k'(s', clip(mu'(s') + noise, -1, 1)), (B, 1)."""
        next_action = self.act_target(next_obs)
        next_action += self.smoothing_noise(next_action.shape)
        np.clip(next_action, -1.0, 1.0, out=next_action)
        x = np.concatenate([next_obs, next_action], axis=1)
        q_next = self.critics_target.nets[0].forward(x)
        for critic in self.critics_target.nets[1:]:
            np.minimum(q_next, critic.forward(x), out=q_next)
        return reward + np.float32(self.config.gamma) * (1.0 - done) * q_next

    def update(self) -> float:
        """One gradient step of the critics (and, every policy_delay, of the actor and the
        targets) on a batch from memory. Returns the critic loss."""
        c = self.config
        b = self.memory.sample(c.batch_size)
        n = len(b.rewards)
        target = self.target_values(b.rewards[:, None], b.next_obs, b.dones[:, None])
        x = np.concatenate([b.obs, b.actions], axis=1)
        # d(mean of weight * error^2)/dq; uniform replay's weights are all 1
        scale = np.float32(2.0 / n) * (b.weights[:, None] if c.prioritized else np.float32(1))
        loss, first_error = 0.0, None
        for critic, grad in zip(self.critics.nets, self._critic_grad_layers, strict=True):
            q, inputs = critic.forward_keep(x)
            error = q - target
            first_error = error if first_error is None else first_error  # Q1's: priorities
            d = scale * error
            loss += float(np.dot(d[:, 0], error[:, 0])) / 2.0
            critic.backward(inputs, d, grad)
        self.critic_adam.step(self._critic_grad)
        self.critic_updates += 1
        if c.prioritized:
            # Q1's TD error alone, before the step, makes the priorities: Q1 is the critic the
            # actor ascends (_actor_step) and DDPG's only one, so one rule serves both. Our
            # choice, not the paper's (TD3 has no prioritized replay): the PER + TD3 baseline
            # of Fujimoto, Meger and Precup 2020 (sfujim/LAP-PAL, continuous/PER_TD3.py)
            # takes max(|delta1|, |delta2|). Which learns better here is unmeasured;
            # tests/test_td3_reference.py holds this rule.
            self.memory.update_priorities(b.indices, np.abs(first_error[:, 0]))
        if self.critic_updates % c.policy_delay == 0:
            self._actor_step(b.obs)
            self.actor_updates += 1
            self._follow_targets()
        return loss

    def _actor_step(self, obs: np.ndarray) -> None:
        """Ascend Q1(s, tanh(pre(s))), less tanh_penalty * mean(pre^2): the penalty keeps
        the actor out of tanh's flat tails (docs/RESULTS.md)."""
        c, actor, q1 = self.config, self.actor.nets[0], self.critics.nets[0]
        pre, actor_inputs = actor.forward_keep(obs)
        action = np.tanh(pre)
        _, critic_inputs = q1.forward_keep(np.concatenate([obs, action], axis=1))
        d_q = np.full((len(obs), 1), -1.0 / len(obs), dtype=np.float32)
        d_action = q1.backward(critic_inputs, d_q, None)[:, OBS_SIZE:]
        d_pre = d_action * (1.0 - action * action)
        if c.tanh_penalty:
            d_pre += np.float32(2.0 * c.tanh_penalty / pre.size) * pre
        actor.backward(actor_inputs, d_pre, self._actor_grad_layers)
        self.actor_adam.step(self._actor_grad)

    def _follow_targets(self) -> None:
        tau = 1.0 if self.config.target_update == "hard" else self.config.tau
        for online, target in ((self.actor, self.actor_target),
                               (self.critics, self.critics_target)):
            if tau == 1.0:
                target.params[:] = online.params
            else:
                target.params += np.float32(tau) * (online.params - target.params)

    def state_dict(self) -> dict:
        return {
            "actor": actor_state(self.actor), "critics": critics_state(self.critics),
            "actor_target": actor_state(self.actor_target),
            "critics_target": critics_state(self.critics_target),
            "actor_adam": _adam_state(self.actor_adam),
            "critic_adam": _adam_state(self.critic_adam),
            "critic_updates": self.critic_updates, "actor_updates": self.actor_updates,
        }

    def load_state_dict(self, state: dict, source: str = "") -> None:
        """KeyError for a missing part; ValueError, naming ``source`` + the key, for one of
        the wrong shape or type, a weight that is not finite, a count that is not a whole
        number >= 0."""
        for name in ("actor", "actor_target"):
            load_actor_state(getattr(self, name), _table(state, name, source),
                             f"{source}{name}.")
        for name in ("critics", "critics_target"):
            load_critics_state(getattr(self, name), _table(state, name, source),
                               f"{source}{name}.")
        for name in ("actor_adam", "critic_adam"):
            saved, adam, where = _table(state, name, source), getattr(self, name), source + name
            adam.load_state_dict({
                "steps": saved_count(saved.get("steps", MISSING), f"{where}.steps"),
                "m": saved_floats(saved.get("m", MISSING), f"{where}.m", adam.m.shape),
                "v": saved_floats(saved.get("v", MISSING), f"{where}.v", adam.v.shape, low=0.0),
            })
        self.critic_updates = saved_count(state.get("critic_updates", MISSING),
                                          f"{source}critic_updates")
        self.actor_updates = saved_count(state.get("actor_updates", MISSING),
                                         f"{source}actor_updates")

    def random_state(self) -> str:
        return json.dumps(self.rng.bit_generator.state)

    def load_random_state(self, state: str, name: str = "learner_rng") -> None:
        """ValueError naming ``name`` for anything but a state of this generator."""
        restore_random_state(self.rng, saved_text(state, name), name)


def drive(actor: Group, obs: np.ndarray) -> np.ndarray:
    """An actor's tanh-space actions (N, 2) for obs (N, 6)."""
    return np.tanh(actor.nets[0].forward(np.asarray(obs, dtype=np.float32)))


def torch_actor(actor: Group) -> nn.Sequential:
    """The torch copy of an actor, tanh included (what model.pt's "actor" loads into)."""
    module = mlp(list(actor.sizes), nn.Tanh)
    module.load_state_dict(actor_state(actor))
    return module.eval()


def numpy_actor(actor: nn.Sequential) -> Group:
    """The numpy copy of a torch actor of mlp's layout (Linear layers, ReLU between)."""
    linears = [m for m in actor if isinstance(m, nn.Linear)]
    group = Group(1, [linears[0].in_features, *(m.out_features for m in linears)])
    load_actor_state(group, actor.state_dict())
    return group


def actor_state(group: Group) -> dict[str, torch.Tensor]:
    """The actor's weights as nn.Sequential's state_dict of mlp(sizes, nn.Tanh)."""
    state = {}
    for i, (w, b) in enumerate(group.nets[0].layers):
        state[f"{2 * i}.weight"] = torch.from_numpy(w.T.copy())
        state[f"{2 * i}.bias"] = torch.from_numpy(b.copy())
    return state


def critics_state(group: Group) -> dict[str, torch.Tensor]:
    """The critics' weights, each layer stacked over the k critics."""
    state = {}
    for i in range(len(group.sizes) - 1):
        state[f"weights.{i}"] = torch.from_numpy(np.stack([n.layers[i][0] for n in group.nets]))
        state[f"biases.{i}"] = torch.from_numpy(
            np.stack([n.layers[i][1][None, :] for n in group.nets]))
    return state


def _table(state: dict, name: str, source: str) -> dict:
    """state[name], which must be a dict (of tensors and counts)."""
    value = state.get(name, MISSING)
    if not isinstance(value, dict):
        raise ValueError(f"{source}{name} = {shown(value)}; allowed: a table of tensors")
    return value


def _tensor(value, name: str, ndim: int) -> torch.Tensor:
    if not isinstance(value, torch.Tensor) or value.ndim != ndim:
        raise ValueError(f"{name} = {shown(value)}; allowed: a tensor of {ndim} dimensions")
    return value


def _assign(target: np.ndarray, value: torch.Tensor, name: str) -> None:
    """Copy a saved tensor into target: of its shape, floating-point and finite."""
    target[:] = saved_floats(value, name, target.shape, target.dtype)


def load_actor_state(group: Group, state: dict, source: str = "") -> None:
    """The actor's weights from nn.Sequential's state_dict (KeyError, ValueError)."""
    for i, (w, b) in enumerate(group.nets[0].layers):
        name = f"{source}{2 * i}.weight"  # torch's layout: (out, in)
        w[:] = saved_floats(state[f"{2 * i}.weight"], name, w.T.shape, w.dtype).T
        _assign(b, state[f"{2 * i}.bias"], f"{source}{2 * i}.bias")


def load_critics_state(group: Group, state: dict, source: str = "") -> None:
    for i in range(len(group.sizes) - 1):
        weights = _tensor(state[f"weights.{i}"], f"{source}weights.{i}", 3)
        biases = _tensor(state[f"biases.{i}"], f"{source}biases.{i}", 3)
        for name, value in ((f"weights.{i}", weights), (f"biases.{i}", biases)):
            if len(value) != group.k or (name[0] == "b" and value.shape[1] != 1):
                raise ValueError(f"{source}{name} has shape {tuple(value.shape)}: "
                                 f"{len(value)} critics, expected {group.k}")
        for k, net in enumerate(group.nets):
            _assign(net.layers[i][0], weights[k], f"{source}weights.{i}")
            _assign(net.layers[i][1], biases[k, 0], f"{source}biases.{i}")


def _adam_state(adam: Adam) -> dict:
    return {"steps": adam.steps, "m": torch.from_numpy(adam.m.copy()),
            "v": torch.from_numpy(adam.v.copy())}
