"""A population of small multilayer perceptrons, all of one shape, evaluated together.

Each network is one row of a flat genome array ``(N, P)`` float64: for every layer its
weights ``(in, out)`` row-major, then its biases ``(out,)`` when the population has them.
The EA mutates genomes as plain arrays; ``forward`` runs all N networks in one call.

The original game's networks: shape 6-4-4-2, no biases, linear hidden layers, sigmoid
outputs; actions ``steer = 2 * out0 - 1``, ``throttle = out1``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from racer.car.fast import AVAILABLE as NUMBA
from racer.car.fast import CACHE
from racer.config import MAX_NETWORKS, MAX_VALUES

_FLOAT32 = np.dtype(np.float32)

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
        self._hidden = HIDDEN.index(hidden)
        self._kernel = None  # the compiled forward for this shape, on first use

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
        return self._run(obs, False, _EVERY_ROW)

    def _run(self, obs: np.ndarray, as_actions: bool, live: np.ndarray) -> np.ndarray:
        if NUMBA:
            # float32 rows go in as they are: the kernel widens each value exactly
            if obs.dtype is not _FLOAT32 or not obs.flags.c_contiguous:
                obs = np.ascontiguousarray(obs, dtype=np.float64)
            if self._kernel is None:
                self._kernel = _kernel(self.shape, self.biases, self._hidden)
            out = np.empty((len(self.genomes), self.shape[-1]))
            self._kernel(self.genomes, obs, out, as_actions, live)
            return out
        out = self.forward_numpy(obs)
        if as_actions:
            out[:, 0] = 2.0 * out[:, 0] - 1.0
        if len(live):
            out[~live] = 0.0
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

    def act(self, obs: np.ndarray, live: np.ndarray | None = None) -> np.ndarray:
        """(N, 2) actions: steer = 2 * out0 - 1, throttle = out1. live: optional (N,) bool,
        the cars that will move (World.alive); the other rows get (0, 0) without running
        their networks, which a World ignores for cars that have crashed."""
        if live is None:
            return self._run(obs, True, _EVERY_ROW)
        live = np.asarray(live)
        if live.dtype != np.bool_ or live.shape != (len(self.genomes),):
            raise ValueError(f"live: {live.dtype} {live.shape}; expected bool "
                             f"({len(self.genomes)},)")
        return self._run(obs, True, live)


_EVERY_ROW = np.ones(0, dtype=bool)
"""The `live` that runs every network (an empty mask)."""


def _activate(h: np.ndarray, name: str) -> np.ndarray:
    if name == "tanh":
        return np.tanh(h)
    if name == "relu":
        return np.maximum(h, 0.0)
    if name == "sigmoid":
        return 1.0 / (1.0 + np.exp(-h))
    return h


def _forward_loop(genomes, sizes, biases, hidden, obs, out, as_actions):  # pragma: no cover
    """The generic forward, any shape: the reference that every kernel equals bit for bit
    (tests); the kernels do the same float64 operations in the same order."""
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


def _squash(v, hidden):  # pragma: no cover - runs compiled
    """A hidden layer's activation of one value, as _forward_loop has it (3: sigmoid)."""
    if hidden == 3:
        return 1.0 / (1.0 + math.exp(-v))
    if hidden == 1:
        return math.tanh(v)
    if hidden == 2:
        return max(v, 0.0)
    return v


def _sigmoid(v):  # pragma: no cover - runs compiled
    return 1.0 / (1.0 + math.exp(-v))


