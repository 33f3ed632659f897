"""The headless training demo: what `racer` shows where no screen exists.

Ten generations of evolution on fresh tracks, a line per generation, then the best
network of the last one against the scripted pursuit driver on five tracks it never saw.
"""

from __future__ import annotations

import time

from racer.agents.evolution import Evolution
from racer.agents.network import NetworkBrain
from racer.agents.pursuit import PursuitBrain
from racer.config import Config
from racer.track import Track
from racer.training.evaluate import evaluate, evaluation_tracks
from racer.training.session import Session


def headless_demo(seed: int = 0, generations: int = 10, track: Track | None = None) -> str:
    """Train, evaluate, and return the report as text."""
    config = Config()
    brain = Evolution(config.evolution, seed, config.car)
    session = Session(brain, seed, track=track)
    lines = [f"Evolution, {config.evolution.population} cars, "
             f"{config.evolution.tracks_per_generation} tracks a generation, seed {seed}:"]
    start = time.perf_counter()
    for row in session.run(generations):
        lines.append(f"  generation {row['index'] + 1:2d}: best car {row['max']:6.1f}, "
                     f"mean {row['mean']:5.1f} checkpoints a track")
    wall = time.perf_counter() - start
    minutes = generations * config.evolution.tracks_per_generation * 30 / 60
    tracks = [track] if track is not None else evaluation_tracks(5, 0)
    learned = evaluate(NetworkBrain(brain.best, config.car), tracks)
    pursuit = evaluate(PursuitBrain(1), tracks)
    lines += [
        f"{generations} generations in {wall:.1f} s: {minutes:.0f} simulated minutes a car.",
        f"On {len(tracks)} unseen track(s): the best network {learned['mean']:.1f} checkpoints, "
        f"the scripted pursuit driver {pursuit['mean']:.1f}.",
        "For more: racer train --generations 50, then racer eval runs/<run>.",
    ]
    return "\n".join(lines)
