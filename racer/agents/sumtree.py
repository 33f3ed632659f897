"""The sum tree under prioritized replay (racer.agents.replay): set a batch of leaves, find
the leaves of a batch of prefix sums, in O(B log P).

Why compiled: numpy's path costs a dozen array operations per tree level, 20 levels for a
memory of 1,000,000; with one update per car-step the paper's 5-car TD3 spent as long in
its memory as in its networks (``racer bench per``).
"""

from __future__ import annotations

import numpy as np

from racer.car.fast import CACHE, njit


def _set_leaves_py(tree: np.ndarray, offset: int, indices: np.ndarray,
                   values: np.ndarray) -> None:
    """The leaves in order (so a repeated index keeps its last value), then one level at a
    time every changed node's parent recomputed from its two children, as numpy's path. A
    level at a time, not a leaf's whole path at a time: the batch's loads at one level are
    independent, so the processor overlaps their cache misses (a tree of 1,000,000 leaves
    is 16 MB)."""
    nodes = indices + offset
    for j in range(len(nodes)):
        tree[nodes[j]] = values[j]
    while nodes[0] > 1:
        for j in range(len(nodes)):
            node = nodes[j] >> 1
            nodes[j] = node
            tree[node] = tree[2 * node] + tree[2 * node + 1]


def _descend_py(tree: np.ndarray, depth: int, sums: np.ndarray, guarded: bool) -> np.ndarray:
    """numpy's descent: all points a level at a time (see _set_leaves_py for why)."""
    s = sums.copy()
    nodes = np.ones(len(s), dtype=np.int64)
    for _ in range(depth):
        for j in range(len(s)):
            left = 2 * nodes[j]
            mass = tree[left]
            if s[j] >= mass and (not guarded or tree[left + 1] > 0.0):
                s[j] -= mass
                nodes[j] = left + 1
            else:
                nodes[j] = left
    return nodes


if njit is not None:
    _set_leaves = njit(cache=CACHE, nogil=True)(_set_leaves_py)
    _descend = njit(cache=CACHE, nogil=True)(_descend_py)
else:  # pragma: no cover - numpy's path serves
    _set_leaves = _descend = None


class SumTree:
    """A binary tree over `capacity` non-negative leaves, each node the sum of its children.

    Array-backed, float64: `tree` (2 * P,) with P = capacity rounded up to a power of two;
    the root is `tree[1]`, node k has children 2k and 2k + 1, leaf i is `tree[P + i]`.
    Leaves past `capacity` stay 0. `set` and `find` take whole batches: compiled with numba
    (a loop over the batch, each leaf's path in registers), or numpy's reference path (a loop
    over the log2(P) levels, the batch at once) where numba is off (``compiled=False``,
    RACER_NO_NUMBA=1); the two give the same tree and leaves, bit for bit.
    """

    def __init__(self, capacity: int, compiled: bool = True) -> None:
        self.compiled = compiled
        if capacity < 1:
            raise ValueError(f"sum tree capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        self.depth = (self.capacity - 1).bit_length()  # levels below the root
        self.leaf_offset = 1 << self.depth  # P
        self.tree = np.zeros(2 * self.leaf_offset, dtype=np.float64)

    @property
    def total(self) -> float:
        """Sum of all leaves."""
        return float(self.tree[1])

    @property
    def nbytes(self) -> int:
        return self.tree.nbytes

    def _check_indices(self, indices: np.ndarray) -> np.ndarray:
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        if indices.size and (indices.min() < 0 or indices.max() >= self.capacity):
            raise IndexError(f"sum tree leaf index out of [0, {self.capacity})")
        return indices

    def get(self, indices: np.ndarray) -> np.ndarray:
        """Leaf values (B,) float64 of leaves `indices` (B,)."""
        return self.tree[self._check_indices(indices) + self.leaf_offset]

    def set(self, indices: np.ndarray, values: np.ndarray | float) -> None:
        """Set leaves `indices` (B,) to `values` (B,) or a scalar, then recompute every
        ancestor from its two children. Where an index repeats, its last value wins.
        """
        indices = self._check_indices(indices)
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), indices.shape)
        if indices.size == 0:
            return
        if not np.all(np.isfinite(values)) or values.min() < 0:
            raise ValueError("sum tree values must be finite and non-negative")
        if _set_leaves is not None and self.compiled:
            _set_leaves(self.tree, self.leaf_offset, indices, np.ascontiguousarray(values))
            return
        # the last occurrence of each index: unique over the reversed arrays (numpy does not
        # promise which of repeated indices wins a fancy assignment)
        unique, first_in_reversed = np.unique(indices[::-1], return_index=True)
        nodes = unique + self.leaf_offset
        self.tree[nodes] = values[::-1][first_in_reversed]
        pairs = self.tree.reshape(-1, 2)  # row k: the children (2k, 2k + 1) of node k
        for _ in range(self.depth):
            nodes >>= 1
            # each parent is recomputed from its children, never changed by a delta, so a
            # parent listed twice (two of its leaves changed) is just written twice, the same
            children = np.take(pairs, nodes, axis=0)  # (B, 2)
            self.tree[nodes] = children[:, 0] + children[:, 1]

    def find(self, prefix_sums: np.ndarray) -> np.ndarray:
        """Leaf indices (B,) int64 whose cumulative range [c_{i-1}, c_i) holds each of
        `prefix_sums` (B,) in [0, total), i.e. what
        `np.searchsorted(np.cumsum(leaves), prefix_sums, side="right")` gives. A sum at or
        past the total gives the last leaf of positive value.

        All points descend together, one level at a time: at each node go right, less the
        left child's mass, when the sum is at least that mass.
        """
        s = np.array(prefix_sums, dtype=np.float64).reshape(-1)
        nodes = self._descend(s.copy(), guarded=False)
        # rounding can carry a sum just past a subtree's mass, onto an empty leaf at its end;
        # those rare points go down again, stepping right only into subtrees of positive mass
        empty = self.tree[nodes] <= 0.0
        if empty.any():
            nodes[empty] = self._descend(s[empty], guarded=True)
        return nodes - self.leaf_offset

    def _descend(self, s: np.ndarray, guarded: bool) -> np.ndarray:
        """Tree nodes (B,) of the leaves reached from the root by the sums `s` (B,) (spent)."""
        if _descend is not None and self.compiled:
            return _descend(self.tree, self.depth, s, guarded)
        nodes = np.ones(s.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = nodes << 1
            left_mass = self.tree[left]
            go_right = s >= left_mass
            if guarded:
                go_right &= self.tree[left + 1] > 0.0
            s -= left_mass * go_right
            nodes = left + go_right
        return nodes
