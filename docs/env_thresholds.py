"""The reward thresholds of racer/Race-v0 and racer/RaceProgress-v0 (racer.REWARD_THRESHOLDS):
the pursuit driver (the scripted reference, practising each track first as
``racer eval --agent pursuit`` does) drives through racer/RaceProgress-v0; an episode's
progress rewards sum to its RaceProgress-v0 return, and its final ``info["score"]`` is its
Race-v0 return (1 a checkpoint). On the 30 eval tracks (seeds 0..29) and on N tracks of the
training set (``reset(seed=i)``, i < N).

    .venv/bin/python docs/env_thresholds.py --train 200

Prints one JSON object: per set, ``tracks``, ``checkpoints`` and ``progress`` (mean
returns), ``laps`` (mean laps: (checkpoints - 1) / K) and ``crash_share``. Measured: eval 117.6 /
1145.2 (2.58 laps, no crash), train (200) 119.9 / 1155.7 (2.68 laps, no crash).
"""

from __future__ import annotations

import argparse
import json

import gymnasium
import numpy as np

import racer
from racer.agents.pursuit import PursuitController


def drive(env: gymnasium.Env, reset: dict) -> tuple[int, float, float, bool]:
    """One pursuit episode: its checkpoints, progress return, laps ((checkpoints - 1) / K:
    the spawn's checkpoint counts first) and
    whether it crashed."""
    _, info = env.reset(**reset)
    world = env.unwrapped.world
    driver = PursuitController(world.track)
    total, done = 0.0, False
    while not done:
        action = driver.act_world(world)[0].astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    return info["score"], total, (info["score"] - 1) / info["checkpoints_per_lap"], info["crashed"]


def summary(rows: list[tuple[int, float, float, bool]]) -> dict:
    a = np.array(rows, dtype=float)
    return {"tracks": len(rows), "checkpoints": round(a[:, 0].mean(), 2),
            "progress": round(a[:, 1].mean(), 2), "laps": round(a[:, 2].mean(), 3),
            "crash_share": round(a[:, 3].mean(), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--train", type=int, default=200, help="tracks of the training set")
    args = parser.parse_args()
    env = gymnasium.make(racer.PROGRESS_ENV_ID)
    evals = [drive(env, {"options": {"track_seed": s}}) for s in range(30)]
    train = [drive(env, {"seed": i}) for i in range(args.train)]
    print(json.dumps({"eval": summary(evals), "train": summary(train),
                      "thresholds": racer.REWARD_THRESHOLDS}))


if __name__ == "__main__":
    main()
