"""The vector env against gymnasium's SyncVectorEnv in every autoreset mode, make_vec, the
multi-car env, and stable-baselines3 through docs/sb3_td3.py's route."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from envkit import (
    DONUT,
    INFO_KEYS,
    STRAIGHT,
    on,
)
from gymnasium.vector import AutoresetMode

from racer.env import (
    ENV_ID,
    PROGRESS_ENV_ID,
    TRAIN_START,
    EnvArgumentError,
    MultiCarEnv,
    RaceEnv,
    RaceVectorEnv,
    ResetNeeded,
)
from racer.errors import ActionError
from racer.track import generate_track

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


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_an_all_false_reset_mask_resets_nothing_and_returns_the_observations(mode):
    """A loop that resets ``terminated | truncated`` after every step: on a step where none
    ended, nothing resets, the observations and every race go on as they were."""
    envs = RaceVectorEnv(num_envs=3, autoreset_mode=mode)
    with pytest.raises(ResetNeeded, match="reset_mask is all False before the first reset"):
        envs.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    envs.reset(seed=1)
    for _ in range(10):
        obs, *_ = envs.step(np.array([[0.0, 1.0]] * 3))
    ticks = [world.tick for world in envs.worlds]
    same, info = envs.reset(seed=7, options={"reset_mask": np.zeros(3, dtype=bool)})
    np.testing.assert_array_equal(same, obs)
    assert same.dtype == np.float32 and same.shape == (3, 6)
    assert [world.tick for world in envs.worlds] == ticks == [10, 10, 10]
    assert "_score" in info and not any(mask.any() for key, mask in info.items()
                                        if key.startswith("_"))
    after = envs.step(np.array([[0.0, 1.0]] * 3))[0]
    twin = RaceVectorEnv(num_envs=3, autoreset_mode=mode)
    twin.reset(seed=1)
    for _ in range(11):
        expected = twin.step(np.array([[0.0, 1.0]] * 3))[0]
    np.testing.assert_array_equal(after, expected)  # as if there had been no reset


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



@pytest.mark.parametrize("n_cars", [0, 10_001, 2.5])
def test_multi_car_env_refuses_a_bad_number_of_cars(n_cars):
    with pytest.raises(EnvArgumentError, match=r"^n_cars = .*allowed: a whole number >= 1"):
        MultiCarEnv(n_cars=n_cars)


@pytest.mark.parametrize("reward", ["checkpoints", "paper", "progress"])
def test_vector_env_steps_every_sub_env_in_one_world_as_n_single_envs(reward):
    n, seed = 8, 70
    envs = RaceVectorEnv(num_envs=n, reward=reward, max_ticks=40, crash_penalty=2.0)
    singles = [RaceEnv(reward=reward, max_ticks=40, crash_penalty=2.0) for _ in range(n)]
    obs, info = envs.reset(seed=seed)
    assert envs.world.n_tracks == n and envs.world.n_cars == n  # one World, a track each
    for i, env in enumerate(singles):
        single_obs, single_info = env.reset(seed=seed + i)
        np.testing.assert_array_equal(obs[i], single_obs)
        assert {k: info[k][i].item() for k in INFO_KEYS} == single_info
    rng = np.random.default_rng(3)
    ended = np.zeros(n, dtype=bool)
    for _ in range(150):
        actions = rng.uniform([-1, 0], [1, 1], (n, 2)).astype(np.float32)
        actions[::3] = DONUT  # some crash, the others run out of time
        obs, rewards, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                expected, single_info = env.reset()
                reward_i, term, trunc = 0.0, False, False
            else:
                expected, reward_i, term, trunc, single_info = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], expected)
            assert (rewards[i], terminated[i], truncated[i]) == (reward_i, term, trunc)
            assert {k: info[k][i].item() for k in INFO_KEYS} == single_info
        ended = terminated | truncated
    assert len({int(s) for s in info["track_seed"]}) == n  # each on its own track
