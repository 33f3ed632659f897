"""Exploration noise for N cars at once: one Ornstein-Uhlenbeck process per car and action,
or plain Gaussian noise. Both are reset at the start of every episode. Their generator is
the caller's (TD3Brain's), so its owner saves and restores it; ``state_dict`` holds the rest.
"""

from __future__ import annotations

import numpy as np

from racer.agents.base import MISSING, saved_floats


class OUNoise:
    """x <- x + theta (mu - x) dt + sigma sqrt(dt) N(0, 1), per car and action dimension.
    Its stationary variance is sigma^2 dt / (1 - (1 - theta dt)^2) (about sigma^2 / (2 theta)
    for small dt)."""

    def __init__(self, n_cars: int, size: int = 2, theta: float = 0.15, sigma: float = 0.2,
                 dt: float = 1e-2, mu: float = 0.0, rng: np.random.Generator | None = None):
        self.theta, self.sigma, self.dt, self.mu = theta, sigma, dt, mu
        self.rng = rng or np.random.default_rng()
        self.x = np.full((n_cars, size), mu)

    def reset(self) -> None:
        self.x[:] = self.mu

    def sample(self) -> np.ndarray:
        """(N, size): the next value of every process."""
        shock = self.rng.standard_normal(self.x.shape)
        self.x += self.theta * (self.mu - self.x) * self.dt + self.sigma * np.sqrt(self.dt) * shock
        return self.x.copy()

    def state_dict(self) -> dict[str, np.ndarray]:
        """The processes' current values x (N, size)."""
        return {"x": self.x.copy()}

    def load_state_dict(self, state: dict[str, np.ndarray], source: str = "") -> None:
        """ValueError naming ``source`` + x for values not of x's shape, or not finite."""
        self.x[:] = saved_floats(state.get("x", MISSING), f"{source}x", self.x.shape,
                                 self.x.dtype)


class GaussianNoise:
    """Independent N(0, sigma^2) each tick."""

    def __init__(self, n_cars: int, size: int = 2, sigma: float = 0.1,
                 rng: np.random.Generator | None = None):
        self.sigma = sigma
        self.shape = (n_cars, size)
        self.rng = rng or np.random.default_rng()

    def reset(self) -> None:
        pass

    def sample(self) -> np.ndarray:
        return self.rng.normal(0.0, self.sigma, self.shape)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Nothing: every draw is fresh."""
        return {}

    def load_state_dict(self, state: dict[str, np.ndarray], source: str = "") -> None:
        pass
