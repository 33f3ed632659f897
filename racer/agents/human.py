"""Drive yourself: a brain whose actions come from the keyboard.

It knows no keyboard itself (nothing outside racer/ui imports pyglet): the window hands
it a function that reads the keys as (steer, throttle), steer in [-1, 1] (positive turns
left), throttle in [0, 1].
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from racer.agents.base import Brain
from racer.car.params import CarParams


class HumanBrain(Brain):
    def __init__(self, read_keys: Callable[[], tuple[float, float]],
                 params: CarParams | None = None) -> None:
        self.read_keys = read_keys
        self.n_cars = 1
        self.params = params or CarParams()

    def act(self, obs: np.ndarray) -> np.ndarray:
        steer, throttle = self.read_keys()
        return np.array([[steer, throttle]], dtype=np.float64)
