"""The command line as a user meets it: output, JSON, exit status, one-line errors."""

import json
import subprocess
import sys

import pytest

from racer.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "racer.cli", *args], capture_output=True,
                          text=True, timeout=120)


def test_bench_sim_prints_car_steps_and_ticks_per_second_as_json(capsys):
    assert main(["bench", "sim", "--seconds", "0.3", "--cars", "8", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["car_steps_per_s"] > 0 and result["ticks_per_s"] > 0 and result["cars"] == 8
    assert result["episodes"] >= 1


def test_play_runs_a_headless_race_and_says_so(capsys):
    assert main(["play", "--seed", "2", "--cars", "3", "--ticks", "400", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["ticks"] == 400 and result["pursuit_score"] > 10
    assert "headless" in result["summary"]


def test_play_on_a_track_file(tmp_path, capsys):
    from racer.track import generate_track

    path = tmp_path / "mine.json"
    generate_track(9).save(path)
    assert main(["play", "--track", str(path), "--cars", "2", "--ticks", "100"]) == 0
    assert "mine.json" in capsys.readouterr().out


@pytest.mark.parametrize("args,needle", [
    (["play", "--track", "no/such/track.json"], "no/such/track.json"),
    (["play", "--cars", "0"], "--cars"),
    (["bench", "sim", "--seconds", "0"], "--seconds"),
])
def test_user_errors_print_one_line_and_exit_2(args, needle):
    done = run(*args)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and needle in done.stderr
    assert "Traceback" not in done.stderr


def test_every_command_has_help():
    for args in (["--help"], ["play", "--help"], ["bench", "--help"]):
        done = run(*args)
        assert done.returncode == 0 and "usage: racer" in done.stdout
