"""What a brain's network is and does for one car: its weights, every layer's activations
on that car's observation, its outputs as the car receives them, TD3's critics' value of an
action, and the EA's lineage. The window's network panel (``racer.ui.panels.network_view``) draws
these; nothing here draws, learns or changes a brain.

Every activation is computed as the brain computes it, so a view's outputs are the brain's
own actions for that car (TD3 during training: without the exploration noise):

- EA (``Evolution``) and a saved EA model (``NetworkBrain``): the car's row of the
  population, ``racer.agents.mlp``: hidden layers in the population's activation, sigmoid
  outputs; steer = 2 * out0 - 1, throttle = out1.
- TD3 / DDPG (``TD3Brain``) and a saved actor (``ActorBrain``): the actor,
  ``racer.agents.backprop.Dense`` in float32: ReLU hidden layers, tanh outputs; steer = a0,
  throttle = (a1 + 1) / 2 (``td3.to_car_actions``).

The TD3 brains are recognised by their attributes, not their classes, so that this module
imports no torch (``racer.agents.td3`` does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racer.agents.backprop import Dense, Group
from racer.agents.evolution import Evolution
from racer.agents.mlp import MLPPopulation, _activate  # the activation act() applies


@dataclass
class NetworkView:
    """One car's network at one tick."""

    weights: list[np.ndarray]
    """Per layer, (n_in, n_out) float: the connections from layer i to layer i + 1."""
    biases: list[np.ndarray | None]
    """Per layer, (n_out,) or None (the EA's networks have none by default)."""
    activations: list[np.ndarray]
    """Per layer, the input layer first (the observation), (n,): values after the layer's
    activation (the output layer's: sigmoid for the EA, tanh for TD3)."""
    outputs: tuple[float, float]
    """(steer in [-1, 1], throttle in [0, 1]) as the car receives them."""
    output_activation: str = "sigmoid"
    """The output layer's: "sigmoid" (the EA: activations in [0, 1], 0.5 steers straight)
    or "tanh" (TD3: in [-1, 1])."""

    @property
    def sizes(self) -> tuple[int, ...]:
        """The layer sizes, input first: (6, 4, 4, 2) for the paper's EA."""
        return tuple(len(a) for a in self.activations)


def network_of(brain, car: int, obs: np.ndarray) -> NetworkView | None:
    """Car ``car``'s network in ``brain`` (any racer Brain) on that car's observation
    ``obs (6,)``: the EA's genome of that car, TD3's actor (shared by all its cars); None
    for a brain without a network (the human driver, pursuit)."""
    population = _population(brain)
    if population is not None:
        return _mlp_view(population, car if len(population) > 1 else 0, obs)
    actor = _actor(brain)
    if actor is not None:
        return _actor_view(actor.nets[0], obs)
    return None


def q_values(brain, obs: np.ndarray, action: np.ndarray | None = None
             ) -> tuple[float, float | None] | None:
    """TD3's twin critics' values (Q1, Q2) of the car's ``action`` (steer, throttle in
    [0, 1], as the car received it) in observation ``obs (6,)``; DDPG's one critic:
    (Q1, None). ``action`` None: the actor's own (noiseless) action, Q(s, mu(s)). None for
    a brain without critics (the EA, a saved actor, ...).

    The critics learned on the actor's tanh-space actions (what the replay memory holds),
    so the throttle goes back to it: a1 = 2 * throttle - 1."""
    critics = getattr(getattr(brain, "learner", None), "critics", None)
    actor = _actor(brain)
    if not isinstance(critics, Group) or actor is None:
        return None
    s = np.asarray(obs, dtype=np.float32).reshape(1, -1)
    if action is None:
        a = np.tanh(actor.nets[0].forward(s))
    else:
        steer, throttle = np.asarray(action, dtype=np.float64).reshape(2)
        a = np.array([[steer, 2.0 * throttle - 1.0]], dtype=np.float32)
    x = np.concatenate([s, a.astype(np.float32)], axis=1)
    q = [float(net.forward(x)[0, 0]) for net in critics.nets]
    return q[0], (q[1] if len(q) > 1 else None)


def lineage(brain, car: int) -> dict | None:
    """The EA's record of car ``car``: ``generation`` (0 the first), ``parents`` (indices
    into the previous generation; [] for the first generation and after a resumed run,
    whose saved state holds no lineage), ``parent_fitness`` (theirs, in checkpoints),
    ``kept`` (the car is its parent, unmutated: elitism) and ``fitness_so_far`` (its
    checkpoints in this generation: the rounds finished and the one racing). None for
    other brains."""
    if not isinstance(brain, Evolution):
        return None
    parents = [int(p) for p in brain.parents[car]]
    fitness = brain.parent_fitness
    return {
        "generation": int(brain.generation),
        "parents": parents,
        "parent_fitness": [float(fitness[p]) for p in parents if p < len(fitness)],
        "kept": bool(brain.kept[car]),
        "fitness_so_far": float(brain.fitness_so_far()[car]),
    }


def _population(brain) -> MLPPopulation | None:
    """The EA's population (Evolution.population) or a saved model's (NetworkBrain)."""
    for name in ("population", "networks"):
        found = getattr(brain, name, None)
        if isinstance(found, MLPPopulation):
            return found
    return None


def _actor(brain) -> Group | None:
    """TD3Brain's actor (brain.learner.actor) or ActorBrain's (brain.actor)."""
    for found in (getattr(getattr(brain, "learner", None), "actor", None),
                  getattr(brain, "actor", None)):
        if isinstance(found, Group):
            return found
    return None


def _mlp_view(population: MLPPopulation, car: int, obs: np.ndarray) -> NetworkView:
    h = np.asarray(obs, dtype=np.float64).reshape(-1)
    layers = population.layers()
    weights, biases, activations = [], [], [h]
    for i, (w, b) in enumerate(layers):
        w_car, b_car = w[car], (None if b is None else b[car])
        h = h @ w_car
        if b_car is not None:
            h = h + b_car
        h = _activate(h, population.hidden) if i < len(layers) - 1 else 1.0 / (1.0 + np.exp(-h))
        weights.append(w_car)
        biases.append(b_car)
        activations.append(h)
    return NetworkView(weights, biases, activations, (float(2.0 * h[0] - 1.0), float(h[1])))


def _actor_view(net: Dense, obs: np.ndarray) -> NetworkView:
    h = np.asarray(obs, dtype=np.float32).reshape(1, -1)
    activations = [h[0]]
    last = len(net.layers) - 1
    for i, (w, b) in enumerate(net.layers):  # as Dense.forward, then drive's tanh
        h = h @ w
        h += b
        h = np.maximum(h, 0.0) if i < last else np.tanh(h)
        activations.append(h[0])
    a = activations[-1].astype(np.float64)
    return NetworkView([w for w, _ in net.layers], [b for _, b in net.layers], activations,
                       (float(a[0]), float((a[1] + 1.0) / 2.0)), "tanh")
