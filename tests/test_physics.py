"""Car dynamics as the spec states them (DESIGN.md, Simulation spec)."""

import math

import numpy as np
import pytest
from conftest import corridor

from racer.car import CarParams
from racer.errors import ActionError, ConfigError
from racer.world import World


def drive(world: World, steer: float, throttle: float, ticks: int) -> list[float]:
    speeds = []
    for _ in range(ticks):
        world.step(np.tile([steer, throttle], (world.n_cars, 1)))
        speeds.append(float(world.speed[0]))
    return speeds


def test_full_throttle_speed_tends_to_19(backend):
    world = World(corridor(), 1, backend=backend)
    speeds = drive(world, 0.0, 1.0, 100)
    for k, speed in enumerate(speeds, start=1):
        assert speed == pytest.approx(19 * (1 - 0.95**k), abs=1e-9)
    assert CarParams().top_speed == pytest.approx(19.0)


def test_car_moves_by_its_speed_along_its_angle(backend):
    world = World(corridor(spawn=(0.0, 0.0, 90.0), half_width=5000), 1, backend=backend)
    drive(world, 0.0, 1.0, 3)
    expected = sum(19 * (1 - 0.95**k) for k in (1, 2, 3))
    assert world.x[0] == pytest.approx(0.0, abs=1e-9)
    assert world.y[0] == pytest.approx(expected, abs=1e-9)


def test_steer_one_turns_four_degrees_per_tick_counter_clockwise(backend):
    world = World(corridor(half_width=5000), 1, backend=backend)
    drive(world, 1.0, 0.0, 5)
    assert world.angle[0] == pytest.approx(20.0)
    drive(world, -0.5, 0.0, 20)
    assert world.angle[0] == pytest.approx(340.0)  # angles stay in [0, 360)


def test_positive_steer_turns_left(backend):
    world = World(corridor(half_width=5000), 1, backend=backend)
    drive(world, 1.0, 1.0, 10)
    assert world.y[0] > 0  # heading +x, a left turn goes towards +y


def test_out_of_range_actions_are_clipped(backend):
    clipped = World(corridor(half_width=5000), 1, backend=backend)
    inside = World(corridor(half_width=5000), 1, backend=backend)
    for _ in range(10):
        clipped.step(np.array([[7.0, 3.0]]))
        inside.step(np.array([[1.0, 1.0]]))
    assert clipped.x[0] == inside.x[0] and clipped.angle[0] == inside.angle[0]
    clipped.step(np.array([[-9.0, -2.0]]))
    inside.step(np.array([[-1.0, 0.0]]))
    assert clipped.speed[0] == inside.speed[0] and clipped.angle[0] == inside.angle[0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_action_raises_and_changes_nothing(backend, bad):
    world = World(corridor(), 3, backend=backend)
    drive(world, 0.0, 1.0, 5)
    before = (world.x.copy(), world.speed.copy(), world.tick)
    with pytest.raises(ActionError, match="row 1"):
        world.step(np.array([[0.0, 1.0], [bad, 1.0], [0.0, 1.0]]))
    assert np.array_equal(world.x, before[0]) and np.array_equal(world.speed, before[1])
    assert world.tick == before[2]


def test_actions_of_the_wrong_shape_raise(backend):
    world = World(corridor(), 3, backend=backend)
    with pytest.raises(ActionError, match=r"expected \(3, 2\)"):
        world.step(np.zeros((2, 2)))


def test_max_speed_caps_before_friction(backend):
    params = CarParams(acceleration=2.0, max_speed=10.0)
    world = World(corridor(), 1, params, backend=backend)
    speeds = drive(world, 0.0, 1.0, 60)
    assert speeds[-1] == pytest.approx(9.5)
    assert params.top_speed == pytest.approx(9.5)


def test_each_car_drives_with_its_own_params(backend):
    slow, fast_ = CarParams(), CarParams(acceleration=2.0, max_speed=35.0, rotation_speed=3.5)
    world = World(corridor(), 2, [slow, fast_], backend=backend)
    drive(world, 1.0, 1.0, 1)
    assert world.speed.tolist() == pytest.approx([0.95, 1.9])
    assert world.angle.tolist() == pytest.approx([4.0, 3.5])


@pytest.mark.parametrize("key,value", [("friction", 1.0), ("max_speed", -1.0),
                                       ("acceleration", math.nan), ("rotation_speed", 0.0)])
def test_bad_car_params_name_the_key(key, value):
    with pytest.raises(ConfigError, match=key):
        CarParams(**{key: value})


def test_car_params_from_dict_rejects_unknown_keys():
    with pytest.raises(ConfigError, match="unknown key 'grip'"):
        CarParams.from_dict({"grip": 1.0}, "model.json")
    assert CarParams.from_dict({"max_speed": 35}).max_speed == 35.0
