"""The vector env's step pass (racer.env.batch): compiled and numpy twins give the same
steps, the compiled reward is racer.reward's, and every step returns fresh arrays."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from functools import partial
from types import SimpleNamespace

import numpy as np
import pytest
from envkit import DONUT
from gymnasium.vector import AutoresetMode

from racer.agents.pursuit import PursuitController
from racer.env import RaceEnv, RaceVectorEnv, batch
from racer.reward import REWARDS, SPEED_STEPS, CentreLine, shaped_reward
from racer.track import generate_track

compiled = pytest.mark.skipif(batch.NUMBA is None, reason="numba is not installed")


def same(a, b, where: str) -> None:
    """Equal results, dicts key by key (in the same order), arrays of the same dtype."""
    if isinstance(a, tuple | list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for key in a:
            same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and len(a) == len(b), where
        for x, y in zip(a, b, strict=True):
            assert type(x) is type(y), where
            if x is not None:
                same(x, y, where)
    else:
        assert type(a) is type(b), where
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype, where
        np.testing.assert_array_equal(a, b, err_msg=where)


def numpy_env(monkeypatch, **kwargs) -> RaceVectorEnv:
    with monkeypatch.context() as patch:
        patch.setattr(batch, "KERNELS", batch.NUMPY)
        env = RaceVectorEnv(**kwargs)
    assert env._kernels is batch.NUMPY
    return env


@compiled
@pytest.mark.parametrize("mode", list(AutoresetMode))
@pytest.mark.parametrize("reward", REWARDS)
def test_compiled_and_numpy_step_passes_give_the_same_steps(monkeypatch, mode, reward):
    n = 6
    kwargs = {"num_envs": n, "reward": reward, "max_ticks": 30, "crash_penalty": 1.5,
              "autoreset_mode": mode}
    fast, slow = RaceVectorEnv(**kwargs), numpy_env(monkeypatch, **kwargs)
    assert fast._kernels is batch.NUMBA
    same(fast.reset(seed=9), slow.reset(seed=9), "reset")
    rng = np.random.default_rng(1)
    ended = np.zeros(n, dtype=bool)
    for step in range(120):
        if mode == AutoresetMode.DISABLED and ended.any():
            mask = {"reset_mask": ended.copy()}
            same(fast.reset(options=mask), slow.reset(options=dict(mask)), f"mask {step}")
        actions = rng.uniform([-1, 0], [1, 1], (n, 2)).astype(np.float32)
        actions[::4] = DONUT
        actions[1] = (0.0, 1.0)  # full throttle, straight on: some checkpoints
        result = fast.step(actions)
        same(result, slow.step(actions), f"step {step}")
        ended = result[2] | result[3]


@pytest.mark.parametrize("kernels", ["numba", "numpy"])
def test_laps_close_and_episodes_run_out_as_in_single_envs(monkeypatch, kernels):
    if kernels == "numba" and batch.NUMBA is None:
        pytest.skip("numba is not installed")
    track, n = generate_track(7), 2
    make = RaceVectorEnv if kernels == "numba" else partial(numpy_env, monkeypatch)
    envs = make(num_envs=n, track=track, max_ticks=660)
    singles = [RaceEnv(track=track, max_ticks=660) for _ in range(n)]
    envs.reset(seed=0)
    for env in singles:
        env.reset(seed=0)
    driver = PursuitController(track, corner_margin=1.3)
    ended, closed, ran_out = np.zeros(n, dtype=bool), 0, 0
    for _ in range(680):
        actions = driver.act_world(envs.world).astype(np.float32)
        actions[1, 1] *= 0.99  # the second car a little behind: its lap closes later
        _, rewards, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                (_, single), reward, term, trunc = env.reset(), 0.0, False, False
            else:
                _, reward, term, trunc, single = env.step(actions[i])
            assert (rewards[i], terminated[i], truncated[i]) == (reward, term, trunc)
            assert {k: info[k][i] for k in batch.INFO_KEYS} == single
            assert type(info["lap_finished"][i]) is type(single["lap_finished"])
        ended = terminated | truncated
        closed += int(sum(info["lap_finished"]))
        ran_out += int(truncated.sum())
    assert closed == n and ran_out == n


def test_car_reward_is_shaped_reward_of_each_car():
    rng = np.random.default_rng(2)
    n = 400
    obs = rng.uniform(0, 1, (n, 6)).astype(np.float32)
    obs[100:, :5] = np.maximum(obs[100:, :5], 0.41)  # many cars whose readings are safe
    edges = np.float32([0.4, 0.1, *SPEED_STEPS])  # the thresholds as float32 and beside
    edges = np.concatenate([edges, np.nextafter(edges, 0), np.nextafter(edges, 1)])
    m = len(edges)
    obs[100:100 + m, 5] = edges  # speed on an edge
    obs[200:200 + m, 2], obs[200:200 + m, 5] = edges, 0.5  # a reading on an edge
    gained = rng.integers(0, 2, n)
    crashed = rng.uniform(size=n) < 0.3
    progress = rng.normal(0, 20, n)
    for kind, name in enumerate(REWARDS):
        expected = shaped_reward(name, obs, progress, gained, crashed, 1.5, 19.0)
        for reward in {batch.car_reward, getattr(batch.car_reward, "py_func", None)} - {None}:
            got = [reward(kind, obs, i, gained[i], crashed[i], progress[i], 1.5, 19.0)
                   for i in range(n)]
            assert got == expected.astype(np.float64).tolist(), name


@pytest.mark.parametrize("kernels", [batch.NUMBA, batch.NUMPY], ids=["numba", "numpy"])
def test_centre_lines_place_cars_as_each_track_s_centre_line(kernels):
    if kernels is None:
        pytest.skip("numba is not installed")
    tracks = [generate_track(seed) for seed in (3, 4, 5)]
    lines = batch.CentreLines(3, kernels)
    for i, track in enumerate(tracks):
        lines.set(i, track)
    rng = np.random.default_rng(4)
    envs = np.arange(3)
    for _ in range(5):
        x, y = rng.uniform(-200, 1400, 3), rng.uniform(-200, 900, 3)
        single = [CentreLine(t.centerline).position(x[i:i + 1], y[i:i + 1])[0]
                  for i, t in enumerate(tracks)]
        assert lines.position(envs, x, y).tolist() == single
        position, progress = lines.position(envs, x, y), np.zeros(3)
        moved_x, moved_y = x + rng.normal(0, 15, 3), y + rng.normal(0, 15, 3)
        after = lines.position(envs, moved_x, moved_y)
        lines.step(moved_x, moved_y, position, progress)
        assert position.tolist() == after.tolist()
        assert progress.tolist() == lines.gained(envs, lines.position(envs, x, y),
                                                 after).tolist()


@pytest.mark.parametrize("kernels", [batch.NUMBA, batch.NUMPY], ids=["numba", "numpy"])
def test_a_centre_line_with_a_segment_of_length_0_places_cars_as_numpy_does(kernels):
    if kernels is None:
        pytest.skip("numba is not installed")
    points = generate_track(3).centerline
    line = SimpleNamespace(centerline=np.concatenate([points[:5], points[4:]]))
    lines = batch.CentreLines(1, kernels)
    lines.set(0, line)
    x, y = points[10:11, 0] + 3.0, points[10:11, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        expected = CentreLine(line.centerline).position(x, y)
        got = lines.position(np.arange(1), x, y)
    assert np.isnan(expected).all() and np.isnan(got).all()


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_every_step_returns_fresh_arrays(mode):
    n = 4
    env = RaceVectorEnv(num_envs=n, max_ticks=25, autoreset_mode=mode)
    env.reset(seed=3)
    actions = np.tile(np.float32([0.0, 1.0]), (n, 1))
    actions[0] = DONUT
    kept, ended = [], np.zeros(n, dtype=bool)
    for _ in range(100):
        if mode == AutoresetMode.DISABLED and ended.any():
            env.reset(options={"reset_mask": ended.copy()})
        step = env.step(actions)
        ended = step[2] | step[3]
        kept.append((step, copy.deepcopy(step)))
        arrays = [a for a in (*step[:4], *step[4].values()) if isinstance(a, np.ndarray)]
        for i, a in enumerate(arrays):  # none shares memory with another of the step
            assert not any(np.shares_memory(a, b) for b in arrays[i + 1:])
    assert any(s[2].any() for s, _ in kept) and any(s[3].any() for s, _ in kept)
    for step, snapshot in kept:  # what each step returned, untouched by the later ones
        same(step, snapshot, "kept")


@pytest.mark.parametrize("actions", [
    np.tile(np.float32([0.3, 0.8]), (3, 1)),  # float32
    np.tile([0.3, 0.8], (3, 1)),  # float64
    np.asfortranarray(np.tile([0.3, 0.8], (3, 1))),  # not C-contiguous
    np.tile([0.3, 0.8], (3, 1)).astype(">f8"),  # big-endian
    [[0.3, 0.8]] * 3,  # a list, through as_actions
    np.tile([0, 1], (3, 1)),  # ints
])
def test_actions_of_every_kind_step_as_float64(actions):
    ours, reference = RaceVectorEnv(num_envs=3), RaceVectorEnv(num_envs=3)
    ours.reset(seed=5)
    reference.reset(seed=5)
    for _ in range(5):
        expected = reference.step(np.asarray(actions, dtype=np.float64))
        same(ours.step(actions), expected, "step")


def test_without_numba_the_numpy_twin_serves():
    code = ("import racer.env.batch as b, racer.env as e; assert b.KERNELS is b.NUMPY; "
            "v = e.RaceVectorEnv(num_envs=2); v.reset(seed=0); v.step([[0, 1], [1, 1]])")
    env = {**os.environ, "RACER_NO_NUMBA": "1"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=120)
