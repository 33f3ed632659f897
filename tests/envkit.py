"""What the environment tests share: fixed actions, the scripted drive, the info's keys, a
colour share of a frame (the fixtures headless_gl and no_warnings are in conftest.py)."""

from __future__ import annotations

import gymnasium
import numpy as np

from racer.agents.pursuit import PursuitController
from racer.env import RaceEnv

STRAIGHT = np.array([0.0, 0.0], dtype=np.float32)
"""Steer straight, no throttle: the car stays at the spawn."""
DONUT = np.array([1.0, 1.0], dtype=np.float32)
"""Full lock left at full throttle: a circle of about 270 px radius, wider than the road."""
IDS = sorted(i for i in gymnasium.registry if i.startswith("racer/"))
INFO_KEYS = {"score", "gained", "tick", "lap", "lap_finished", "checkpoint",
             "checkpoints_per_lap", "progress", "crashed", "x", "y", "angle", "speed",
             "track_seed"}


def on(seed: int) -> dict:
    """Reset options that race the track of ``seed``."""
    return {"track_seed": seed}


def pursue(env: RaceEnv, ticks: int) -> tuple[list[float], list[dict], bool, bool]:
    """Drive ``env`` (already reset) with the scripted driver; rewards, infos and the
    last terminated and truncated."""
    world = env.unwrapped.world
    driver = PursuitController(world.track, corner_margin=1.3)
    rewards, infos, terminated, truncated = [], [], False, False
    for _ in range(ticks):
        action = driver.act_world(world)[0].astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return rewards, infos, terminated, truncated


def drive_until_done(env: RaceEnv, action: np.ndarray) -> tuple[int, bool, bool, dict]:
    """Steps taken, terminated, truncated and the last info."""
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            return steps, terminated, truncated, info


def share_near(img: np.ndarray, colour: tuple[int, int, int], tol: int = 12) -> float:
    return float((np.abs(img.astype(int) - colour).max(axis=2) <= tol).mean())
