"""`racer bench env`: env-steps per second of racer's vector env beside gymnasium's
SyncVectorEnv over the same RaceEnv, on one core, side by side in one run."""

from __future__ import annotations

import time

import gymnasium
import numpy as np

from racer.bench.one_core import pin_to_one_core
from racer.env import RaceEnv, RaceVectorEnv


def steady_policy(obs: np.ndarray) -> np.ndarray:
    """Actions (N, 2) of a simple reactive driver (what racer's tests call the steady
    driver): steer for the side whose rays read farther, throttle down as the road ahead
    closes. It laps most tracks, so episodes run long and steps, not resets, are timed."""
    steer = 2.0 / (1.0 + np.exp(-(2.0 * (obs[:, 0] - obs[:, 4]) + 8.0 * (obs[:, 1] - obs[:, 3]))))
    throttle = 1.0 / (1.0 + np.exp(-(8.0 * obs[:, 2] - 10.0 * obs[:, 5])))
    return np.stack([steer - 1.0, throttle], axis=1).astype(np.float32)


def bench_env(envs: int = 64, seconds: float = 3.0, seed: int = 0,
              policy: str = "steady") -> dict:
    """Env-steps per second of racer's vector env (one World, one call) and of gymnasium's
    SyncVectorEnv over the same RaceEnv, side by side: `envs` sub-envs of racer/Race-v0
    (default arguments: a fresh training track each reset), autoreset on the next step,
    timed in alternating blocks of a quarter second so a busy machine slows both alike,
    after one untimed step each.
    Only ``step()`` is timed; the actions come from ``policy``: "steady" (steady_policy,
    from the observations) or "random" (uniform over the action space: most episodes end
    in a crash within 100 steps, so resets, each making a track, weigh in)."""
    pin_to_one_core()
    ours = RaceVectorEnv(num_envs=envs)
    theirs = gymnasium.vector.SyncVectorEnv([RaceEnv] * envs)
    rng = np.random.default_rng(seed)
    timed = {}
    for name, vec in (("ours", ours), ("theirs", theirs)):
        obs, _ = vec.reset(seed=seed)
        obs = vec.step(steady_policy(obs))[0]  # untimed: numba loads compiled code on a first call
        timed[name] = {"vec": vec, "obs": obs, "steps": 0, "wall": 0.0, "resets": 0}
    block = 0.25
    while sum(t["wall"] for t in timed.values()) < seconds:
        for t in timed.values():
            spent = 0.0
            while spent < block:
                if policy == "steady":
                    actions = steady_policy(t["obs"])
                else:
                    actions = rng.uniform([-1.0, 0.0], [1.0, 1.0], (envs, 2)).astype(np.float32)
                began = time.perf_counter()
                t["obs"], _, terminated, truncated, _ = t["vec"].step(actions)
                spent += time.perf_counter() - began
                t["steps"] += 1
                t["resets"] += int((terminated | truncated).sum())
            t["wall"] += spent
    rate = {name: t["steps"] * envs / t["wall"] for name, t in timed.items()}
    ours_t = timed["ours"]
    return {
        "env_steps_per_s": round(rate["ours"]),
        "sync_env_steps_per_s": round(rate["theirs"]),
        "ratio": round(rate["ours"] / rate["theirs"], 2),
        "envs": envs,
        "policy": policy,
        "episodes_per_1000_steps": round(1000 * ours_t["resets"] / (ours_t["steps"] * envs), 2),
        "wall_s": round(sum(t["wall"] for t in timed.values()), 3),
    }
