"""The presets by name: `--config ea_paper` from any folder, a path as before, a name that is
neither in one line listing the presets, a sweep's base by name, and the list of them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from racer import presets
from racer.cli import main
from racer.config import load_config
from racer.errors import ConfigError
from racer.training.sweep import load_spec

CHECKOUT = Path(__file__).parent.parent
SHIPPED = ["ddpg", "ea", "ea_paper", "td3", "td3_5cars", "td3_paper"]


def test_the_presets_are_the_toml_files_of_racer_configs():
    assert presets.names() == SHIPPED
    assert Path(os.fspath(presets.PRESETS)) == CHECKOUT / "racer" / "configs"


def test_the_top_level_configs_folder_is_a_link_to_the_presets():
    link = CHECKOUT / "configs"
    assert link.is_symlink() and os.readlink(link) == "racer/configs"
    assert (link / "sweeps" / "td3_default.toml").is_file()


def test_a_preset_name_loads_the_same_config_as_its_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no configs/ here
    assert load_config("ea_paper") == load_config(CHECKOUT / "configs" / "ea_paper.toml")
    assert load_config("ea_paper").evolution.tracks_per_generation == 1


def test_a_file_of_that_name_wins_over_the_preset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("ea").write_text("[evolution]\npopulation = 7\n")
    assert load_config("ea").evolution.population == 7


@pytest.mark.parametrize("text", ["eapaper", "ea_paper.toml", "configs/eapaper"])
def test_a_name_that_is_neither_a_file_nor_a_preset_is_refused(tmp_path, monkeypatch, text):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as error:
        load_config(text)
    message = str(error.value)
    assert text in message and "\n" not in message
    if presets.is_name(text):
        assert "presets: " + ", ".join(SHIPPED) in message


def test_the_command_line_names_the_presets_in_one_line_and_exits_2(tmp_path):
    done = subprocess.run([sys.executable, "-m", "racer", "train", "--config", "eapaper"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1
    assert done.stderr.startswith("racer: error: --config eapaper: neither a file nor a preset")
    assert "ea_paper" in done.stderr


def test_list_configs_prints_each_preset_and_what_it_is(capsys):
    assert main(["train", "--list-configs"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == SHIPPED
    described = dict(line.split(None, 1) for line in lines)
    assert described["ea_paper"] == "The paper's evolutionary algorithm, as the original game " \
        "runs it"
    assert described["td3"].endswith("(the TD3Config defaults; racer train --brain td3)")


def test_a_sweep_base_may_name_a_preset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "spec.toml"
    path.write_text('[sweep]\nbase = "td3_5cars"\nseeds = [0]\n')
    by_path = tmp_path / "by_path.toml"
    by_path.write_text(f'[sweep]\nbase = "{CHECKOUT / "configs" / "td3_5cars.toml"}"\n'
                       "seeds = [0]\n")
    assert load_spec(path).config(0, 0) == load_spec(by_path).config(0, 0)
    path.write_text('[sweep]\nbase = "td3_five"\nseeds = [0]\n')
    with pytest.raises(ConfigError, match="sweep.base = td3_five: neither a file nor a preset"):
        load_spec(path)


SWEEPS = sorted((CHECKOUT / "configs" / "sweeps").glob("*.toml"))


@pytest.mark.parametrize("path", SWEEPS, ids=[p.stem for p in SWEEPS])
def test_every_shipped_sweep_finds_its_base_through_the_link(path):
    spec = load_spec(path)  # base = "../td3_5cars.toml" and the like
    assert spec.config(0, spec.seeds[0]).run.seed == spec.seeds[0]


@pytest.mark.parametrize("brain", ["td3", "ddpg"])
def test_brain_without_config_trains_that_brains_preset(tmp_path, brain):
    """racer train --brain td3 is racer train --config td3: its run directory's config.toml
    holds the preset's settings (300 episodes, validation on 40 tracks), not the bare
    defaults (200 and 20)."""
    out = tmp_path / "run"
    assert main(["train", "--brain", brain, "--episodes", "1", "--out", str(out),
                 "--quiet"]) == 0
    saved = load_config(out / "config.toml")
    preset = load_config(brain)
    assert saved.run.brain == brain and saved.run.episodes == 1
    assert saved.run.validation_tracks == preset.run.validation_tracks == 40
    assert saved.td3 == (preset.td3.as_ddpg() if brain == "ddpg" else preset.td3)
