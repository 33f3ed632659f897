"""`racer bench sim --tracks K` and `racer bench env`: they run and print their figures
(the figures themselves are measured by hand, never asserted in a test)."""

import json

import pytest

from racer.cli import main


def test_bench_sim_drives_several_tracks_in_one_world(capsys):
    assert main(["bench", "sim", "--seconds", "0.3", "--cars", "6", "--tracks", "3",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["cars"] == 18 and result["tracks"] == 3
    assert result["car_steps_per_s"] > 0 and result["episodes"] > 3  # tracks restart alone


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
