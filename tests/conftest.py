"""Shared fixtures: hand-built geometry whose sensor readings and scores are known exactly."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from racer.car import fast


@dataclass
class Arena:
    """The least a World needs of a track: walls (M, 2, 2), checkpoints (K, 2), spawn."""

    walls: np.ndarray
    checkpoints: np.ndarray = field(
        default_factory=lambda: np.array([[x, 0.0] for x in range(0, 6001, 200)])
    )
    spawn: tuple[float, float, float] = (0.0, 0.0, 0.0)


def corridor(half_width: float = 96.0, spawn=(0.0, 0.0, 0.0), **kwargs) -> Arena:
    """A straight road along +x, walls at y = +-half_width, from x = -2000 to 8000."""
    walls = np.array([[[-2000.0, half_width], [8000.0, half_width]],
                      [[-2000.0, -half_width], [8000.0, -half_width]]])
    return Arena(walls, spawn=spawn, **kwargs)


BACKENDS = ["numpy", "numba"] if fast.AVAILABLE else ["numpy"]


@pytest.fixture(params=BACKENDS)
def backend(request) -> str:
    return request.param
