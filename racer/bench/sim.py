"""`racer bench sim`: car-steps and ticks per second of the simulation, random networks
driving every car, on one core."""

from __future__ import annotations

import time

import numpy as np

from racer.agents.mlp import MLPPopulation
from racer.bench.one_core import pin_to_one_core
from racer.track import generate_track
from racer.track.generate import place_every_tile
from racer.world import EPISODE_TICKS, World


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
        ended = None
        if world.n_alive < live or world.tick >= timeout:  # a track may be over
            over = result.tracks_done.tolist()  # a few bools: cheaper in Python than numpy
            ended = [t for t, done in enumerate(over) if done] if True in over else None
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

