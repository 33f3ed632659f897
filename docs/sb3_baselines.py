"""Baselines from stable-baselines3 on racer/Race-v0: TD3, SAC and PPO, several seeds each,
the same progress reward and network size as racer's TD3, the same evaluation (one car,
30 s, on the 30 tracks of seeds 0-29 that training never sees). Each run is a Ray task,
on a local Ray cluster or an existing one (--address), one core each.

    .venv/bin/python docs/sb3_baselines.py --steps 30000 --seeds 10 11 12 \
        --out docs/results/sb3_baselines.csv

Writes one CSV row per run: algo, seed, steps, eval mean, median, lap_share, crash_share,
train_wall_s.
"""

from __future__ import annotations

import argparse
import csv
import io
import time
from pathlib import Path

COLUMNS = ("algo", "seed", "steps", "eval_mean", "eval_median", "lap_share", "crash_share",
           "train_wall_s")


def run(algo: str, seed: int, steps: int) -> dict:
    """Train one SB3 model and evaluate it as racer evaluates its own."""
    import gymnasium
    import numpy as np
    import stable_baselines3
    import torch
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    import racer.env  # noqa: F401  (registers racer/Race-v0)
    from racer.agents.base import Brain
    from racer.training.evaluate import evaluate, evaluation_tracks

    class SB3Brain(Brain):
        """An SB3 policy as a racer brain, so racer's own evaluation scores it."""

        def __init__(self, model) -> None:
            self.model, self.n_cars = model, 1

        def act(self, obs: np.ndarray) -> np.ndarray:
            return self.model.predict(obs, deterministic=True)[0].astype(np.float64)

    torch.set_num_threads(1)
    env = gymnasium.make("racer/Race-v0", reward="progress", crash_penalty=5.0)
    common = {"policy_kwargs": {"net_arch": [32, 32]}, "seed": seed, "verbose": 0}
    if algo == "ppo":
        model = stable_baselines3.PPO("MlpPolicy", env, learning_rate=3e-4, **common)
    else:
        noise = OrnsteinUhlenbeckActionNoise(np.zeros(2), 0.2 * np.ones(2), theta=0.15, dt=1.0)
        cls = stable_baselines3.TD3 if algo == "td3" else stable_baselines3.SAC
        extra = {"action_noise": noise} if algo == "td3" else {}
        model = cls("MlpPolicy", env, learning_rate=3e-4, batch_size=256,
                    learning_starts=1000, **extra, **common)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - start
    result = evaluate(SB3Brain(model), evaluation_tracks(30, 0))
    return {"algo": algo, "seed": seed, "steps": steps, "eval_mean": result["mean"],
            "eval_median": result["median"], "lap_share": result["lap_share"],
            "crash_share": result["crash_share"], "train_wall_s": round(wall, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[10, 11, 12])
    parser.add_argument("--algos", nargs="+", default=["td3", "sac", "ppo"],
                        choices=["td3", "sac", "ppo"])
    parser.add_argument("--address", help="an existing Ray cluster (default: a local one)")
    parser.add_argument("--out", type=Path, default=Path("docs/results/sb3_baselines.csv"))
    args = parser.parse_args()
    import ray

    ray.init(address=args.address or "local", include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1)(run)
    rows = ray.get([task.remote(a, s, args.steps) for a in args.algos for s in args.seeds])
    ray.shutdown()
    text = io.StringIO()
    writer = csv.DictWriter(text, COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text.getvalue())
    print(text.getvalue(), end="")


if __name__ == "__main__":
    main()
