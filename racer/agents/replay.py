"""Replay memory for TD3 / DDPG: uniform, and proportional prioritized (Schaul et al. 2016).

A transition is one car's step: `obs (6,)`, `action (2,)`, `reward`, `next_obs (6,)`, and
`done` = 1.0 when that car's episode ended by a crash (no bootstrap from `next_obs`); an
episode cut by the time limit is not done. Every car of the world adds its transition of a
tick in one call, so `add` takes `n` rows at once.

Storage is preallocated float32 arrays, a ring of `capacity` rows: the newest rows overwrite
the oldest. Nothing is stored per transition as a Python object, and `add`, `sample` and the
priority updates are a few vectorized numpy operations.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from racer.agents.base import MISSING, restore_random_state, saved_count, saved_floats, saved_number
from racer.agents.sumtree import SumTree


@dataclass(frozen=True, slots=True)
class Batch:
    """A sampled mini-batch of B transitions.

    obs (B, obs_size), actions (B, action_size), rewards (B,), next_obs (B, obs_size),
    dones (B,): float32; indices (B,) int64: the rows in the buffer, to hand back to
    `update_priorities`; weights (B,) float32: importance-sampling weights (all ones for
    the uniform buffer).
    """

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    dones: np.ndarray
    indices: np.ndarray
    weights: np.ndarray


def _rng_to_array(rng: np.random.Generator) -> np.ndarray:
    """The generator's state as JSON bytes in a uint8 array: saves without pickle."""
    return np.frombuffer(json.dumps(rng.bit_generator.state).encode(), dtype=np.uint8).copy()


def _aligned_zeros(rows: int, width: int) -> np.ndarray:
    """A zeroed float32 array (rows, width) whose first row starts on a 64-byte boundary."""
    raw = np.zeros(rows * width + 16, dtype=np.float32)
    offset = (-raw.ctypes.data % 64) // raw.itemsize
    return raw[offset:offset + rows * width].reshape(rows, width)


