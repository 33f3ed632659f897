"""A population of small multilayer perceptrons, all of one shape, evaluated together.

Each network is one row of a flat genome array ``(N, P)`` float64: for every layer its
weights ``(in, out)`` row-major, then its biases ``(out,)`` when the population has them.
The EA mutates genomes as plain arrays; ``forward`` runs all N networks in one call.

The original game's networks: shape 6-4-4-2, no biases, linear hidden layers, sigmoid
outputs; actions ``steer = 2 * out0 - 1``, ``throttle = out1``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from racer.car.fast import AVAILABLE as NUMBA
from racer.config import MAX_NETWORKS, MAX_VALUES

HIDDEN = ("linear", "tanh", "relu", "sigmoid")
"""Hidden-layer activations; the output layer is always a sigmoid."""



def genome_size(shape: Sequence[int], biases: bool) -> int:
    """Number of parameters of one network of layer sizes ``shape``."""
    return sum(a * b + (b if biases else 0) for a, b in zip(shape[:-1], shape[1:], strict=True))


def too_big(n: int, shape: Sequence[int], biases: bool) -> str | None:
    """Why n networks of layer sizes ``shape`` are too big to allocate (over MAX_NETWORKS
    or MAX_VALUES), or None."""
    if n > MAX_NETWORKS:
        return f"{n:,} networks; allowed: at most {MAX_NETWORKS:,}"
    size = genome_size(shape, biases)
    if n * size > MAX_VALUES:
        return (f"{n:,} networks of {size:,} parameters each, {n * size:,} in all; allowed: "
                f"at most {MAX_VALUES:,} in all")
    return None


class MLPPopulation:
    """N networks of layer sizes ``shape`` (input first), parameters ``genomes (N, P)``."""

    def __init__(self, genomes: np.ndarray, shape: Sequence[int] = (6, 4, 4, 2),
                 biases: bool = False, hidden: str = "linear") -> None:
        if hidden not in HIDDEN:
            raise ValueError(f"hidden activation {hidden!r}; allowed: {', '.join(HIDDEN)}")
        self.shape = tuple(int(s) for s in shape)
        self.biases = bool(biases)
        self.hidden = hidden
        self.genomes = np.ascontiguousarray(genomes, dtype=np.float64)
        if self.genomes.ndim != 2 or self.genomes.shape[1] != genome_size(self.shape, biases):
            raise ValueError(f"genomes of shape {self.genomes.shape} do not fit networks "
                             f"{self.shape} (biases={biases})")
        self._sizes = np.array(self.shape, dtype=np.int64)
        self._hidden = HIDDEN.index(hidden)

    @classmethod
    def random(cls, rng: np.random.Generator, n: int, shape: Sequence[int] = (6, 4, 4, 2),
               scale: float = 0.5, biases: bool = False, hidden: str = "linear") -> MLPPopulation:
        """n networks with every parameter uniform in [-scale, scale]; ValueError when they
        are too big (see too_big)."""
        problem = too_big(n, shape, biases)
        if problem is not None:
            raise ValueError(problem)
        genomes = rng.uniform(-scale, scale, size=(n, genome_size(shape, biases)))
        return cls(genomes, shape, biases, hidden)

    def __len__(self) -> int:
        return len(self.genomes)

    def subset(self, rows) -> MLPPopulation:
        """The networks at ``rows`` (indices, a slice or a mask), as a new population."""
        return MLPPopulation(self.genomes[rows].reshape(-1, self.genomes.shape[1]), self.shape,
                             self.biases, self.hidden)

    def repeat(self, n: int) -> MLPPopulation:
        """A population of n copies of this one network."""
        if len(self) != 1:
            raise ValueError("only a single network can be repeated")
        return MLPPopulation(np.repeat(self.genomes, n, axis=0), self.shape, self.biases,
                             self.hidden)

    def layers(self) -> list[tuple[np.ndarray, np.ndarray | None]]:
        """Per layer (weights (N, in, out), biases (N, out) or None): views into genomes."""
        out, offset, n = [], 0, len(self.genomes)
        for a, b in zip(self.shape[:-1], self.shape[1:], strict=True):
            w = self.genomes[:, offset:offset + a * b].reshape(n, a, b)
            offset += a * b
            bias = None
            if self.biases:
                bias = self.genomes[:, offset:offset + b]
                offset += b
            out.append((w, bias))
        return out

    def forward(self, obs: np.ndarray) -> np.ndarray:
        """(N, out) sigmoid outputs of network i on obs[i], for obs (N, in)."""
        return self._run(obs, False)

    def _run(self, obs: np.ndarray, as_actions: bool) -> np.ndarray:
        if NUMBA:
            if obs.dtype != np.float32 or not obs.flags.c_contiguous:
                obs = np.ascontiguousarray(obs, dtype=np.float64)
            out = np.empty((len(self.genomes), self.shape[-1]))
            _forward(self.genomes, self._sizes, self.biases, self._hidden, obs, out, as_actions)
            return out
        out = self.forward_numpy(obs)
        if as_actions:
            out[:, 0] = 2.0 * out[:, 0] - 1.0
        return out

    def forward_numpy(self, obs: np.ndarray) -> np.ndarray:
        """The reference path: one batched matmul per layer."""
        h = np.asarray(obs, dtype=np.float64)[:, None, :]
        layers = self.layers()
        for i, (w, bias) in enumerate(layers):
            h = h @ w
            if bias is not None:
                h = h + bias[:, None, :]
            if i < len(layers) - 1:
                h = _activate(h, self.hidden)
        return 1.0 / (1.0 + np.exp(-h[:, 0, :]))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(N, 2) actions: steer = 2 * out0 - 1, throttle = out1."""
        return self._run(obs, True)


def _activate(h: np.ndarray, name: str) -> np.ndarray:
    if name == "tanh":
        return np.tanh(h)
    if name == "relu":
        return np.maximum(h, 0.0)
    if name == "sigmoid":
        return 1.0 / (1.0 + np.exp(-h))
    return h


def _forward_loop(genomes, sizes, biases, hidden, obs, out, as_actions):  # pragma: no cover
    n, layers = genomes.shape[0], sizes.shape[0] - 1
    width = sizes.max()
    a = np.empty(width)
    b = np.empty(width)
    for i in range(n):
        for k in range(sizes[0]):
            a[k] = obs[i, k]
        offset = 0
        for layer in range(layers):
            n_in, n_out = sizes[layer], sizes[layer + 1]
            for j in range(n_out):
                total = 0.0
                for k in range(n_in):
                    total += a[k] * genomes[i, offset + k * n_out + j]
                b[j] = total
            offset += n_in * n_out
            if biases:
                for j in range(n_out):
                    b[j] += genomes[i, offset + j]
                offset += n_out
            last = layer == layers - 1
            for j in range(n_out):
                v = b[j]
                if last or hidden == 3:
                    v = 1.0 / (1.0 + math.exp(-v))
                elif hidden == 1:
                    v = math.tanh(v)
                elif hidden == 2:
                    v = max(v, 0.0)
                a[j] = v
        for j in range(sizes[layers]):
            out[i, j] = a[j]
        if as_actions:
            out[i, 0] = 2.0 * a[0] - 1.0


if NUMBA:
    from numba import njit

    _forward = njit(cache=True, nogil=True)(_forward_loop)
