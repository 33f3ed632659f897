"""Car dynamics, vectorized over N cars (the numpy reference tick's, car/reference.py).

Per tick, for each live car (spec, DESIGN.md):
``speed = min(speed + acceleration * throttle, max_speed) * friction``,
``angle += rotation_speed * steer`` (degrees, counter-clockwise, kept in [0, 360)),
then the car moves ``speed`` px along ``angle``. Dead cars do not move.
"""

from __future__ import annotations

import math

import numpy as np

from racer.car.params import ACCELERATION, FRICTION, MAX_SPEED, ROTATION_SPEED

DEG = math.pi / 180.0


def move_cars(x: np.ndarray, y: np.ndarray, angle: np.ndarray, speed: np.ndarray,
              alive: np.ndarray, steer: np.ndarray, throttle: np.ndarray,
              params: np.ndarray) -> None:
    """Advance every live car by one tick, in place.

    x, y (N,) px; angle (N,) degrees; speed (N,) px/tick; alive (N,) bool;
    steer (N,) in [-1, 1]; throttle (N,) in [0, 1];
    params (4, N): rows ACCELERATION, FRICTION, MAX_SPEED, ROTATION_SPEED (car/params.py).
    """
    acceleration, friction = params[ACCELERATION], params[FRICTION]
    max_speed, rotation = params[MAX_SPEED], params[ROTATION_SPEED]
    new_speed = np.minimum(speed + acceleration * throttle, max_speed) * friction
    new_angle = (angle + rotation * steer) % 360.0
    rad = new_angle * DEG
    new_x = x + new_speed * np.cos(rad)
    new_y = y + new_speed * np.sin(rad)
    np.copyto(speed, new_speed, where=alive)
    np.copyto(angle, new_angle, where=alive)
    np.copyto(x, new_x, where=alive)
    np.copyto(y, new_y, where=alive)