class ReplayBuffer:
    """Uniform replay: preallocated float32 arrays, a ring of `capacity`.

    Arrays (row i is one transition; rows `[0, len)` are valid):
        obs (capacity, obs_size), actions (capacity, action_size), rewards (capacity,),
        next_obs (capacity, obs_size), dones (capacity,): all float32, column views of one
        (capacity, 2 * obs_size + action_size + 2) array, so a transition is one contiguous
        row (64 bytes for the car's 6 + 2 + 1 + 6 + 1 floats) and a sample reads it at once.
    `position` is the row the next transition goes into.
    """

    def __init__(self, capacity: int, obs_size: int = 6, action_size: int = 2,
                 seed: int = 0) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs_size = int(obs_size)
        self.action_size = int(action_size)
        # one row of 16 float32 (64 bytes: one cache line) per transition, so a sampled row
        # costs one memory access; the fields are column views of it
        width = 2 * self.obs_size + self.action_size + 2
        self._data = _aligned_zeros(self.capacity, width)  # (capacity, width)
        o, a = self.obs_size, self.action_size
        self.obs = self._data[:, :o]  # (capacity, obs_size)
        self.actions = self._data[:, o:o + a]  # (capacity, action_size)
        self.rewards = self._data[:, o + a]  # (capacity,)
        self.next_obs = self._data[:, o + a + 1:2 * o + a + 1]  # (capacity, obs_size)
        self.dones = self._data[:, 2 * o + a + 1]  # (capacity,)
        self.position = 0
        self._size = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self._size

    @property
    def nbytes(self) -> int:
        """Total bytes of the preallocated arrays."""
        return self._data.nbytes

    def _arrays(self) -> list[np.ndarray]:
        """The field views, in `add`'s argument order."""
        return [self.obs, self.actions, self.rewards, self.next_obs, self.dones]

    def add(self, obs: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
            next_obs: np.ndarray, dones: np.ndarray) -> None:
        """Store n transitions at once: obs (n, obs_size), actions (n, action_size),
        rewards (n,), next_obs (n, obs_size), dones (n,) (1.0 = crashed: no bootstrap).
        Past `capacity` the oldest rows are overwritten; the result is the same as adding
        the n rows one at a time (so if n > capacity only the last `capacity` remain).
        """
        rows = self._check_rows(obs, actions, rewards, next_obs, dones)
        n = len(rows[2])
        if n == 0:
            return
        if n > self.capacity:  # the first n - capacity rows would be overwritten at once
            self.position = (self.position + n - self.capacity) % self.capacity
            rows = [r[n - self.capacity:] for r in rows]
            n = self.capacity
        indices = self._write(rows, n)
        self._on_added(indices)

    def _check_rows(self, obs: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
                    next_obs: np.ndarray, dones: np.ndarray) -> list[np.ndarray]:
        """The five fields as float32 arrays of consistent shapes, or a ValueError."""
        obs = np.asarray(obs, dtype=np.float32)
        actions = np.asarray(actions, dtype=np.float32)
        rewards = np.asarray(rewards, dtype=np.float32).reshape(-1)
        next_obs = np.asarray(next_obs, dtype=np.float32)
        dones = np.asarray(dones, dtype=np.float32).reshape(-1)
        n = len(rewards)
        expected = {"obs": (obs, (n, self.obs_size)),
                    "actions": (actions, (n, self.action_size)),
                    "next_obs": (next_obs, (n, self.obs_size)), "dones": (dones, (n,))}
        for name, (array, shape) in expected.items():
            if array.shape != shape:
                raise ValueError(f"replay: {name} has shape {array.shape}, expected {shape}")
        return [obs, actions, rewards, next_obs, dones]

    def _write(self, rows: list[np.ndarray], n: int) -> np.ndarray:
        """Copy n <= capacity rows into the ring (at most two slices); return their rows."""
        start = self.position
        first = min(n, self.capacity - start)  # rows before the ring wraps
        for target, source in zip(self._arrays(), rows, strict=True):
            target[start:start + first] = source[:first]
            target[:n - first] = source[first:]
        self.position = (start + n) % self.capacity
        self._size = min(self._size + n, self.capacity)
        return (start + np.arange(n, dtype=np.int64)) % self.capacity

    def _on_added(self, indices: np.ndarray) -> None:
        """Hook for subclasses: rows `indices` (n,) now hold new transitions."""

    def _gather(self, indices: np.ndarray, weights: np.ndarray) -> Batch:
        """The Batch of rows `indices` (B,) with importance weights `weights` (B,)."""
        rows = np.take(self._data, indices, axis=0)  # (B, width): one gather of whole rows
        o, a = self.obs_size, self.action_size
        return Batch(obs=np.ascontiguousarray(rows[:, :o]),
                     actions=np.ascontiguousarray(rows[:, o:o + a]),
                     rewards=np.ascontiguousarray(rows[:, o + a]),
                     next_obs=np.ascontiguousarray(rows[:, o + a + 1:2 * o + a + 1]),
                     dones=np.ascontiguousarray(rows[:, 2 * o + a + 1]),
                     indices=indices, weights=weights)

    def _check_nonempty(self) -> None:
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")

    def sample(self, batch_size: int) -> Batch:
        """`batch_size` transitions uniformly at random, with replacement; weights are ones."""
        self._check_nonempty()
        indices = self.rng.integers(0, self._size, size=batch_size, dtype=np.int64)
        return self._gather(indices, np.ones(batch_size, dtype=np.float32))

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Uniform replay has no priorities: nothing to do."""

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything needed to restore the buffer, as plain arrays (`np.savez` without pickle):
        the valid rows `[0, len)` of each array, `position`, `size`, `capacity` and the
        random generator's state (JSON bytes as uint8).
        """
        n = self._size
        return {"obs": self.obs[:n].copy(), "actions": self.actions[:n].copy(),
                "rewards": self.rewards[:n].copy(), "next_obs": self.next_obs[:n].copy(),
                "dones": self.dones[:n].copy(),
                "position": np.array(self.position, dtype=np.int64),
                "size": np.array(n, dtype=np.int64),
                "capacity": np.array(self.capacity, dtype=np.int64),
                "rng": _rng_to_array(self.rng)}

    def load_state_dict(self, state: dict[str, np.ndarray], source: str = "") -> None:
        """Restore from `state_dict()`. ValueError, naming ``source`` + the key, unless every
        array is as `state_dict` writes it: the capacity this buffer's, size and position
        whole numbers in range (position = size until the ring is full), the rows `size`
        finite float rows of the fields' widths (dones 0 or 1), the generator's state."""
        def key(name: str) -> str:
            return source + name

        capacity = saved_count(state.get("capacity", MISSING), key("capacity"))
        if capacity != self.capacity:
            raise ValueError(f"saved replay has capacity {capacity}, this one {self.capacity}")
        n = saved_count(state.get("size", MISSING), key("size"), capacity + 1)
        position = saved_count(state.get("position", MISSING), key("position"), capacity)
        if n < capacity and position != n:
            raise ValueError(f"{key('position')} = {position} with {key('size')} = {n}; "
                             f"allowed: {n}, the next row (the ring is not full yet)")
        o, a = self.obs_size, self.action_size
        shapes = {"obs": (n, o), "actions": (n, a), "rewards": (n,), "next_obs": (n, o),
                  "dones": (n,)}
        rows = [saved_floats(state.get(name, MISSING), key(name), shape)
                for name, shape in shapes.items()]
        if n and not np.isin(rows[4], (0.0, 1.0)).all():
            raise ValueError(f"{key('dones')} holds values other than 0 and 1; allowed: 1.0 "
                             "for a crash, else 0.0")
        restore_random_state(self.rng, state.get("rng", MISSING), key("rng"))
        for target, source_rows in zip(self._arrays(), rows, strict=True):
            target[:n] = source_rows
        self._size = n
        self.position = position


