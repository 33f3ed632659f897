"""`racer bench ...`: how fast the simulation runs on this machine, on one core."""

from __future__ import annotations

import os
import time

import numpy as np

from racer.agents.mlp import MLPPopulation
from racer.track import generate_track
from racer.world import World


def pin_to_one_core() -> None:
    """Benchmarks run on one core, so figures compare across machines and runs."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def bench_sim(cars: int = 40, seconds: float = 3.0, seed: int = 0,
              backend: str = "auto") -> dict:
    """Drive `cars` random 6-4-4-2 networks (weights uniform in [-0.5, 0.5], linear hidden
    layers, sigmoid outputs) for `seconds` of wall time; a fresh seeded track and fresh
    cars whenever all have crashed or 1200 ticks have passed. Counts the steps of live cars.
    """
    pin_to_one_core()
    rng = np.random.default_rng(seed)
    world = World(generate_track(seed), cars, backend=backend)
    brains = MLPPopulation.random(rng, cars)
    for _ in range(20):  # compile and warm the caches outside the timing
        world.step(brains.act(world.observe()))

    track_seed = seed
    car_steps = ticks = episodes = 0
    obs = world.reset()
    start = time.perf_counter()
    deadline = start + seconds
    while True:
        live = world.n_alive
        result = world.step(brains.act(obs))
        car_steps += live
        ticks += 1
        obs = result.obs
        if result.done:
            episodes += 1
            if time.perf_counter() >= deadline:
                break
            track_seed += 1
            obs = world.reset(generate_track(track_seed))
            brains = MLPPopulation.random(rng, cars)
        elif ticks % 256 == 0 and time.perf_counter() >= deadline:
            break
    wall = time.perf_counter() - start
    return {
        "car_steps_per_s": round(car_steps / wall),
        "ticks_per_s": round(ticks / wall),
        "cars": cars,
        "wall_s": round(wall, 3),
        "episodes": episodes,
        "mean_alive": round(car_steps / max(ticks, 1), 2),
        "backend": world.backend,
    }
