"""Ray sensors on hand-built geometry: readings exact to 1e-6."""

import math

import numpy as np
import pytest
from conftest import Arena, corridor

from racer.car import RAY_ENDS
from racer.world import World


def expected_corridor_readings(angle_deg: float, half_width: float = 96.0) -> list[float]:
    """Readings of a car at the origin of a corridor with walls at y = +-half_width."""
    a = math.radians(angle_deg)
    out = []
    for forward, left in RAY_ENDS:
        dy = forward * math.sin(a) + left * math.cos(a)  # the ray's y extent
        t = half_width / abs(dy) if dy else math.inf
        out.append(min(t, 1.0))
    return out


def test_straight_corridor_readings(backend):
    world = World(corridor(), 1, backend=backend)
    obs = world.observe()[0]
    assert obs[:5].tolist() == pytest.approx([96 / 140, 96 / 100, 1.0, 96 / 100, 96 / 140],
                                             abs=1e-6)
    assert obs[5] == 0.0


@pytest.mark.parametrize("angle", [0.0, 10.0, 30.0, -25.0, 60.0, 175.0])
def test_readings_at_known_angles(backend, angle):
    world = World(corridor(spawn=(0.0, 0.0, angle)), 1, backend=backend)
    assert world.observe()[0, :5].tolist() == pytest.approx(expected_corridor_readings(angle),
                                                            abs=1e-6)


def test_readings_after_a_step_match_the_new_pose(backend):
    world = World(corridor(), 1, backend=backend)
    world.step(np.array([[1.0, 0.0]]))  # turns 4 degrees on the spot
    assert world.observe()[0, :5].tolist() == pytest.approx(expected_corridor_readings(4.0),
                                                            abs=1e-6)


def test_a_ray_that_reaches_no_wall_reads_one(backend):
    world = World(corridor(half_width=1000.0), 1, backend=backend)
    assert world.observe()[0, :5].tolist() == [1.0] * 5


def test_left_sensor_reads_first(backend):
    walls = np.array([[[-2000.0, 70.0], [2000.0, 70.0]]])  # a wall on the left only
    world = World(Arena(walls), 1, backend=backend)
    readings = world.observe()[0, :5]
    assert readings[0] == pytest.approx(70 / 140, abs=1e-6)
    assert readings[1] == pytest.approx(70 / 100, abs=1e-6)
    assert readings[2:].tolist() == [1.0, 1.0, 1.0]


def test_wall_ahead_is_read_by_the_forward_ray(backend):
    walls = np.array([[[150.0, -500.0], [150.0, 500.0]]])
    world = World(Arena(walls), 1, backend=backend)
    readings = world.observe()[0, :5]
    assert readings[2] == pytest.approx(150 / 300, abs=1e-6)
    assert readings[1] == pytest.approx(150 / 190, abs=1e-6)  # hits at forward 150 of 190
    assert readings[0] == 1.0  # (25, 140) reaches x = 25 only


def test_nearest_of_two_walls_counts(backend):
    walls = np.array([[[200.0, -500.0], [200.0, 500.0]], [[120.0, -500.0], [120.0, 500.0]]])
    world = World(Arena(walls), 1, backend=backend)
    assert world.observe()[0, 2] == pytest.approx(120 / 300, abs=1e-6)


def test_speed_is_the_sixth_reading(backend):
    world = World(corridor(), 1, backend=backend)
    for _ in range(10):
        obs = world.step(np.array([[0.0, 1.0]])).obs
    assert obs[0, 5] == pytest.approx(world.speed[0] / 30.0, abs=1e-6)
    assert obs.dtype == np.float32 and obs.shape == (1, 6)
