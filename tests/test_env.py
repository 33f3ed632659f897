"""The gymnasium environments: gymnasium's own checker, the spaces, seeding, termination,
the rewards, rendering (headless pyglet), the vector env's autoreset, make / make_vec, and
a short stable-baselines3 TD3 run."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import warnings
from collections.abc import Iterator

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from racer.agents.pursuit import PursuitController
from racer.car.params import CarParams
from racer.env import ENV_ID, RaceEnv, RaceVectorEnv, ResetNeeded
from racer.errors import ActionError, ConfigError, RacerError
from racer.reward import SPEED_BONUS
from racer.track import generate_track

STRAIGHT = np.array([0.0, 0.0], dtype=np.float32)
"""Steer straight, no throttle: the car stays at the spawn."""
DONUT = np.array([1.0, 1.0], dtype=np.float32)
"""Full lock left at full throttle: a circle of about 270 px radius, wider than the road."""


def pursue(env: RaceEnv, ticks: int) -> tuple[list[float], dict, bool, bool]:
    """Drive ``env`` (already reset) with the scripted driver; rewards, last info and the
    last terminated and truncated."""
    world = env.unwrapped.world
    driver = PursuitController(world.track, corner_margin=1.3)
    rewards, info, terminated, truncated = [], {}, False, False
    for _ in range(ticks):
        action = driver.act_world(world)[0].astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        if terminated or truncated:
            break
    return rewards, info, terminated, truncated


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


# ------------------------------------------------------------------------ gymnasium's API


def test_check_env_passes_without_warnings(no_warnings):
    env = gymnasium.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)


def test_check_env_with_every_render_mode_passes_without_warnings(headless_gl):
    env = gymnasium.make(ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # pyglet's image decoder leaves the car sprite's file to the garbage collector.
        warnings.simplefilter("ignore", ResourceWarning)
        check_env(env.unwrapped)  # makes and renders a "human" env too: headless here
    env.close()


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
    env.reset(seed=0)
    speeds = []
    for _ in range(30):
        obs, _, terminated, _, _ = env.step(np.array([0.0, 1.0], dtype=np.float32))
        assert obs in env.observation_space
        speeds.append(obs[5])
        if terminated:
            break
    assert max(speeds) == pytest.approx(0.95)  # min(v + a, max_speed) * friction / max_speed


def test_reset_with_a_seed_races_the_track_of_that_seed():
    env = RaceEnv()
    for seed in (0, 17, 123456):
        obs, info = env.reset(seed=seed)
        assert obs.shape == (6,) and obs.dtype == np.float32
        assert info == {"track_seed": seed, "score": 0}
        np.testing.assert_array_equal(env.track.walls, generate_track(seed).walls)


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
    env.reset(seed=5)
    seeds = [env.reset()[1]["track_seed"] for _ in range(3)]
    env.reset(seed=5)
    assert [env.reset()[1]["track_seed"] for _ in range(3)] == seeds
    assert len(set(seeds)) == 3
    np.testing.assert_array_equal(env.track.walls, generate_track(seeds[-1]).walls)


def test_a_crash_terminates_the_episode():
    env = RaceEnv()
    env.reset(seed=2)
    steps, terminated, truncated, info = drive_until_done(env, DONUT)
    assert terminated and not truncated
    assert steps < 200 and info["tick"] == steps
    assert not env.unwrapped.world.alive[0]


def test_the_time_limit_truncates_the_episode():
    env = RaceEnv(max_ticks=50)
    env.reset(seed=2)
    steps, terminated, truncated, info = drive_until_done(env, STRAIGHT)
    assert steps == 50 and truncated and not terminated
    assert info == {"score": 0, "gained": 0, "tick": 50}


def test_checkpoint_rewards_sum_to_the_final_score():
    env = RaceEnv(max_ticks=400)
    env.reset(seed=4)
    rewards, info, terminated, truncated = pursue(env, 400)
    assert truncated and not terminated
    assert info["score"] >= 10
    assert sum(rewards) == info["score"]
    assert set(rewards) <= {0.0, 1.0}


def test_progress_reward_is_about_one_a_tick_at_top_speed():
    env = RaceEnv(reward="progress", max_ticks=300)
    env.reset(seed=4)
    rewards, info, _, _ = pursue(env, 300)
    # The top speed is 19 px a tick: 1.0 along the centre line (more cutting inside a bend).
    assert 0.8 < np.median(rewards) <= 1.0
    assert 0 < min(rewards) and max(rewards) < 1.5
    # the lap's length in px / 19 px a tick, per checkpoint of the K on the track
    k = len(env.track.checkpoints)
    per_checkpoint = env.track.lap_length / k / 19.0
    assert sum(rewards) == pytest.approx(info["score"] * per_checkpoint, rel=0.15)


def test_paper_reward_takes_the_papers_values():
    env = RaceEnv(reward="paper", max_ticks=200)
    env.reset(seed=4)
    _, reward, *_ = env.step(STRAIGHT)
    assert reward == pytest.approx(-0.5)  # at rest: slow, no speed bonus
    rewards, *_ = pursue(env, 200)
    allowed = np.concatenate([5.0 + SPEED_BONUS, -0.5 + SPEED_BONUS])
    assert np.isclose(np.array(rewards)[:, None], allowed[None, :]).any(axis=1).all()
    assert max(rewards) == pytest.approx(7.0)  # safe, and faster than 0.4 * max_speed


def test_crash_penalty_is_subtracted_on_the_crash():
    env = RaceEnv(crash_penalty=5.0)
    env.reset(seed=2)
    total = 0.0
    while True:
        _, reward, terminated, _, info = env.step(DONUT)
        total += reward
        if terminated:
            break
    assert reward == info["gained"] - 5.0
    assert total == info["score"] - 5.0


def test_a_track_file_is_raced_every_episode(tmp_path):
    path = tmp_path / "seven.json"
    generate_track(7).save(path)
    env = RaceEnv(track=str(path))
    for seed in (None, 1, 2):
        _, info = env.reset(seed=seed)
        assert info["track_seed"] == 7
        np.testing.assert_array_equal(env.track.walls, generate_track(7).walls)


@pytest.mark.parametrize("kwargs, named", [
    ({"reward": "speed"}, "reward"),
    ({"max_ticks": 0}, "max_ticks"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"crash_penalty": -1.0}, "crash_penalty"),
])
def test_bad_arguments_name_themselves(kwargs, named):
    with pytest.raises(ConfigError, match=named):
        RaceEnv(**kwargs)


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
    env.reset(seed=2)
    steps, terminated, truncated, info = drive_until_done(env, action)
    assert {"terminated": terminated, "truncated": truncated}[ended]
    with pytest.raises(ResetNeeded, match=r"episode has ended: call reset\(\)") as caught:
        env.step(action)
    assert isinstance(caught.value, RacerError)
    assert isinstance(caught.value, gymnasium.error.ResetNeeded)
    assert env.unwrapped.world.tick == steps  # the refused step did not tick
    env.reset(seed=2)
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


def test_importing_racer_imports_neither_gymnasium_nor_pyglet():
    code = ("import sys, racer, racer.world, racer.track\n"
            "assert 'gymnasium' not in sys.modules\n"
            "import racer.env, gymnasium\n"
            "assert 'racer/Race-v0' in gymnasium.registry\n"
            "assert 'pyglet' not in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_make_returns_a_race_env_with_its_arguments():
    env = gymnasium.make(ENV_ID, reward="progress", max_ticks=30)
    assert isinstance(env.unwrapped, RaceEnv)
    assert env.unwrapped.reward_kind == "progress" and env.unwrapped.max_ticks == 30
    assert env.spec.max_episode_steps is None  # the env truncates itself
    env.reset(seed=1)
    steps, _, truncated, _ = drive_until_done(env, STRAIGHT)
    assert steps == 30 and truncated


# ------------------------------------------------------------------------------ rendering


def share_near(img: np.ndarray, colour: tuple[int, int, int], tol: int = 12) -> float:
    return float((np.abs(img.astype(int) - colour).max(axis=2) <= tol).mean())


def test_rgb_array_frame_shows_grass_and_asphalt_round_the_car(headless_gl):
    from racer.ui.render import ASPHALT, GRASS

    env = RaceEnv(render_mode="rgb_array")
    env.reset(seed=3)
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
    assert info["track_seed"].tolist() == [10, 11, 12, 13]
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs.shape == (4, 6) and obs in envs.observation_space
    assert rewards.shape == terminated.shape == truncated.shape == (4,)
    assert terminated.dtype == truncated.dtype == bool
    assert info["tick"].tolist() == [1, 1, 1, 1] and info["_tick"].all()


def test_each_sub_env_races_its_own_track():
    envs = RaceVectorEnv(num_envs=3)
    envs.reset(seed=20)
    for i, world in enumerate(envs.worlds):
        np.testing.assert_array_equal(world.track.walls, generate_track(20 + i).walls)
    walls = [world.track.walls for world in envs.worlds]
    assert not any(np.array_equal(walls[i], walls[j]) for i, j in ((0, 1), (0, 2), (1, 2)))


def test_vector_env_autoresets_on_the_next_step():
    envs = RaceVectorEnv(num_envs=3, max_ticks=60)
    first, _ = envs.reset(seed=30)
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
    assert info["_track_seed"].tolist() == [True, False, False]
    assert info["_tick"].tolist() == [False, True, True]
    assert info["tick"][1:].tolist() == [ended_at + 1] * 2
    # The others run out of time together, and reset together on the step after.
    for _ in range(60 - ended_at - 2):
        obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
        assert not truncated[1:].any()
    obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
    assert truncated[1:].all() and not terminated.any()
    obs, rewards, terminated, truncated, info = envs.step(np.zeros((3, 2)))
    assert (rewards[1:] == 0).all() and not (terminated | truncated).any()
    assert info["_track_seed"].tolist() == [False, True, True]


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


# ------------------------------------------------------------------------ stable-baselines3


@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                    reason="stable-baselines3 is not installed")
def test_stable_baselines3_td3_trains_on_the_env():
    sb3 = pytest.importorskip("stable_baselines3")
    env = gymnasium.make(ENV_ID)
    model = sb3.TD3("MlpPolicy", env, learning_starts=500, batch_size=64,
                    policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=2000)
    assert model.num_timesteps == 2000
    obs, _ = env.reset(seed=1)
    for _ in range(50):
        action, _ = model.predict(obs, deterministic=True)
        assert action in env.action_space
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()
