"""stable-baselines3's TD3 on racer/Race-v0, on the budget of racer's own TD3 run, then the
same evaluation: one car, 30 s, on the 30 tracks of seeds 0-29 that training never sees.

    .venv/bin/python docs/sb3_td3.py --steps 146000 --seed 0

Prints one JSON object: the evaluation figures and the wall time of training.
"""

import argparse
import json
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

import racer.env  # noqa: F401  (registers racer/Race-v0)
from racer.agents.base import Brain
from racer.training.evaluate import evaluate, evaluation_tracks


class SB3Driver(Brain):
    """An SB3 policy as a racer brain, so racer's own evaluation scores it."""

    def __init__(self, model) -> None:
        self.model, self.n_cars = model, 1

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.model.predict(obs, deterministic=True)[0].astype(np.float64)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=146_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = gymnasium.make("racer/Race-v0", reward="progress", crash_penalty=5.0)
    noise = OrnsteinUhlenbeckActionNoise(np.zeros(2), 0.2 * np.ones(2), theta=0.15, dt=1.0)
    model = TD3("MlpPolicy", env, learning_rate=3e-4, batch_size=256, learning_starts=1000,
                action_noise=noise, policy_kwargs={"net_arch": [32, 32]}, seed=args.seed,
                verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - start
    result = evaluate(SB3Driver(model), evaluation_tracks(30, 0))
    result.pop("scores")
    print(json.dumps({"library": "stable-baselines3 TD3", "steps": args.steps,
                      "train_wall_s": round(wall, 1), **result}))


if __name__ == "__main__":
    main()
