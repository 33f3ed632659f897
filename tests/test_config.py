"""Settings: defaults, TOML files, round trips and errors that name the file and key."""

from pathlib import Path

import pytest

from racer.config import Config, config_to_toml, load_config
from racer.errors import ConfigError

CONFIGS = sorted(Path(__file__).parent.parent.joinpath("configs").glob("*.toml"))


def test_the_defaults_hold_the_papers_numbers_plus_two_that_generalize():
    config = Config()
    e = config.evolution
    assert (e.population, e.parents, e.mutation_rate, e.shape) == (40, 3, 0.6, (6, 4, 4, 2))
    assert (e.mutation, e.mutation_share, e.hidden, e.biases) == ("uniform", 1.0, "linear",
                                                                  False)
    assert (e.elitism, e.tracks_per_generation) == (True, 8)
    assert (config.car.acceleration, config.car.friction, config.car.max_speed,
            config.car.rotation_speed) == (1.0, 0.95, 30.0, 4.0)
    assert config.run.max_ticks == 1200


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_every_preset_loads_and_round_trips(path, tmp_path):
    config = load_config(path)
    copy = tmp_path / "config.toml"
    copy.write_text(config_to_toml(config))
    assert load_config(copy) == config


def test_the_paper_preset_is_the_papers_setup():
    paper = load_config(Path(__file__).parent.parent / "configs" / "ea_paper.toml")
    assert paper.evolution == Config().evolution.__class__(
        elitism=False, tracks_per_generation=1)


@pytest.mark.parametrize("text,needle", [
    ("[evolution]\nshape = [6, 4, 3]\n", "evolution.shape"),
    ("[evolution]\nparents = 50\n", "evolution.parents"),
    ("[evolution]\nmutation = 'cauchy'\n", "uniform or gaussian"),
    ("[evolution]\nelitism = 1\n", "true or false"),
    ("[tea]\nsugar = 2\n", "unknown table [tea]"),
    ("[car]\nmax_speed = 0\n", "max_speed"),
    ("[run]\nagent = 'td3'\nbrain = 'ea'\n", "run.agent and run.brain are one setting"),
    ("[td3]\nupdates_per = 'episode'\n", "car_step or tick"),
    ("[td3]\nupdates_per_tick = 2\nupdates = 1\n", "keep those two"),
    ("[td3]\ntanh_penalty = -1\n", "td3.tanh_penalty"),
])
def test_bad_values_name_the_file_the_key_and_what_is_allowed(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as error:
        load_config(path)
    assert needle in str(error.value) and str(path) in str(error.value)


def test_missing_and_directory_configs_are_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="is a directory"):
        load_config(tmp_path)


def test_the_old_key_run_agent_reads_as_run_brain(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text("[run]\nagent = 'td3'\n")
    assert load_config(path).run.brain == "td3"


def test_the_old_key_updates_per_tick_reads_as_updates_per_tick(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text("[td3]\nupdates_per_tick = 2.0\n")
    td3 = load_config(path).td3
    assert (td3.updates, td3.updates_per) == (2.0, "tick")
    assert Config().td3.updates_per == "car_step"  # one update per car a tick: the paper's


def test_train_names_the_brains_that_train_for_an_unknown_one(tmp_path, capsys):
    from racer.cli import main

    path = tmp_path / "bad.toml"
    path.write_text("[run]\nbrain = 'dqn'\n")
    assert main(["train", "--config", str(path), "--out", str(tmp_path / "run")]) == 2
    error = capsys.readouterr().err
    assert f"{path}: run.brain = 'dqn'; allowed: ea, td3, ddpg" in error
    assert not (tmp_path / "run").exists()
