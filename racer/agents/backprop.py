"""Small dense networks trained by backpropagation written out in numpy: TD3's actor and
critics, and the Adam optimizer that steps them.

Why not torch's autograd: at TD3's sizes (6 inputs, two hidden layers of 32, batches of
256) each torch operation costs several times its arithmetic in dispatch, graph building
and the backward engine: one update took 1.1 ms on one core, the same update here takes
0.42 ms (docs/RESULTS.md, "A faster learner"). torch stays the format of the saved
actor (``racer.agents.td3``): these networks convert to and from its ``nn.Sequential``.

A network is dense layers with ReLU between them and a linear output. Every weight
``(in, out)`` and bias ``(out,)`` is a view into one flat float32 array, ``params``: an
optimizer step, a soft target update or a copy is one array operation, and a gradient is a
flat array of the same layout (``Group.gradients``). The layer inputs that ``forward_keep``
returns are all that ``backward`` needs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _views(flat: np.ndarray, sizes: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(weights (in, out), biases (out,)) of each layer, as views into flat."""
    layers, start = [], 0
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        w = flat[start:start + a * b].reshape(a, b)
        start += a * b
        layers.append((w, flat[start:start + b]))
        start += b
    return layers


def size(sizes: Sequence[int]) -> int:
    """The number of weights and biases of a network of layer sizes ``sizes``."""
    return sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:], strict=True))


class Dense:
    """A network of layer sizes ``sizes`` (input first) whose parameters are the flat array
    ``params`` (a view of a group's array, see ``Group``)."""

    def __init__(self, sizes: Sequence[int], params: np.ndarray) -> None:
        self.sizes, self.params = tuple(sizes), params
        self.layers = _views(params, self.sizes)

    def forward(self, x: np.ndarray) -> np.ndarray:
        """The outputs (B, out) of inputs x (B, in)."""
        return self.forward_keep(x)[0]

    def forward_keep(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """The outputs and every layer's input (x, then each hidden layer after its ReLU)."""
        inputs, h = [], x
        last = len(self.layers) - 1
        for i, (w, b) in enumerate(self.layers):
            inputs.append(h)
            h = h @ w
            h += b
            if i < last:
                np.maximum(h, 0.0, out=h)
        return h, inputs

    def backward(self, inputs: list[np.ndarray], d_out: np.ndarray,
                 grad: list[tuple[np.ndarray, np.ndarray]] | None) -> np.ndarray:
        """Backpropagate d_out = dLoss/d_outputs (B, out) through the layers whose inputs
        forward_keep returned: writes dLoss/d_params into grad (layer views of a flat array;
        None: no parameter gradients, as when the loss trains another network) and returns
        dLoss/d_inputs (B, in)."""
        d = d_out
        for i in range(len(self.layers) - 1, -1, -1):
            w, x = self.layers[i][0], inputs[i]
            if grad is not None:
                np.matmul(x.T, d, out=grad[i][0])
                np.sum(d, axis=0, out=grad[i][1])
            d = d @ w.T
            if i > 0:
                d *= x > 0  # through the ReLU that made this layer's input
        return d


class Group:
    """k networks of one shape (TD3's twin critics; the actor is a group of one), their
    parameters one flat float32 array: ``params``, network i's the i-th slice."""

    def __init__(self, k: int, sizes: Sequence[int], params: np.ndarray | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.k, self.sizes, n = k, tuple(int(s) for s in sizes), size(sizes)
        self.params = np.zeros(k * n, np.float32) if params is None else params
        self.nets = [Dense(self.sizes, self.params[i * n:(i + 1) * n]) for i in range(k)]
        if rng is not None:  # torch's nn.Linear initialization: uniform in +-1/sqrt(fan_in)
            for net in self.nets:
                for w, b in net.layers:
                    bound = 1.0 / np.sqrt(len(w))
                    w[:] = rng.uniform(-bound, bound, w.shape)
                    b[:] = rng.uniform(-bound, bound, b.shape)

    def copy(self) -> Group:
        return Group(self.k, self.sizes, self.params.copy())

    def gradients(self) -> tuple[np.ndarray, list[list[tuple[np.ndarray, np.ndarray]]]]:
        """A zeroed flat gradient array and each network's layer views into it."""
        grad = np.zeros_like(self.params)
        return grad, [net.layers for net in Group(self.k, self.sizes, grad).nets]


class Adam:
    """Adam (Kingma and Ba 2015) as torch.optim.Adam computes it (no weight decay), over
    one flat parameter array."""

    def __init__(self, params: np.ndarray, lr: float, betas: tuple[float, float] = (0.9, 0.999),
                 eps: float = 1e-8) -> None:
        self.params, self.lr, self.betas, self.eps = params, lr, betas, eps
        self.m = np.zeros_like(params)
        self.v = np.zeros_like(params)
        self.steps = 0

    def step(self, grad: np.ndarray) -> None:
        b1, b2 = self.betas
        self.steps += 1
        self.m *= b1
        self.m += (1.0 - b1) * grad
        self.v *= b2
        self.v += (1.0 - b2) * grad * grad
        denom = np.sqrt(self.v)
        denom /= np.sqrt(1.0 - b2**self.steps)
        denom += self.eps
        self.params -= (self.lr / (1.0 - b1**self.steps)) * self.m / denom

    def state_dict(self) -> dict:
        return {"steps": self.steps, "m": self.m.copy(), "v": self.v.copy()}

    def load_state_dict(self, state: dict) -> None:
        m, v = np.asarray(state["m"], np.float32), np.asarray(state["v"], np.float32)
        if m.shape != self.m.shape or v.shape != self.v.shape:
            raise ValueError(f"optimizer state of {m.size} values for {self.m.size} "
                             "parameters")
        self.m[:], self.v[:], self.steps = m, v, int(state["steps"])
