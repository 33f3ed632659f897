"""`racer bench sim --tracks K` and `racer bench env`: they run and print their figures
(the figures themselves are measured by hand, never asserted in a test)."""

import json
import math

import numpy as np
import pytest

from racer.bench.sim import _breakdown
from racer.cli import main

BREAKDOWN = ("network_us_a_tick", "network_ns_a_live_car", "step_us_a_tick",
             "step_ns_a_live_car", "fresh_track_us", "fresh_ns_a_car_step")


def test_bench_sim_drives_several_tracks_in_one_world(capsys):
    assert main(["bench", "sim", "--seconds", "0.3", "--cars", "6", "--tracks", "3",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["cars"] == 18 and result["tracks"] == 3
    assert result["car_steps_per_s"] > 0 and result["episodes"] > 3  # tracks restart alone


def test_bench_sim_breakdown_splits_the_time_only_when_asked(capsys):
    assert main(["bench", "sim", "--seconds", "0.3", "--tracks", "2", "--json"]) == 0
    assert not set(BREAKDOWN) & set(json.loads(capsys.readouterr().out))
    assert main(["bench", "sim", "--seconds", "0.3", "--tracks", "2", "--breakdown",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert all(math.isfinite(result[key]) for key in BREAKDOWN)
    assert result["step_ns_a_live_car"] > 0 and result["fresh_track_us"] > 0
    assert main(["bench", "sim", "--seconds", "0.2", "--breakdown"]) == 0  # as text too
    assert "step_ns_a_live_car" in capsys.readouterr().out


def test_the_breakdown_recovers_a_cost_a_tick_and_a_cost_a_live_car():
    live = np.array([40, 31, 22, 9, 3, 40, 17], dtype=float)
    network = 1.5e-6 + 30e-9 * live  # seconds a call
    step = 4e-6 + 150e-9 * live
    figures = _breakdown(np.stack([live, network, step], axis=1), new_tracks_s=0.02,
                         episodes=100, car_steps=200_000)
    assert figures == {"network_us_a_tick": 1.5, "network_ns_a_live_car": 30.0,
                       "step_us_a_tick": 4.0, "step_ns_a_live_car": 150.0,
                       "fresh_track_us": 200.0, "fresh_ns_a_car_step": 100.0}


@pytest.mark.parametrize("policy", ["steady", "random"])
def test_bench_env_times_the_vector_env_beside_gymnasiums_sync_vector_env(capsys, policy):
    assert main(["bench", "env", "--envs", "4", "--seconds", "0.6", "--policy", policy,
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["env_steps_per_s"] > 0 and result["sync_env_steps_per_s"] > 0
    assert result["envs"] == 4 and result["policy"] == policy


@pytest.mark.parametrize(("args", "named"), [(["--tracks", "0"], "--tracks"),
                                             (["--envs", "0"], "--envs"),
                                             (["--cars", "4000", "--tracks", "4"], "in all")])
def test_a_bench_too_small_or_too_big_is_refused_in_one_line(capsys, args, named):
    assert main(["bench", "sim", *args]) == 2
    err = capsys.readouterr().err
    assert named in err and len(err.strip().splitlines()) == 1
