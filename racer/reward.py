"""Rewards for reinforcement learning, per car and tick: a property of the task, shared by
the gymnasium environment and TD3. They drive learning only: every record and evaluation
counts checkpoints, as the paper does.

- "paper": the paper's shaped reward. +5 when every sensor reads above 0.4 and the car
  moves at a useful speed, else -0.5; plus a speed bonus of 0.1, 0.5, 1 or 2 as the
  normalized speed passes 0.01, 0.1, 0.2 and 0.4 (the highest reached).
- "progress": the centre-line distance gained this tick, in units of the top speed
  (19 px a tick: 1.0 at full speed along the road), and a penalty on a crash.
- "checkpoints": 1 for each checkpoint reached, and the crash penalty.
"""

from __future__ import annotations

import numpy as np

SAFE_READING = 0.4
USEFUL_SPEED = 0.1
"""Normalized speed (speed / max_speed) below which the paper's reward calls a car slow."""
SPEED_STEPS = np.array([0.01, 0.1, 0.2, 0.4])
SPEED_BONUS = np.array([0.0, 0.1, 0.5, 1.0, 2.0])
REWARDS = ("paper", "progress", "checkpoints")


def paper_reward(next_obs: np.ndarray) -> np.ndarray:
    """(N,) from the observations after the tick, (N, 6): readings and normalized speed."""
    readings, speed = next_obs[:, :5], next_obs[:, 5]
    good = (readings > SAFE_READING).all(axis=1) & (speed > USEFUL_SPEED)
    bonus = SPEED_BONUS[np.searchsorted(SPEED_STEPS, speed, side="right")]
    return np.where(good, 5.0, -0.5) + bonus


class CentreLine:
    """Arc-length position (px) of cars along a track's closed centre line."""

    def __init__(self, centerline: np.ndarray) -> None:
        self.start = np.asarray(centerline, dtype=np.float64)
        self.delta = np.roll(self.start, -1, axis=0) - self.start
        self.length2 = (self.delta**2).sum(axis=1)
        lengths = np.sqrt(self.length2)
        self.offset = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        self.lap = float(lengths.sum())

    def position(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N,) px along the line of each car's nearest point on it."""
        wx = x[:, None] - self.start[None, :, 0]
        wy = y[:, None] - self.start[None, :, 1]
        u = np.clip((wx * self.delta[:, 0] + wy * self.delta[:, 1]) / self.length2, 0.0, 1.0)
        dx, dy = wx - u * self.delta[:, 0], wy - u * self.delta[:, 1]
        nearest = (dx * dx + dy * dy).argmin(axis=1)
        rows = np.arange(len(x))
        return self.offset[nearest] + u[rows, nearest] * np.sqrt(self.length2[nearest])

    def gained(self, before: np.ndarray, after: np.ndarray) -> np.ndarray:
        """Distance (px) moved forward along the line, across the start line too."""
        return (after - before + self.lap / 2) % self.lap - self.lap / 2


def shaped_reward(kind: str, next_obs: np.ndarray, progress_px: np.ndarray | None,
                  gained: np.ndarray, crashed: np.ndarray, crash_penalty: float,
                  top_speed: float = 19.0) -> np.ndarray:
    """(N,) float32 rewards of one tick (see the module's docstring). The vector env's
    compiled step computes the same per car (racer.env.batch.car_reward; a test holds the
    two equal): change both."""
    if kind == "paper":
        reward = paper_reward(next_obs)
    elif kind == "progress":
        reward = progress_px / top_speed - crash_penalty * crashed
    else:
        reward = gained - crash_penalty * crashed
    return reward.astype(np.float32)


class Reward:
    """One reward kind for the cars of a world, tick after tick: the single place that keeps
    the centre-line bookkeeping of "progress" (the env and TD3 both use this).

    ``start(world)`` after each reset (a new track builds its centre line once);
    ``step(world, result)`` after each tick: (N,) float32 rewards."""

    def __init__(self, kind: str, crash_penalty: float, top_speed: float = 19.0) -> None:
        if kind not in REWARDS:
            raise ValueError(f"reward {kind!r}; allowed: {', '.join(REWARDS)}")
        self.kind = kind
        self.crash_penalty = crash_penalty
        self.top_speed = top_speed
        self._line: CentreLine | None = None
        self._line_track = None
        self._position: np.ndarray | None = None

    def start(self, world) -> None:
        if self.kind != "progress":
            return
        if self._line_track is not world.track:
            self._line, self._line_track = CentreLine(world.track.centerline), world.track
        self._position = self._line.position(world.x, world.y)

    def step(self, world, result) -> np.ndarray:
        progress = None
        if self.kind == "progress":
            position = self._line.position(world.x, world.y)
            progress = self._line.gained(self._position, position)
            self._position = position
        return shaped_reward(self.kind, result.obs, progress, result.gained, result.crashed,
                             self.crash_penalty, self.top_speed)
