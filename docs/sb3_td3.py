"""stable-baselines3's TD3 on racer/RaceProgress-v0: trained, saved as SB3 saves a model (a
.zip), loaded back without pickle, and scored as ``racer eval`` scores racer's own models
(one car, 30 s, on each of the eval tracks 0..29, which training never races).

    .venv/bin/python docs/sb3_td3.py --steps 30000 --out td3_racer.zip

prints one JSON object as ``racer eval --json`` does: mean, median, min, max (checkpoints),
lap_share, crash_share, tracks. The route for any saved SB3 policy, five lines:

    env = gymnasium.make("racer/Race-v0")  # 1 a checkpoint: info["score"] is racer's score
    model = TD3("MlpPolicy", env, policy_kwargs={"net_arch": [32, 32]})  # the saved shapes
    model.set_parameters("td3_racer.zip")  # the weights only: no pickle
    scores = [score(env, model, seed)["score"] for seed in range(30)]
    print(np.mean(scores))  # racer eval's mean

What loading trusts: ``TD3.load(path)`` unpickles the zip's ``data`` entry (the spaces,
schedules and policy class, stored with cloudpickle, which runs whatever code the file
names), so load that way only files you made. ``model.set_parameters(path)`` never reads
``data``: it reads only the zip's ``.pth`` entries, with ``torch.load(weights_only=True)``
(tensors and plain containers, no code), into a model you built: it trusts the file for
nothing but numbers, whose shapes must match the model's.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import gymnasium
import numpy as np

import racer

NET_ARCH = [32, 32]
"""The policy's hidden layers: racer's own TD3 size; a model is loaded into the same."""


def train(steps: int, seed: int = 0, learning_starts: int = 1000) -> Any:
    """SB3's TD3 on racer/RaceProgress-v0 (crash penalty 5) for ``steps`` steps."""
    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    env = gymnasium.make(racer.PROGRESS_ENV_ID, crash_penalty=5.0)
    noise = OrnsteinUhlenbeckActionNoise(np.zeros(2), 0.2 * np.ones(2), theta=0.15, dt=1.0)
    model = TD3("MlpPolicy", env, learning_rate=3e-4, batch_size=256,
                learning_starts=learning_starts, action_noise=noise,
                policy_kwargs={"net_arch": NET_ARCH}, seed=seed, device="cpu", verbose=0)
    return model.learn(total_timesteps=steps)


def load(path: str, env: gymnasium.Env) -> Any:
    """A TD3 model with the weights of the SB3 zip at ``path``, read without pickle."""
    from stable_baselines3 import TD3

    model = TD3("MlpPolicy", env, policy_kwargs={"net_arch": NET_ARCH}, device="cpu")
    model.set_parameters(path, device="cpu")
    return model


def score(env: gymnasium.Env, model: Any, track_seed: int) -> dict[str, Any]:
    """One car, one episode (30 s or a crash) on the track of ``track_seed``: the last
    info (``score``: checkpoints reached, ``lap``, ``crashed``)."""
    obs, info = env.reset(options={"track_seed": track_seed})
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return info


def evaluate(model: Any, tracks: int = 30, seed: int = 0) -> dict[str, Any]:
    """``racer eval``'s figures for ``model`` on the tracks of seeds seed .. seed+tracks-1."""
    env = gymnasium.make(racer.ENV_ID)
    infos = [score(env, model, s) for s in range(seed, seed + tracks)]
    scores = np.array([info["score"] for info in infos], dtype=float)
    return {"mean": float(scores.mean()), "median": float(np.median(scores)),
            "min": int(scores.min()), "max": int(scores.max()),
            "lap_share": float(np.mean([info["lap"] >= 1 for info in infos])),
            "crash_share": float(np.mean([info["crashed"] for info in infos])),
            "tracks": tracks}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tracks", type=int, default=30)
    parser.add_argument("--out", default="td3_racer.zip")
    args = parser.parse_args()
    train(args.steps, args.seed).save(args.out)
    model = load(args.out, gymnasium.make(racer.ENV_ID))
    print(json.dumps(evaluate(model, args.tracks)))


if __name__ == "__main__":
    main()