class PrioritizedReplayBuffer(ReplayBuffer):
    """Proportional prioritized replay (Schaul et al. 2016) on a sum tree.

    Transition i has priority p_i = (|delta_i| + epsilon) ** alpha (delta: its last TD error)
    and is drawn with probability P(i) = p_i / sum_k p_k. New transitions enter with the
    largest priority seen so far (1.0 at first), so each is replayed at least once soon.
    A batch carries importance-sampling weights w_i = (N * P(i)) ** -beta / max_j w_j
    (N = len, max over the batch); beta anneals linearly from `beta` to `beta_final` over
    `beta_steps` calls of `sample()`, then stays there.
    """

    def __init__(self, capacity: int, obs_size: int = 6, action_size: int = 2,
                 alpha: float = 0.6, beta: float = 0.4, beta_final: float = 1.0,
                 beta_steps: int = 100_000, epsilon: float = 1e-6, seed: int = 0) -> None:
        if alpha < 0 or beta < 0 or beta_final < 0 or beta_steps < 0 or epsilon <= 0:
            raise ValueError("prioritized replay needs alpha, beta, beta_final, beta_steps >= 0 "
                             "and epsilon > 0")
        super().__init__(capacity, obs_size, action_size, seed)
        self.alpha = float(alpha)
        self.beta_start = float(beta)
        self.beta_final = float(beta_final)
        self.beta_steps = int(beta_steps)
        self.epsilon = float(epsilon)
        self.tree = SumTree(self.capacity)  # leaf i: priority p_i of row i
        self.max_priority = 1.0
        self.sample_calls = 0

    @property
    def nbytes(self) -> int:
        """Total bytes of the transition arrays and the sum tree."""
        return super().nbytes + self.tree.nbytes

    @property
    def beta(self) -> float:
        """The beta the next `sample()` uses."""
        if self.beta_steps == 0:
            return self.beta_final
        fraction = min(self.sample_calls / self.beta_steps, 1.0)
        return self.beta_start + (self.beta_final - self.beta_start) * fraction

    def _on_added(self, indices: np.ndarray) -> None:
        self.tree.set(indices, self.max_priority)

    def sample(self, batch_size: int) -> Batch:
        """Stratified proportional sampling: the total priority is cut into `batch_size`
        equal segments and one point is drawn uniformly in each; all points descend the
        sum tree together. Weights (B,) float32 as in the class docstring.
        """
        self._check_nonempty()
        beta = self.beta
        self.sample_calls += 1
        total = self.tree.total
        segment = total / batch_size
        points = (np.arange(batch_size) + self.rng.random(batch_size)) * segment
        np.minimum(points, np.nextafter(total, 0.0), out=points)
        indices = self.tree.find(points)
        probabilities = self.tree.tree[indices + self.tree.leaf_offset] / total  # P(i)
        weights = (self._size * probabilities) ** -beta
        weights /= weights.max()
        return self._gather(indices, weights.astype(np.float32))

    def priorities(self, indices: np.ndarray) -> np.ndarray:
        """Current priorities p_i (B,) float64 of rows `indices` (B,)."""
        return self.tree.get(indices)

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set p_i = (|td_i| + epsilon) ** alpha for rows `indices` (B,), td_errors (B,).
        A row that appears twice keeps its last TD error.
        """
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        td_errors = np.asarray(td_errors, dtype=np.float64).reshape(-1)
        if indices.shape != td_errors.shape:
            raise ValueError(f"update_priorities: {indices.shape[0]} indices but "
                             f"{td_errors.shape[0]} TD errors")
        if indices.size and (indices.max() >= self._size):
            raise IndexError(f"update_priorities: row {indices.max()} was never filled "
                             f"(len {self._size})")
        if not np.all(np.isfinite(td_errors)):
            raise ValueError("update_priorities: TD errors must be finite (got NaN or inf)")
        priorities = (np.abs(td_errors) + self.epsilon) ** self.alpha
        self.tree.set(indices, priorities)
        if priorities.size:
            self.max_priority = max(self.max_priority, float(priorities.max()))

    def state_dict(self) -> dict[str, np.ndarray]:
        """The uniform buffer's state plus `priorities` (len,), `max_priority` and
        `sample_calls` (the beta schedule's progress).
        """
        state = super().state_dict()
        state["priorities"] = self.tree.get(np.arange(self._size)).copy()
        state["max_priority"] = np.array(self.max_priority, dtype=np.float64)
        state["sample_calls"] = np.array(self.sample_calls, dtype=np.int64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray], source: str = "") -> None:
        """Restore from `state_dict()`, priorities and beta schedule included: ValueError
        as the uniform buffer's, and for priorities that are not one finite number >= 0 a
        row, at most `max_priority` (itself finite and >= 1, where it starts)."""
        size = saved_count(state.get("size", MISSING), source + "size", self.capacity + 1)
        max_priority = saved_number(state.get("max_priority", MISSING), source + "max_priority",
                                    1.0)
        priorities = saved_floats(state.get("priorities", MISSING), source + "priorities",
                                  (size,), np.float64, 0.0, max_priority)
        sample_calls = saved_count(state.get("sample_calls", MISSING), source + "sample_calls")
        super().load_state_dict(state, source)
        self.tree.tree[:] = 0.0
        self.tree.set(np.arange(self._size), priorities)
        self.max_priority = max_priority
        self.sample_calls = sample_calls
