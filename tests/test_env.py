"""The gymnasium environments: registration by ``import racer``, gymnasium's own checker on
every registered id, the spaces, seeding, the training set and the track options, the info,
termination, the rewards, the arrow keys for gymnasium's play, rendering (headless pyglet),
the vector env against gymnasium's SyncVectorEnv in every autoreset mode, make / make_vec,
the multi-car env, and stable-baselines3 through docs/sb3_td3.py's route."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import racer
from racer.agents.pursuit import PursuitController
from racer.car.params import CarParams
from racer.env import (
    ARROW_KEYS,
    ENV_ID,
    PROGRESS_ENV_ID,
    REWARD_THRESHOLDS,
    TRAIN_START,
    TRAIN_TRACKS,
    EnvArgumentError,
    MultiCarEnv,
    RaceEnv,
    RaceVectorEnv,
    ResetNeeded,
)
from racer.errors import ActionError, ConfigError, RacerError
from racer.reward import SPEED_BONUS
from racer.track import generate_track
from racer.training import TRAIN_SEED_BASE
from racer.training.evaluate import VALIDATION_SEED_BASE
from racer.world import EPISODE_TICKS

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


@pytest.fixture(scope="module")
def headless_gl() -> None:
    """pyglet in headless mode (EGL), or skip where there is no headless OpenGL."""
    pyglet = pytest.importorskip("pyglet")
    if "pyglet.window" not in sys.modules and "pyglet.gl" not in sys.modules:
        pyglet.options["headless"] = True
    env = RaceEnv(render_mode="rgb_array")
    try:
        env.reset(seed=0)
        env.render()
    except Exception as e:  # no EGL / GL here
        pytest.skip(f"no headless OpenGL: {e}")
    finally:
        env.close()


@pytest.fixture
def no_warnings() -> Iterator[None]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# ------------------------------------------------------------------ registration, specs


def test_importing_racer_registers_the_envs_without_loading_them():
    code = ("import sys, racer, gymnasium\n"
            "assert {'racer/Race-v0', 'racer/RaceProgress-v0'} <= set(gymnasium.registry)\n"
            "loaded = {'racer.env', 'racer.world', 'numba', 'torch', 'pyglet'} & set(sys.modules)\n"
            "assert not loaded, loaded\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_module_colon_id_form_still_makes_the_env():
    code = ("import gymnasium\n"
            "env = gymnasium.make('racer.env:racer/Race-v0')\n"
            "assert type(env.unwrapped).__name__ == 'RaceEnv'\n"
            "assert 'pyglet' not in __import__('sys').modules\n")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("env_id, reward", [(ENV_ID, "checkpoints"),
                                            (PROGRESS_ENV_ID, "progress")])
def test_registered_ids_carry_the_time_limit_and_the_reference_threshold(env_id, reward):
    spec = gymnasium.spec(env_id)
    assert spec.entry_point == "racer.env:RaceEnv"
    assert spec.vector_entry_point == "racer.env:RaceVectorEnv"
    assert spec.max_episode_steps == EPISODE_TICKS == 1200
    assert spec.reward_threshold == REWARD_THRESHOLDS[env_id]
    env = gymnasium.make(env_id)
    assert env.spec.max_episode_steps == 1200 and env.spec.reward_threshold is not None
    assert env.unwrapped.reward_kind == reward
    assert racer.ENV_ID == ENV_ID and IDS == sorted([ENV_ID, PROGRESS_ENV_ID])


def test_the_thresholds_are_the_pursuit_drivers_eval_means():
    # docs/env_thresholds.py measures them: the README's 116.6 for the pursuit driver
    assert REWARD_THRESHOLDS == {ENV_ID: 116.6, PROGRESS_ENV_ID: 1145.2}


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_on_every_registered_id_without_warnings(env_id, no_warnings):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


def test_check_env_with_every_render_mode_passes_without_warnings(headless_gl):
    env = gymnasium.make(ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # pyglet's image decoder leaves the car sprite's file to the garbage collector.
        warnings.simplefilter("ignore", ResourceWarning)
        check_env(env.unwrapped)  # makes and renders a "human" env too: headless here
    env.close()


def test_make_returns_a_race_env_with_its_arguments():
    env = gymnasium.make(ENV_ID, reward="progress", max_ticks=30)
    assert isinstance(env.unwrapped, RaceEnv)
    assert env.unwrapped.reward_kind == "progress" and env.unwrapped.max_ticks == 30
    env.reset(seed=1)
    steps, _, truncated, _ = drive_until_done(env, STRAIGHT)
    assert steps == 30 and truncated


def test_a_longer_episode_through_make_needs_max_episode_steps_too():
    env = gymnasium.make(ENV_ID, max_ticks=1300, max_episode_steps=1300)
    env.reset(options=on(1))
    steps, _, truncated, info = drive_until_done(env, STRAIGHT)
    assert steps == 1300 and truncated and info["tick"] == 1300


# ------------------------------------------------------------------------ spaces, seeding


def test_spaces_are_the_sensors_and_steer_throttle():
    env = RaceEnv()
    obs = env.observation_space
    assert obs.shape == (6,) and obs.dtype == np.float32
    assert (obs.low == 0).all() and (obs.high == 1).all()
    act = env.action_space
    assert act.shape == (2,) and act.dtype == np.float32
    assert act.low.tolist() == [-1, 0] and act.high.tolist() == [1, 1]
    assert env.metadata == {"render_modes": ["rgb_array", "human"], "render_fps": 40}


def test_speed_reading_stays_below_one_at_full_throttle():
    env = RaceEnv(car=CarParams(acceleration=5.0, max_speed=20.0))
    env.reset(options=on(0))
    speeds = []
    for _ in range(30):
        obs, _, terminated, _, _ = env.step(np.array([0.0, 1.0], dtype=np.float32))
        assert obs in env.observation_space
        speeds.append(obs[5])
        if terminated:
            break
    assert max(speeds) == pytest.approx(0.95)  # min(v + a, max_speed) * friction / max_speed


def test_same_seed_and_actions_give_the_same_rollout():
    def rollout() -> tuple[np.ndarray, list[float]]:
        env = RaceEnv(reward="progress")
        observations = [env.reset(seed=9)[0]]
        env.action_space.seed(4)
        rewards = []
        for _ in range(100):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                observations.append(env.reset()[0])  # a track drawn from the env's generator
        return np.array(observations), rewards

    obs_a, rewards_a = rollout()
    obs_b, rewards_b = rollout()
    np.testing.assert_array_equal(obs_a, obs_b)
    assert rewards_a == rewards_b


def test_reset_without_a_seed_draws_tracks_from_the_seeded_generator():
    env = RaceEnv()
    first = env.reset(seed=5)[1]["track_seed"]
    seeds = [env.reset()[1]["track_seed"] for _ in range(3)]
    assert env.reset(seed=5)[1]["track_seed"] == first
    assert [env.reset()[1]["track_seed"] for _ in range(3)] == seeds
    assert len(set(seeds)) == 3
    np.testing.assert_array_equal(env.track.walls, generate_track(seeds[-1]).walls)


# ------------------------------------------------------------- training set, track options


def test_default_training_tracks_are_never_eval_or_validation_tracks():
    assert TRAIN_START == TRAIN_SEED_BASE == TRAIN_TRACKS == 2**30  # racer's training range
    assert VALIDATION_SEED_BASE + 10**6 < TRAIN_START
    env = RaceEnv()
    seeds = [env.reset(seed=s)[1]["track_seed"] for s in range(40)]
    assert all(TRAIN_START <= s < 2**31 for s in seeds)  # seed 0 no longer races eval track 0
    assert len(set(seeds)) == 40


def test_num_tracks_and_start_track_choose_the_training_set():
    env = RaceEnv(num_tracks=3, start_track=2**30 + 100)
    env.reset(seed=0)
    seeds = [env.reset()[1]["track_seed"] for _ in range(40)]
    assert set(seeds) == {2**30 + 100, 2**30 + 101, 2**30 + 102}
    # Train on 3 tracks, test on others: a set of its own, or the eval tracks by option.
    test = RaceEnv(num_tracks=30, start_track=0)  # the eval tracks 0..29, as racer eval
    assert all(0 <= test.reset()[1]["track_seed"] < 30 for _ in range(10))
    assert gymnasium.make(ENV_ID, num_tracks=3).unwrapped.tracks.count == 3


def test_track_seed_option_races_that_track_for_one_episode():
    env = RaceEnv(num_tracks=1, start_track=2**30)
    for seed in (0, 17, 123456):
        obs, info = env.reset(options=on(seed))
        assert obs.shape == (6,) and obs.dtype == np.float32
        assert info["track_seed"] == seed and info["score"] == 0
        np.testing.assert_array_equal(env.track.walls, generate_track(seed).walls)
    assert env.reset()[1]["track_seed"] == 2**30  # no option: back to the training set


def test_track_option_takes_a_track_or_a_path(tmp_path):
    path = tmp_path / "seven.json"
    generate_track(7).save(path)
    env = RaceEnv()
    for given in (generate_track(7), path, str(path)):
        _, info = env.reset(options={"track": given})
        assert info["track_seed"] == 7
        np.testing.assert_array_equal(env.track.walls, generate_track(7).walls)


def test_a_track_file_is_raced_every_episode(tmp_path):
    path = tmp_path / "seven.json"
    generate_track(7).save(path)
    for track in (str(path), generate_track(7)):
        env = RaceEnv(track=track)
        for seed in (None, 1, 2):
            _, info = env.reset(seed=seed)
            assert info["track_seed"] == 7
            np.testing.assert_array_equal(env.track.walls, generate_track(7).walls)
        assert env.reset(options=on(3))[1]["track_seed"] == 3  # an option still wins


@pytest.mark.parametrize("options, named", [
    ({"seed": 1}, "unknown key 'seed'; allowed: track_seed, track"),
    ({"track_seed": -1}, "track_seed = -1; allowed: a whole number >= 0"),
    ({"track_seed": 1.5}, "track_seed = 1.5"),
    ({"track_seed": True}, "track_seed = True"),
    ({"track": 3}, "track = 3; allowed: a racer.track.Track or the path"),
    ({"track_seed": 1, "track": "x.json"}, "both given"),
])
def test_bad_reset_options_name_the_key(options, named):
    env = RaceEnv()
    with pytest.raises(EnvArgumentError, match=f"^reset options: .*{named[:20]}") as caught:
        env.reset(options=options)
    assert named in str(caught.value) and "\n" not in str(caught.value)
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, ConfigError)


@pytest.mark.parametrize("kwargs, named", [
    ({"reward": "speed"}, "reward = 'speed'; allowed: paper, progress, checkpoints"),
    ({"max_ticks": 0}, "max_ticks = 0; allowed: a whole number >= 1"),
    ({"render_mode": "ascii"}, "render_mode = 'ascii'; allowed: None, rgb_array, human"),
    ({"crash_penalty": -1.0}, "crash_penalty = -1.0; allowed: a number >= 0"),
    ({"num_tracks": 0}, "num_tracks = 0; allowed: a whole number >= 1"),
    ({"num_tracks": 2.5}, "num_tracks = 2.5"),
    ({"start_track": -1}, "start_track = -1; allowed: a whole number >= 0"),
    ({"start_track": 2**63 - 1, "num_tracks": 2}, "start_track = 9223372036854775807"),
    ({"track": 5}, "track = 5; allowed: a racer.track.Track or the path"),
])
def test_bad_arguments_name_themselves(kwargs, named):
    with pytest.raises(EnvArgumentError) as caught:
        RaceEnv(**kwargs)
    assert str(caught.value).startswith(named)
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, ConfigError)


# ---------------------------------------------------------------------------------- info


def test_info_tells_where_the_car_is_on_a_known_drive():
    env = RaceEnv(max_ticks=300)
    _, first = env.reset(options=on(4))
    world = env.world
    k = len(world.track.checkpoints)
    assert set(first) == INFO_KEYS
    assert first == {"score": 0, "gained": 0, "tick": 0, "lap": 0, "lap_finished": False,
                     "checkpoint": 0, "checkpoints_per_lap": k, "progress": 0.0,
                     "crashed": False, "x": world.track.spawn[0], "y": world.track.spawn[1],
                     "angle": world.track.spawn[2] % 360, "speed": 0.0, "track_seed": 4}
    _, infos, _, truncated = pursue(env, 300)
    assert truncated and infos[-1]["score"] >= 20
    for tick, info in enumerate(infos, start=1):
        assert set(info) == INFO_KEYS and info["tick"] == tick
        assert info["progress"] == ((info["score"] - 1) % k) / k
        assert info["checkpoints_per_lap"] == k
        assert not info["crashed"] and info["track_seed"] == 4
    last = infos[-1]
    assert (last["x"], last["y"], last["angle"], last["speed"]) == (
        world.x[0], world.y[0], world.angle[0], world.speed[0])
    # "checkpoint" is the one the World scores next (World.next_checkpoint_distance)
    target = world.track.checkpoints[last["checkpoint"]]
    assert np.hypot(*(target - (last["x"], last["y"]))) == pytest.approx(
        world.next_checkpoint_distance[0])
    assert sum(i["gained"] for i in infos) == last["score"]


def test_lap_finished_is_raised_on_the_tick_a_lap_completes():
    env = RaceEnv()
    env.reset(options=on(4))
    k = len(env.track.checkpoints)
    _, infos, _, truncated = pursue(env, 1200)
    assert truncated and infos[-1]["lap"] == (infos[-1]["score"] - 1) // k >= 2
    assert infos[0]["score"] == 1 and infos[0]["gained"] == 1  # the spawn's, on tick 1
    finished = [i for i, info in enumerate(infos) if info["lap_finished"]]
    crossed = [i for i, info in enumerate(infos) if info["score"] in (k + 1, 2 * k + 1, 3 * k + 1)
               and info["gained"]]
    assert finished == crossed and len(finished) == infos[-1]["lap"]
    first = finished[0]
    assert (infos[first - 1]["lap"], infos[first]["lap"]) == (0, 1)
    assert infos[first]["progress"] == 0.0 and infos[first]["checkpoint"] == 1
    assert infos[first - 1]["checkpoint"] == 0  # the spawn's checkpoint closes the lap


def test_a_crash_terminates_the_episode():
    env = RaceEnv()
    env.reset(options=on(2))
    steps, terminated, truncated, info = drive_until_done(env, DONUT)
    assert terminated and not truncated
    assert steps < 200 and info["tick"] == steps and info["crashed"]
    assert not env.unwrapped.world.alive[0]


def test_the_time_limit_truncates_the_episode():
    env = RaceEnv(max_ticks=50)
    env.reset(options=on(2))
    steps, terminated, truncated, info = drive_until_done(env, STRAIGHT)
    assert steps == 50 and truncated and not terminated
    assert (info["score"], info["gained"], info["tick"], info["crashed"]) == (1, 0, 50, False)


# ------------------------------------------------------------------------------- rewards


def test_checkpoint_rewards_sum_to_the_final_score():
    env = RaceEnv(max_ticks=400)
    env.reset(options=on(4))
    rewards, infos, terminated, truncated = pursue(env, 400)
    assert truncated and not terminated
    assert infos[-1]["score"] >= 10
    assert sum(rewards) == infos[-1]["score"]
    assert set(rewards) <= {0.0, 1.0}


def test_progress_reward_is_about_one_a_tick_at_top_speed():
    env = RaceEnv(reward="progress", max_ticks=300)
    env.reset(options=on(4))
    rewards, infos, _, _ = pursue(env, 300)
    # The top speed is 19 px a tick: 1.0 along the centre line (more cutting inside a bend).
    assert 0.8 < np.median(rewards) <= 1.0
    assert 0 < min(rewards) and max(rewards) < 1.5
    # the lap's length in px / 19 px a tick, per checkpoint of the K on the track
    k = len(env.track.checkpoints)
    per_checkpoint = env.track.lap_length / k / 19.0
    assert sum(rewards) == pytest.approx(infos[-1]["score"] * per_checkpoint, rel=0.15)


def test_paper_reward_takes_the_papers_values():
    env = RaceEnv(reward="paper", max_ticks=200)
    env.reset(options=on(4))
    _, reward, *_ = env.step(STRAIGHT)
    assert reward == pytest.approx(-0.5)  # at rest: slow, no speed bonus
    rewards, *_ = pursue(env, 200)
    allowed = np.concatenate([5.0 + SPEED_BONUS, -0.5 + SPEED_BONUS])
    assert np.isclose(np.array(rewards)[:, None], allowed[None, :]).any(axis=1).all()
    assert max(rewards) == pytest.approx(7.0)  # safe, and faster than 0.4 * max_speed


def test_crash_penalty_is_subtracted_on_the_crash():
    env = RaceEnv(crash_penalty=5.0)
    env.reset(options=on(2))
    total = 0.0
    while True:
        _, reward, terminated, _, info = env.step(DONUT)
        total += reward
        if terminated:
            break
    assert reward == info["gained"] - 5.0
    assert total == info["score"] - 5.0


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


# ------------------------------------------------------------------------------ rendering


def share_near(img: np.ndarray, colour: tuple[int, int, int], tol: int = 12) -> float:
    return float((np.abs(img.astype(int) - colour).max(axis=2) <= tol).mean())


def test_rgb_array_frame_shows_grass_and_asphalt_round_the_car(headless_gl):
    from racer.ui.render import ASPHALT, GRASS

    env = RaceEnv(render_mode="rgb_array")
    env.reset(options=on(3))
    frame = env.render()
    assert frame.shape == (400, 640, 3) and frame.dtype == np.uint8
    assert share_near(frame, GRASS) > 0.05
    assert share_near(frame, ASPHALT) > 0.05
    centre = frame[190:210, 300:340]  # the car, on the road
    assert share_near(centre, GRASS) < 0.1
    for _ in range(20):
        env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert not np.array_equal(env.render(), frame)  # the view follows the car
    env.close()
    env.close()  # twice is fine


def test_human_mode_without_a_display_says_so():
    code = ("import racer.env\n"
            "from racer.errors import RacerError\n"
            "env = racer.env.RaceEnv(render_mode='human')\n"
            "try:\n"
            "    env.reset(seed=0)\n"
            "except RacerError as e:\n"
            "    assert 'needs a display' in str(e), e\n"
            "else:\n"
            "    raise SystemExit('no error')\n")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


# ------------------------------------------------------------------------------ vector env


def test_vector_env_shapes_and_spaces():
    envs = RaceVectorEnv(num_envs=4)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == RaceEnv().observation_space
    assert envs.single_action_space == RaceEnv().action_space
    assert envs.observation_space.shape == (4, 6) and envs.action_space.shape == (4, 2)
    obs, info = envs.reset(seed=10)
    assert obs.shape == (4, 6) and obs.dtype == np.float32 and obs in envs.observation_space
    singles = [RaceEnv().reset(seed=10 + i)[1]["track_seed"] for i in range(4)]
    assert info["track_seed"].tolist() == singles  # sub-env i seeded with 10 + i
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs.shape == (4, 6) and obs in envs.observation_space
    assert rewards.shape == terminated.shape == truncated.shape == (4,)
    assert terminated.dtype == truncated.dtype == bool
    assert {k for k in info if not k.startswith("_")} == INFO_KEYS
    assert info["tick"].tolist() == [1, 1, 1, 1] and info["_tick"].all()


def test_each_sub_env_races_its_own_track():
    envs = RaceVectorEnv(num_envs=3)
    _, info = envs.reset(seed=20)
    for seed, world in zip(info["track_seed"], envs.worlds, strict=True):
        assert seed >= TRAIN_START
        np.testing.assert_array_equal(world.track.walls, generate_track(int(seed)).walls)
    assert len(set(info["track_seed"].tolist())) == 3


def test_vector_env_track_options_race_that_track_in_every_reset_sub_env():
    envs = RaceVectorEnv(num_envs=3)
    envs.reset(seed=0)
    _, info = envs.reset(options={"track_seed": 5, "reset_mask": np.array([1, 0, 1], bool)})
    assert info["track_seed"].tolist() == [5, 0, 5] and info["_track_seed"].tolist() == [
        True, False, True]
    assert envs.worlds[0].track is not envs.worlds[1].track
    with pytest.raises(EnvArgumentError, match="unknown key 'level'"):
        envs.reset(options={"level": 3})


def test_vector_env_autoresets_on_the_next_step():
    envs = RaceVectorEnv(num_envs=3, max_ticks=60)
    envs.reset(seed=30, options=on(2))
    actions = np.stack([DONUT, STRAIGHT, STRAIGHT])
    ended_at = None
    for step in range(1, 61):
        obs, rewards, terminated, truncated, info = envs.step(actions)
        if terminated[0]:
            ended_at = step
            break
    assert ended_at is not None and not truncated[0] and not terminated[1:].any()
    old_track = envs.worlds[0].track
    # The next step resets sub-env 0 (its action is ignored) and steps the others.
    obs, rewards, terminated, truncated, info = envs.step(actions)
    assert rewards[0] == 0 and not terminated[0] and not truncated[0]
    assert envs.worlds[0].track is not old_track and envs.worlds[0].tick == 0
    np.testing.assert_array_equal(obs[0], envs.worlds[0].observe()[0])
    assert info["tick"].tolist() == [0] + [ended_at + 1] * 2
    assert info["track_seed"][0] >= TRAIN_START and info["track_seed"][1] == 2
    # The others run out of time together, and reset together on the step after.
    for _ in range(60 - ended_at - 2):
        obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
        assert not truncated[1:].any()
    obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
    assert truncated[1:].all() and not terminated.any()
    obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
    assert (rewards[1:] == 0).all() and not (terminated | truncated).any()
    assert info["tick"][1:].tolist() == [0, 0]


def assert_same(ours, theirs, where: str = "") -> None:
    """Equal step or reset results, infos compared key by key (final_obs: object arrays)."""
    if isinstance(theirs, tuple):
        for i, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            assert_same(a, b, f"{where}[{i}]")
    elif isinstance(theirs, dict):
        assert set(ours) == set(theirs), where
        for key in theirs:
            assert_same(ours[key], theirs[key], f"{where}.{key}")
    elif isinstance(theirs, np.ndarray) and theirs.dtype == object:
        assert ours.dtype == object, where
        for a, b in zip(ours, theirs, strict=True):
            assert (a is None and b is None) or np.array_equal(a, b), where
    else:
        theirs = np.asarray(theirs)
        assert np.asarray(ours).dtype == theirs.dtype, where
        np.testing.assert_array_equal(ours, theirs, err_msg=where)


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_vector_env_behaves_as_gymnasiums_sync_vector_env(mode):
    n, kwargs = 3, {"reward": "progress", "max_ticks": 25}
    ours = RaceVectorEnv(num_envs=n, autoreset_mode=mode, **kwargs)
    theirs = gymnasium.vector.SyncVectorEnv([lambda: RaceEnv(**kwargs)] * n,
                                            autoreset_mode=mode)
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"] == mode
    assert_same(ours.reset(seed=40), theirs.reset(seed=40), "reset")
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    for step in range(70):
        if mode == AutoresetMode.DISABLED and ended.any():
            with pytest.raises(ResetNeeded, match=r"sub-envs \[.*\] have ended"):
                ours.step(np.zeros((n, 2)))
            mask = {"reset_mask": ended.copy()}
            assert_same(ours.reset(options=mask), theirs.reset(options=dict(mask)), "mask")
        actions = rng.uniform([-1, 0], [1, 1], (n, 2)).astype(np.float32)
        actions[0] = DONUT  # sub-env 0 crashes, the others mostly run out of time
        result = ours.step(actions)
        assert_same(result, theirs.step(actions), f"step {step}")
        ended = result[2] | result[3]


def test_make_vec_passes_autoreset_mode_and_sync_mode_takes_wrappers():
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, autoreset_mode="same_step")
    assert isinstance(envs, RaceVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    # gymnasium refuses wrappers= and vector_kwargs= for a vector entry point: sync takes them
    with pytest.raises(gymnasium.error.Error, match="wrappers"):
        gymnasium.make_vec(ENV_ID, num_envs=2,
                           wrappers=[gymnasium.wrappers.RecordEpisodeStatistics])
    double = [lambda env: gymnasium.wrappers.TransformReward(env, lambda r: 2.0 * r)]
    sync = gymnasium.make_vec(PROGRESS_ENV_ID, num_envs=2, vectorization_mode="sync",
                              wrappers=double,
                              vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    assert isinstance(sync, gymnasium.vector.SyncVectorEnv)
    assert sync.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    plain = gymnasium.make_vec(PROGRESS_ENV_ID, num_envs=2)
    sync.reset(seed=3)
    plain.reset(seed=3)
    full = np.array([[0.0, 1.0], [0.0, 1.0]])
    for _ in range(5):
        doubled, rewards = sync.step(full)[1], plain.step(full)[1]
    assert rewards.min() > 0 and doubled.tolist() == (2 * rewards).tolist()
    with pytest.raises(EnvArgumentError, match="autoreset_mode = 'sometimes'; allowed: "):
        RaceVectorEnv(num_envs=2, autoreset_mode="sometimes")


def test_make_vec_keeps_the_registered_time_limit():
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, max_ticks=20)
    assert envs.max_ticks == 20
    with pytest.raises(EnvArgumentError, match="max_ticks = 2400 is longer than "
                       "max_episode_steps = 1200.*give max_episode_steps=2400"):
        gymnasium.make_vec(ENV_ID, num_envs=2, max_ticks=2400)
    longer = gymnasium.make_vec(ENV_ID, num_envs=2, max_ticks=2400, max_episode_steps=2400)
    assert longer.max_ticks == 2400


def test_vector_env_matches_single_envs_across_autoresets():
    n, seed, ticks = 3, 40, 200
    envs = RaceVectorEnv(num_envs=n, reward="progress", max_ticks=50)
    singles = [RaceEnv(reward="progress", max_ticks=50) for _ in range(n)]
    obs, _ = envs.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(single_obs))
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    for _ in range(ticks):
        actions = rng.uniform([-1, 0], [1, 1], (n, 2)).astype(np.float32)
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                expected, reward = env.reset()[0], 0.0
            else:
                expected, reward, term, trunc, _ = env.step(actions[i])
                assert (term, trunc) == (terminated[i], truncated[i])
            np.testing.assert_array_equal(obs[i], expected)
            assert rewards[i] == reward
        ended = terminated | truncated


def test_vector_env_reset_mask_resets_only_those_sub_envs():
    envs = RaceVectorEnv(num_envs=2)
    envs.reset(seed=1)
    for _ in range(10):
        obs, *_ = envs.step(np.array([[0.0, 1.0], [0.0, 1.0]]))
    new, info = envs.reset(options={"reset_mask": np.array([True, False])})
    assert envs.worlds[0].tick == 0 and envs.worlds[1].tick == 10
    np.testing.assert_array_equal(new[1], obs[1])
    assert info["_score"].tolist() == [True, False]
    with pytest.raises(EnvArgumentError, match=r"reset_mask of shape \(3,\).*allowed: \(2,\)"):
        envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})


def test_vector_env_rejects_bad_actions():
    envs = RaceVectorEnv(num_envs=2)
    envs.reset(seed=0)
    with pytest.raises(ActionError, match="shape"):
        envs.step(np.zeros((3, 2)))
    with pytest.raises(ActionError, match="row 1"):
        envs.step(np.array([[0.0, 1.0], [np.inf, 1.0]]))
    with pytest.raises(ActionError, match=r"actions: str value, not numbers; expected "
                       r"numbers of shape \(2, 2\)"):
        envs.step("left")
    with pytest.raises(ActionError, match=r"actions: shape \(4,\)"):
        envs.step(np.zeros(4))


def test_make_vec_returns_the_race_vector_env():
    envs = gymnasium.make_vec(ENV_ID, num_envs=4, reward="paper", max_ticks=20)
    assert isinstance(envs, RaceVectorEnv)
    assert envs.num_envs == 4 and envs.reward_kind == "paper" and envs.max_ticks == 20
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (4, 6)
    envs.close()
    sync = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, gymnasium.vector.SyncVectorEnv)
    assert sync.reset(seed=0)[0].shape == (2, 6)


def test_vector_env_renders_a_frame_per_sub_env(headless_gl):
    envs = RaceVectorEnv(num_envs=2, render_mode="rgb_array")
    envs.reset(seed=3)
    frames = envs.render()
    assert len(frames) == 2
    assert all(f.shape == (400, 640, 3) and f.dtype == np.uint8 for f in frames)
    assert not np.array_equal(frames[0], frames[1])  # two tracks
    envs.close()


# ---------------------------------------------------------------- several cars, one track


def test_multi_car_env_puts_every_car_on_one_track():
    env = MultiCarEnv(n_cars=3)
    assert env.observation_space.shape == (3, 6) and env.action_space.shape == (3, 2)
    assert env.single_observation_space == RaceEnv().observation_space
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 6) and obs.dtype == np.float32 and obs in env.observation_space
    assert env.world.n_cars == 3 and (obs == obs[0]).all()  # one spawn, one track
    assert set(info) == INFO_KEYS and all(v.shape == (3,) for v in info.values())
    assert len(set(info["track_seed"].tolist())) == 1 and info["track_seed"][0] >= TRAIN_START
    obs, rewards, terminated, truncated, info = env.step(np.stack([DONUT, STRAIGHT, DONUT]))
    assert obs.shape == (3, 6) and rewards.shape == terminated.shape == truncated.shape == (3,)
    assert env.racing.tolist() == [True, True, True]
    assert env.reset(options=on(5))[1]["track_seed"].tolist() == [5, 5, 5]
    with pytest.raises(EnvArgumentError, match="n_cars = 0; allowed: a whole number >= 1"):
        MultiCarEnv(n_cars=0)


def test_multi_car_env_cars_drive_as_each_would_alone():
    n, ticks = 3, 120
    env = MultiCarEnv(n_cars=n, reward="progress", max_ticks=ticks)
    alone = [RaceEnv(reward="progress", max_ticks=ticks) for _ in range(n)]
    obs, _ = env.reset(options=on(2))
    for i, single in enumerate(alone):
        np.testing.assert_array_equal(obs[i], single.reset(options=on(2))[0])
    rng = np.random.default_rng(1)
    ended = np.zeros(n, dtype=bool)
    tick = 0
    while not ended.all():
        actions = rng.uniform([-1, 0], [1, 1], (n, 2)).astype(np.float32)
        actions[0] = DONUT  # car 0 crashes early and sits out the race
        actions[1] = STRAIGHT  # car 1 waits at the spawn until time is up
        obs, rewards, terminated, truncated, info = env.step(actions)
        tick += 1
        for i, single in enumerate(alone):
            if ended[i]:
                assert rewards[i] == 0 and not terminated[i] and not truncated[i]
                continue
            s_obs, s_reward, s_term, s_trunc, s_info = single.step(actions[i])
            np.testing.assert_array_equal(obs[i], s_obs)
            assert (rewards[i], terminated[i], truncated[i]) == (s_reward, s_term, s_trunc)
            assert {k: info[k][i].item() for k in INFO_KEYS} == s_info
        ended |= terminated | truncated
        assert env.racing.tolist() == (~ended).tolist()
    assert tick == ticks and truncated[1] and info["crashed"][0] and not info["crashed"][1]
    with pytest.raises(ResetNeeded, match="the race has ended"):
        env.step(np.zeros((n, 2)))


# ------------------------------------------------------------------------ stable-baselines3


def load_doc(name: str):
    """A script of docs/ as a module."""
    path = Path(__file__).parent.parent / "docs" / name
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                    reason="stable-baselines3 is not installed")
def test_stable_baselines3_td3_trains_saves_loads_and_scores_as_racer_eval(tmp_path):
    from racer.agents.base import Brain
    from racer.training.evaluate import evaluate, evaluation_tracks

    doc = load_doc("sb3_td3.py")
    model = doc.train(steps=400, learning_starts=300)  # 100 updates: the route, not learning
    assert model.num_timesteps == 400
    path = tmp_path / "td3_racer.zip"
    model.save(path)
    loaded = doc.load(str(path), gymnasium.make(ENV_ID))  # the weights only, no pickle
    obs = np.random.default_rng(0).uniform(0, 1, (20, 6)).astype(np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0],
                                  model.predict(obs, deterministic=True)[0])

    class SB3Brain(Brain):
        def act(self, obs: np.ndarray) -> np.ndarray:
            return loaded.predict(obs, deterministic=True)[0].astype(np.float64)

    ours = doc.evaluate(loaded, tracks=2)
    theirs = evaluate(SB3Brain(), evaluation_tracks(2, 0))
    assert ours == {k: theirs[k] for k in ours}  # the env's route is racer eval's
