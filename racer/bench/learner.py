"""`racer bench td3|per`: TD3 gradient updates per second and one prioritized sample plus
priority update, on one core."""

from __future__ import annotations

import time

import numpy as np

from racer.agents.replay import PrioritizedReplayBuffer
from racer.bench.one_core import pin_to_one_core


def bench_td3(seconds: float = 3.0, batch: int = 512, seed: int = 0) -> dict:
    """TD3 gradient updates per second at the paper's batch of 512, on one core: twin
    critics, prioritized replay of 100,000 stored transitions (and, for comparison,
    uniform replay)."""
    from dataclasses import replace

    import torch
    from threadpoolctl import threadpool_limits

    from racer.agents.learner import TD3
    from racer.config import TD3Config

    pin_to_one_core()
    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")  # as racer train's TD3 runs (registry)
    rng = np.random.default_rng(seed)
    n = 100_000
    data = (rng.random((n, 6), dtype=np.float32), rng.uniform(-1, 1, (n, 2)).astype(np.float32),
            rng.standard_normal(n).astype(np.float32), rng.random((n, 6), dtype=np.float32),
            (rng.random(n) < 0.01).astype(np.float32))
    result = {}
    for name, prioritized in (("updates_per_s", True), ("updates_per_s_uniform", False)):
        learner = TD3(replace(TD3Config(), batch_size=batch, memory=n,
                              prioritized=prioritized), seed)
        learner.memory.add(*data)
        for _ in range(30):
            learner.update()
        count, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds / 2:
            learner.update()
            count += 1
        result[name] = round(count / (time.perf_counter() - start), 1)
    result["batch"] = batch
    return result


_CHUNK = 100_000  # rows per `add` while filling: big vectorized adds
_BLOCK = 20  # passes on one buffer before switching to the other


def _filled_buffer(size: int, rng: np.random.Generator, seed: int) -> PrioritizedReplayBuffer:
    """A prioritized buffer of capacity `size`, full of random transitions, with random
    priorities (so the tree is not flat)."""
    buffer = PrioritizedReplayBuffer(size, seed=seed)
    for start in range(0, size, _CHUNK):
        n = min(_CHUNK, size - start)
        buffer.add(rng.random((n, 6), dtype=np.float32), rng.random((n, 2), dtype=np.float32),
                   rng.random(n, dtype=np.float32), rng.random((n, 6), dtype=np.float32),
                   (rng.random(n) < 0.01).astype(np.float32))
    buffer.update_priorities(np.arange(size), rng.standard_normal(size))
    return buffer


def _one_pass(buffer: PrioritizedReplayBuffer, batch: int, td_errors: np.ndarray) -> float:
    """Seconds of one sample(batch) + update_priorities(batch) of those rows."""
    start = time.perf_counter()
    sampled = buffer.sample(batch)
    buffer.update_priorities(sampled.indices, td_errors)
    return time.perf_counter() - start


def bench_per(batch: int = 512, repeats: int = 200, seed: int = 0) -> dict:
    """Fill prioritized buffers to 10,000 and 1,000,000 transitions (random data, in big
    vectorized adds) and time one sample(batch) + update_priorities(batch) pass, median over
    `repeats` after a warm-up. Returns {"ms_at_10k": float, "ms_at_1m": float,
    "ratio": float, "batch": batch}.

    Each buffer's capacity is its size, so the sum tree is 14 levels deep at 10k and 20 at
    1M: the ratio shows the O(log N) cost plus the cache misses of the larger arrays.
    """
    pin_to_one_core()
    rng = np.random.default_rng(seed)
    sizes = (10_000, 1_000_000)
    buffers = [_filled_buffer(size, rng, seed) for size in sizes]
    td_errors = rng.standard_normal((len(sizes), repeats, batch))
    for buffer, rows in zip(buffers, td_errors, strict=True):  # warm-up
        for row in rows[: max(10, repeats // 10)]:
            _one_pass(buffer, batch, row)
    # both sizes are timed in alternating blocks, so a busy machine slows both alike
    times = np.empty((len(sizes), repeats))
    for block in range(0, repeats, _BLOCK):
        for k, buffer in enumerate(buffers):
            for i in range(block, min(block + _BLOCK, repeats)):
                times[k, i] = _one_pass(buffer, batch, td_errors[k, i])
    ms_10k, ms_1m = (float(np.median(t) * 1e3) for t in times)
    return {"ms_at_10k": round(ms_10k, 4), "ms_at_1m": round(ms_1m, 4),
            "ratio": round(ms_1m / ms_10k, 3), "batch": batch}