def _sized(shape, biases, hidden):
    """The forward of networks ``shape``, their sizes and offsets compile-time constants
    (the layer loop unrolled): 1.5 to 2 times as fast as _forward_loop."""
    layers = []
    offset = 0
    for n_in, n_out in zip(shape[:-1], shape[1:], strict=True):
        layers.append((n_in, n_out, offset, offset + n_in * n_out, len(layers) == len(shape) - 2))
        offset += n_in * n_out + (n_out if biases else 0)
    layers = tuple(layers)
    width, n_first, n_last = max(shape), shape[0], shape[-1]

    def forward(genomes, obs, out, as_actions, live):  # pragma: no cover - runs compiled
        a = np.empty(width)
        b = np.empty(width)
        every = live.shape[0] == 0
        for i in range(genomes.shape[0]):
            if not (every or live[i]):
                for j in range(n_last):
                    out[i, j] = 0.0
                continue
            g = genomes[i]
            for k in range(n_first):
                a[k] = obs[i, k]
            for layer in literal_unroll(layers):
                n_in, n_out, weights, bias, last = layer
                for j in range(n_out):
                    total = 0.0
                    for k in range(n_in):
                        total += a[k] * g[weights + k * n_out + j]
                    if biases:
                        total += g[bias + j]
                    b[j] = total
                for j in range(n_out):
                    a[j] = _sigmoid(b[j]) if last else _squash(b[j], hidden)
            for j in range(n_last):
                out[i, j] = a[j]
            if as_actions:
                out[i, 0] = 2.0 * a[0] - 1.0

    return forward


def _unrolled_6442(hidden):
    """The forward of the default networks, 6-4-4-2 without biases, written out: each sum in
    _forward_loop's order, from 0.0, values in registers (a third of its time)."""

    def forward(genomes, obs, out, as_actions, live):  # pragma: no cover - runs compiled
        every = live.shape[0] == 0
        for i in range(genomes.shape[0]):
            if not (every or live[i]):
                out[i, 0] = out[i, 1] = 0.0
                continue
            w = genomes[i]
            x0, x1, x2 = float(obs[i, 0]), float(obs[i, 1]), float(obs[i, 2])
            x3, x4, x5 = float(obs[i, 3]), float(obs[i, 4]), float(obs[i, 5])
            h0 = _squash(0.0 + x0 * w[0] + x1 * w[4] + x2 * w[8] + x3 * w[12] + x4 * w[16]
                         + x5 * w[20], hidden)
            h1 = _squash(0.0 + x0 * w[1] + x1 * w[5] + x2 * w[9] + x3 * w[13] + x4 * w[17]
                         + x5 * w[21], hidden)
            h2 = _squash(0.0 + x0 * w[2] + x1 * w[6] + x2 * w[10] + x3 * w[14] + x4 * w[18]
                         + x5 * w[22], hidden)
            h3 = _squash(0.0 + x0 * w[3] + x1 * w[7] + x2 * w[11] + x3 * w[15] + x4 * w[19]
                         + x5 * w[23], hidden)
            k0 = _squash(0.0 + h0 * w[24] + h1 * w[28] + h2 * w[32] + h3 * w[36], hidden)
            k1 = _squash(0.0 + h0 * w[25] + h1 * w[29] + h2 * w[33] + h3 * w[37], hidden)
            k2 = _squash(0.0 + h0 * w[26] + h1 * w[30] + h2 * w[34] + h3 * w[38], hidden)
            k3 = _squash(0.0 + h0 * w[27] + h1 * w[31] + h2 * w[35] + h3 * w[39], hidden)
            out[i, 0] = 0.0 + k0 * w[40] + k1 * w[42] + k2 * w[44] + k3 * w[46]
            out[i, 1] = 0.0 + k0 * w[41] + k1 * w[43] + k2 * w[45] + k3 * w[47]
        # the sigmoids in a pass of their own: exp is a call, and a call inside the sums
        # spilled the registers that hold them (a quarter of the time)
        for i in range(genomes.shape[0]):
            if every or live[i]:
                o0 = _sigmoid(out[i, 0])
                out[i, 0] = 2.0 * o0 - 1.0 if as_actions else o0
                out[i, 1] = _sigmoid(out[i, 1])

    return forward


@functools.cache
def _kernel(shape: tuple[int, ...], biases: bool, hidden: int):
    """The compiled forward(genomes, obs, out, as_actions, live) of networks ``shape``
    (live: the rows to run, or empty for all; the others get zeros);
    numba caches one per shape on disk (the closure's constants are in its key)."""
    plain = shape == (6, 4, 4, 2) and not biases
    return _compile(_unrolled_6442(hidden) if plain else _sized(shape, biases, hidden))


if NUMBA:
    from numba import literal_unroll, njit

    _forward = njit(cache=CACHE, nogil=True)(_forward_loop)
    _squash = njit(inline="always")(_squash)
    _sigmoid = njit(inline="always")(_sigmoid)
    _compile = njit(cache=CACHE, nogil=True)
