"""The command line as a user meets it: output, JSON, exit status, one-line errors."""

import json
import os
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


def test_play_headless_runs_the_window_and_measures_it(tmp_path, capsys):
    shot = tmp_path / "race.png"
    assert main(["play", "--headless", "--brain", "ea", "--ticks", "120", "--screenshot",
                 str(shot), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["ticks"] >= 120 and result["frames"] > 0 and result["brain"] == "ea"
    assert shot.read_bytes()[:4] == b"\x89PNG"


def test_play_headless_without_a_brain_races_the_configs_brain_else_ea(tmp_path, capsys):
    assert main(["play", "--headless", "--ticks", "100", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["brain"] == "ea" and result["ticks"] >= 100  # no one clicks the picker
    config = tmp_path / "ddpg.toml"
    config.write_text('[run]\nbrain = "ddpg"\n')
    assert main(["play", "--headless", "--config", str(config), "--ticks", "40", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["brain"] == "ddpg"


def test_play_without_a_display_says_so_and_runs_the_headless_demo():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "racer.cli"], capture_output=True,
                          text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    assert "no display" in done.stderr and "generation 10" in done.stdout
    assert "pursuit driver" in done.stdout


@pytest.mark.parametrize("args,needle", [
    (["play", "--track", "no/such/track.json"], "no/such/track.json"),
    (["play", "--headless", "--ticks", "0"], "--ticks"),
    (["play", "--headless", "--screenshot", "no/such/dir/x.png"], "--screenshot"),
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


def test_play_takes_a_config_as_train_does(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text("[run]\nmax_ticks = 30\n[evolution]\npopulation = 6\n")
    assert main(["play", "--headless", "--agent", "ea", "--config", str(config), "--ticks",
                 "70", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["ticks"] >= 70
    config.write_text("[evolution]\npopulation = 1\n")
    assert main(["play", "--headless", "--brain", "ea", "--config", str(config)]) == 2
    assert "evolution.population" in capsys.readouterr().err
