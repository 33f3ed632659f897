"""`racer bench sim|per|td3`: how fast the simulation, prioritized replay and TD3's updates
run on this machine, on one core (`racer bench env`, the vector environment: racer.env.bench)."""

from __future__ import annotations

import os
import time

import numpy as np

from racer.agents.mlp import MLPPopulation
from racer.agents.replay import PrioritizedReplayBuffer
from racer.track import generate_track
from racer.track.generate import place_every_tile
from racer.world import EPISODE_TICKS, World


def pin_to_one_core() -> None:
    """Benchmarks run on one core, so figures compare across machines and runs."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def bench_sim(cars: int = 40, seconds: float = 3.0, seed: int = 0,
              backend: str = "auto", tracks: int = 1, breakdown: bool = False) -> dict:
    """Drive `cars` random 6-4-4-2 networks (weights uniform in [-0.5, 0.5], linear hidden
    layers, sigmoid outputs) on each of `tracks` tracks, all in one World, for `seconds` of
    wall time; a track's cars start again, on a fresh seeded track with fresh networks,
    whenever all of them have crashed or 1200 ticks have passed. The tracks are made inside
    the timing, `tracks` at a time as training makes a generation's (the pieces placed on
    their cells beforehand, once a process). Counts the steps of live cars.

    breakdown: also time every World.step and network call and split each into a cost a
    tick and a cost a live car (see _breakdown); the timers slow the run a little.
    """
    pin_to_one_core()
    rng = np.random.default_rng(seed)
    n = cars * tracks
    world = World([generate_track(seed + t) for t in range(tracks)], n, backend=backend)
    brains = MLPPopulation.random(rng, n)
    shape = (cars, brains.genomes.shape[1])
    for _ in range(20):  # compile and warm the caches outside the timing
        world.step(brains.act(world.observe()))
    place_every_tile()

    upcoming = iter(())  # fresh tracks, seeds seed + tracks on, made `tracks` at a time
    track_seed = seed + tracks
    car_steps = ticks = episodes = 0
    new_tracks_s = 0.0  # of the wall time, making fresh tracks and putting cars on them
    timings = [] if breakdown else None  # (live cars, network s, World.step s) a tick
    obs = world.reset()
    timeout = EPISODE_TICKS  # the tick at which the longest-racing track runs out of time
    start = time.perf_counter()
    deadline = start + seconds
    while True:
        live = world.n_alive
        if timings is None:
            result = world.step(brains.act(obs, world.alive))
        else:
            began = time.perf_counter()
            actions = brains.act(obs, world.alive)
            acted = time.perf_counter()
            result = world.step(actions)
            timings.append((live, acted - began, time.perf_counter() - acted))
        car_steps += live
        ticks += 1
        obs = result.obs
        timed_out = world.tick >= timeout
        ended = None
        if tracks == 1:  # today's loop: over when every car has crashed or time is up
            ended = [0] if world.n_alive == 0 or timed_out else None
        elif timed_out or world.n_alive < live:  # a track may be over (a car crashed)
            ended = _over(world, cars, timed_out)
        if ended:
            episodes += len(ended)
            if time.perf_counter() >= deadline:
                break
            began = time.perf_counter()
            fresh = []
            for _ in ended:
                track = next(upcoming, None)
                if track is None:  # made in a batch, as a generation's tracks are
                    upcoming = iter([generate_track(track_seed + j) for j in range(tracks)])
                    track_seed += tracks
                    track = next(upcoming)
                fresh.append(track)
            obs = world.reset_tracks(ended, fresh)
            new_tracks_s += time.perf_counter() - began
            for t in ended:  # as MLPPopulation.random draws them
                brains.genomes[t * cars:(t + 1) * cars] = rng.uniform(-0.5, 0.5, size=shape)
            timeout = world.tick - int(world.track_ticks.max()) + EPISODE_TICKS
        elif ticks % 256 == 0 and time.perf_counter() >= deadline:
            break
    wall = time.perf_counter() - start
    figures = {
        "car_steps_per_s": round(car_steps / wall),
        "ticks_per_s": round(ticks / wall),
        "cars": n,
        "tracks": tracks,
        "wall_s": round(wall, 3),
        "episodes": episodes,
        "mean_alive": round(car_steps / max(ticks, 1), 2),
        "new_tracks_s": round(new_tracks_s, 3),
        "backend": world.backend,
    }
    if timings is not None:
        figures.update(_breakdown(np.array(timings), new_tracks_s, episodes, car_steps))
    return figures


def _breakdown(timings: np.ndarray, new_tracks_s: float, episodes: int,
               car_steps: int) -> dict:
    """Where bench sim's time goes, from (live cars, network s, World.step s) a tick: each
    call's time fitted (least squares) as a cost a tick, whatever its live cars (the call,
    its checks, the crashed cars' rows), plus a cost a live car; and a fresh track's cost,
    also as its share of a car-step. A live car-step costs step_ns + network_ns + fresh_ns
    all told; a tick adds step_us + network_us, spread over its live cars."""
    live = timings[:, 0]
    fit = np.linalg.lstsq(np.stack([np.ones_like(live), live], axis=1), timings[:, 1:],
                          rcond=None)[0]
    return {
        "network_us_a_tick": round(float(fit[0, 0]) * 1e6, 2),
        "network_ns_a_live_car": round(float(fit[1, 0]) * 1e9, 1),
        "step_us_a_tick": round(float(fit[0, 1]) * 1e6, 2),
        "step_ns_a_live_car": round(float(fit[1, 1]) * 1e9, 1),
        "fresh_track_us": round(new_tracks_s / max(episodes, 1) * 1e6, 1),
        "fresh_ns_a_car_step": round(new_tracks_s / max(car_steps, 1) * 1e9, 1),
    }


def _over(world: World, cars: int, timed_out: bool) -> list[int]:
    """The tracks of a bench World (``cars`` cars each) whose cars have all crashed or, when
    ``timed_out``, whose time is up."""
    alive = world.alive.tobytes()  # a byte a car: is there a live one in each track's block?
    late = (world.track_ticks >= EPISODE_TICKS).tolist() if timed_out else None
    return [t for t in range(world.n_tracks)
            if alive.find(1, t * cars, (t + 1) * cars) < 0 or (late is not None and late[t])]


def checked(*, cars: int, seconds: float, seed: int, tracks: int, envs: int) -> None:
    """RacerError, in one line naming the option, for a benchmark's option out of range."""
    from racer.config import MAX_NETWORKS
    from racer.errors import RacerError

    for name, value, top in (("cars", cars, MAX_NETWORKS), ("tracks", tracks, 1000),
                             ("envs", envs, 4096)):
        if not 1 <= value <= top:
            raise RacerError(f"--{name} {value}: must be a whole number of at least 1 and at "
                             f"most {top:,}")
    if cars * tracks > MAX_NETWORKS:
        raise RacerError(f"--cars {cars} --tracks {tracks}: {cars * tracks:,} cars; allowed: "
                         f"at most {MAX_NETWORKS:,} in all")
    if seed is not None and not 0 <= seed < 2**31:
        raise RacerError(f"--seed {seed}: must be a whole number in [0, 2**31)")
    if not 0 < seconds <= 3600:  # NaN and infinity fail too
        raise RacerError(f"--seconds {seconds:g}: must be a number above 0 and at most "
                         "3600 (an hour)")


def run(what: str, *, cars: int, seconds: float, seed: int, backend: str,
        tracks: int, breakdown: bool = False) -> dict:
    """`racer bench sim|per|td3`: the figures of one benchmark (`env`, which times racer.env,
    a layer above this one, is racer.env.bench)."""
    if what == "per":
        return bench_per(seed=seed)
    if what == "sim":
        return bench_sim(cars=cars, seconds=seconds, seed=seed, backend=backend, tracks=tracks,
                         breakdown=breakdown)
    return bench_td3(seconds=seconds, seed=seed)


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
