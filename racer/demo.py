"""A headless race: the pursuit driver and random networks share one track for 30 s.

`racer play` runs it until the desktop window lands; it shows the pluggable brains at
work: car 0 follows the scripted pursuit driver, the others random 6-4-4-2 networks.
"""

from __future__ import annotations

import time

import numpy as np

from racer.agents.mlp import MLPPopulation
from racer.agents.pursuit import PursuitDriver
from racer.track import Track, generate_track
from racer.world import TICKS_PER_SECOND, World


def headless_race(seed: int = 0, cars: int = 40, ticks: int = 1200,
                  track_file: str | None = None) -> dict:
    """Run the race; returns the figures and a one-paragraph summary."""
    track = Track.from_file(track_file) if track_file else generate_track(seed)
    world = World(track, cars, max_ticks=ticks)
    pursuit = PursuitDriver(track)
    networks = MLPPopulation.random(np.random.default_rng(seed), max(cars - 1, 1))
    obs = world.observe()
    start = time.perf_counter()
    while True:
        actions = np.empty((cars, 2))
        actions[0] = pursuit.act(world.x[:1], world.y[:1], world.angle[:1], world.speed[:1])[0]
        if cars > 1:
            actions[1:] = networks.act(obs[1:])
        result = world.step(actions)
        obs = result.obs
        if result.done:
            break
    wall = time.perf_counter() - start
    k = len(track.checkpoints)
    best_random = int(world.score[1:].max()) if cars > 1 else 0
    source = track_file or f"seed {seed}"
    state = "running" if world.alive[0] else "crashed"
    summary = (
        f"Headless race on track {source}: {k} checkpoints a lap, "
        f"{track.lap_length:.0f} px, {world.tick / TICKS_PER_SECOND:.1f} s simulated "
        f"in {wall:.2f} s.\n"
        f"  pursuit driver: {int(world.score[0])} checkpoints "
        f"({int(world.score[0]) // k} full laps), {state}\n"
        f"  best of {cars - 1} random networks: {best_random} checkpoints; "
        f"{int(world.alive[1:].sum())} still running\n"
        "The desktop window is not built yet: this was the same loop, headless."
    )
    return {
        "track": source,
        "checkpoints_per_lap": k,
        "ticks": world.tick,
        "pursuit_score": int(world.score[0]),
        "best_random_score": best_random,
        "wall_s": round(wall, 3),
        "summary": summary,
    }
