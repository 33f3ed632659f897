"""What the environment does with actions: NaN, the wrong shape, a step after the end or
before the first reset, and the arrow keys for gymnasium's play."""


from __future__ import annotations

import importlib.util

import gymnasium
import numpy as np
import pytest
from envkit import (
    DONUT,
    STRAIGHT,
    drive_until_done,
    on,
)

from racer.env import (
    ARROW_KEYS,
    ENV_ID,
    RaceEnv,
    ResetNeeded,
)
from racer.errors import ActionError, RacerError

# ------------------------------------------------------------------------------- actions


def test_nan_actions_raise_action_error():
    env = RaceEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.array([np.nan, 1.0], dtype=np.float32))


@pytest.mark.parametrize("make", [RaceEnv, lambda **kw: gymnasium.make(ENV_ID, **kw)])
@pytest.mark.parametrize("max_ticks,action,ended", [(1200, DONUT, "terminated"),
                                                    (30, STRAIGHT, "truncated")])
def test_a_step_after_the_episode_ended_raises_until_reset(make, max_ticks, action, ended):
    env = make(max_ticks=max_ticks)
    env.reset(options=on(2))
    steps, terminated, truncated, info = drive_until_done(env, action)
    assert {"terminated": terminated, "truncated": truncated}[ended]
    with pytest.raises(ResetNeeded, match=r"episode has ended: call reset\(\)") as caught:
        env.step(action)
    assert isinstance(caught.value, RacerError)
    assert isinstance(caught.value, gymnasium.error.ResetNeeded)
    assert env.unwrapped.world.tick == steps  # the refused step did not tick
    env.reset(options=on(2))
    assert env.step(STRAIGHT)[4]["tick"] == 1


def test_a_step_before_the_first_reset_raises_reset_needed():
    with pytest.raises(ResetNeeded, match=r"reset\(\) before step\(\)"):
        RaceEnv().step(STRAIGHT)


@pytest.mark.parametrize("action,given", [
    ("left", "str value, not numbers"),
    (b"\x00\x01", "bytes value, not numbers"),
    ({"steer": 0.0, "throttle": 1.0}, "dict value, not numbers"),
    (object(), "object value, not numbers"),
    (None, "NoneType value, not numbers"),
    (["0.5", "1.0"], "list value of shape (2,), not numbers"),
    ([[0.0], [1.0, 1.0]], "list value, not numbers"),
    (np.zeros((2, 2)), "shape (2, 2)"),
    (np.zeros((1, 2)), "shape (1, 2)"),
    (np.zeros(3), "shape (3,)"),
    (0.5, "shape ()"),
])
def test_actions_that_are_not_two_numbers_raise_action_error(action, given):
    env = RaceEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError) as caught:
        env.step(action)
    message = str(caught.value)
    assert message.startswith(f"action: {given}") and "expected numbers of shape (2,)" in message
    assert "(1, 4)" not in message
    assert env.unwrapped.world.tick == 0
    env.step([0.0, 1])  # a list of numbers is fine
    assert env.unwrapped.world.tick == 1


def test_arrow_keys_map_to_steer_and_throttle_for_gymnasiums_play():
    up, left, right = ARROW_KEYS["up"], ARROW_KEYS["left"], ARROW_KEYS["right"]
    assert (up, left, right) == (1073741906, 1073741904, 1073741903)  # pygame.K_UP, ...
    env = gymnasium.make(ENV_ID)
    table = env.get_wrapper_attr("get_keys_to_action")()  # what play() calls
    expected = {(up,): [0, 1], (left,): [1, 0], (right,): [-1, 0], (up, left): [1, 1],
                (up, right): [-1, 1], (left, right): [0, 0], (up, left, right): [0, 1]}
    assert {k: v.tolist() for k, v in table.items()} == {
        tuple(sorted(k)): v for k, v in expected.items()}
    for keys, action in table.items():  # what play() checks of the table
        assert keys == tuple(sorted(keys)) and all(isinstance(k, int) for k in keys)
        assert action in env.action_space
    env.reset(options=on(0))
    assert env.step(table[(up,)])[4]["speed"] > 0
    assert np.zeros(2, np.float32) in env.action_space  # the noop play needs


@pytest.mark.skipif(importlib.util.find_spec("pygame") is None, reason="no pygame")
def test_arrow_key_codes_are_pygames():
    import pygame

    assert ARROW_KEYS == {"up": pygame.K_UP, "left": pygame.K_LEFT, "right": pygame.K_RIGHT}


