"""The gymnasium environments: registration by ``import racer``, gymnasium's own checker on
every registered id, the spaces, seeding, the training set and the track options, the info,
termination, the rewards and rendering (headless pyglet). Actions and the arrow keys:
test_env_actions.py; the vector env, the multi-car env and stable-baselines3:
test_env_vector.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from envkit import (
    DONUT,
    IDS,
    INFO_KEYS,
    STRAIGHT,
    drive_until_done,
    on,
    pursue,
    share_near,
)
from gymnasium.utils.env_checker import check_env

import racer
from racer.car.params import CarParams
from racer.env import (
    ENV_ID,
    PROGRESS_ENV_ID,
    REWARD_THRESHOLDS,
    TRAIN_START,
    TRAIN_TRACKS,
    EnvArgumentError,
    RaceEnv,
)
from racer.errors import ConfigError
from racer.reward import SPEED_BONUS
from racer.track import generate_track
from racer.training import TRAIN_SEED_BASE
from racer.training.evaluate import VALIDATION_SEED_BASE
from racer.world import EPISODE_TICKS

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
    # docs/env_thresholds.py measures them: the README's 117.6 for the pursuit driver
    assert REWARD_THRESHOLDS == {ENV_ID: 117.6, PROGRESS_ENV_ID: 1145.2}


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


HUGE = 10**5000  # Python refuses to write an int of more than 4,300 digits


@pytest.mark.parametrize("where, value", [
    ("track", [[0.0, 0.0]] * 2_000_000),
    ("track", np.zeros((1_000_000, 2, 2))),
    ("track", HUGE),
    ("track_seed", HUGE),
    ("track_seed", np.arange(10**6)),
    ("track_seed", [0] * 10**6),
    ("num_tracks", HUGE),
    ("max_ticks", np.float64("nan")),
    ("reward", np.array(["paper", "progress"])),
    ("render_mode", ["rgb_array"] * 10**6),
    ("crash_penalty", float("inf")),
    ("car", {"max_speed": float("nan")}),
], ids=["2e6 points", "an array", "5,000 digits", "seed of 5,000 digits", "seed array",
        "seed list", "num_tracks of 5,000 digits", "NaN max_ticks", "reward array",
        "render_mode list", "inf penalty", "car dict"])
def test_oversized_or_odd_arguments_are_one_short_line(where, value):
    """Through make(...), the constructor or reset(options=...): one short line, never the
    whole value written out (millions of points took seconds and 36 MB of message) nor
    Python's ValueError for an int it will not write."""
    calls = [] if where == "track_seed" else [lambda: RaceEnv(**{where: value})]
    if where == "track":
        calls += [lambda: gymnasium.make(ENV_ID, track=value)]
    if where in ("track", "track_seed"):
        calls += [lambda: RaceEnv().reset(options={where: value}),
                  lambda: racer.env.RaceVectorEnv(2).reset(options={where: value})]
    for call in calls:
        with pytest.raises(EnvArgumentError) as caught:
            call()
        message = str(caught.value)
        assert "\n" not in message and len(message) < 200, message
        assert message.startswith((f"{where} = ", f"reset options: {where} = "))


@pytest.fixture
def track_file(tmp_path):
    """A generated track's JSON, changed: one of its numbers, or its walls made long."""
    from racer.track import generate_track

    path = tmp_path / "track.json"
    generate_track(3).save(path)
    text = path.read_text()

    def changed(how: str):
        data = json.loads(text)
        if how == "too many points":
            data["left"] = data["left"] * 100  # 10,000 points a wall at most
            return write(json.dumps(data))
        first = json.dumps(data["left"][0][0])
        number = {"NaN": "NaN", "Infinity": "1e400", "huge": "9" * 400}[how]
        return write(text.replace(first, number, 1))

    def write(new: str):
        path.write_text(new)
        return path

    return changed


@pytest.mark.parametrize("how", ["NaN", "Infinity", "huge", "too many points"])
def test_a_track_file_with_non_finite_or_oversized_data_is_one_racer_error_line(track_file,
                                                                                how):
    """make(..., track=FILE) and reset(options={"track": FILE}) read the file with the
    track readers' own checks (racer/track/formats.py): one line naming the file."""
    path = track_file(how)
    for call in (lambda: gymnasium.make(ENV_ID, track=str(path)),
                 lambda: RaceEnv().reset(options={"track": path}),
                 lambda: racer.env.RaceVectorEnv(2).reset(options={"track": str(path)})):
        with pytest.raises(racer.errors.RacerError) as caught:
            call()
        message = str(caught.value)
        assert message.startswith(str(path)) and "\n" not in message and len(message) < 300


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


# ------------------------------------------------------------------------------ rendering


def test_rgb_array_frame_shows_grass_and_asphalt_round_the_car(headless_gl):
    from racer.ui.world.render import ASPHALT, GRASS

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


