"""The brain registry: one table that the CLI, the window, eval and the run directory ask;
adding a brain is one module and one entry."""

from __future__ import annotations

import json

import numpy as np
import pytest

from racer.agents import registry
from racer.agents.base import Brain
from racer.cli import build_parser, main
from racer.training.history import History


class ToyBrain(Brain):
    """Drives straight on at half throttle and "learns" by counting its episodes."""

    model_file = "toy.npz"

    def __init__(self, params=None, episode: int = 0) -> None:
        self.params = params or self.params
        self.episode = episode

    def act(self, obs):
        return np.tile([0.0, 0.5], (len(obs), 1))

    def finish(self, world):
        self.episode += 1
        return {}

    def state(self):
        return {"index": np.array(self.episode)}

    def load_state(self, state, model):
        self.episode = int(state["index"])

    def save(self, path):
        np.savez(path, episode=self.episode)


TOY = registry.BrainKind(
    "toy", "Toy", "drives straight on", lambda config, seed, inputs: ToyBrain(config.car),
    trains=True, unit="episode", model_file="toy.npz",
    load_model=lambda path, n_cars: ToyBrain())


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setattr(registry, "BRAINS", list(registry.BRAINS))
    registry.register(TOY)
    yield TOY


def test_a_brain_added_to_the_registry_trains_resumes_and_evaluates_from_the_cli(
        toy, tmp_path, capsys):
    out = tmp_path / "toy"
    assert main(["train", "--brain", "toy", "--episodes", "2", "--out", str(out),
                 "--quiet"]) == 0
    assert "2 episodes" in capsys.readouterr().out
    assert {"config.toml", "history.csv", "history.png", "toy.npz", "state.npz"} <= {
        p.name for p in out.iterdir()}
    assert 'brain = "toy"' in (out / "config.toml").read_text()
    assert main(["train", "--resume", str(out), "--episodes", "3", "--quiet"]) == 0
    assert [r["index"] for r in History.read_csv(out / "history.csv").rows] == [0, 1, 2]
    capsys.readouterr()
    assert main(["eval", str(out), "--tracks", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tracks"] == 2


def test_the_cli_offers_the_registry_s_brains(toy):
    parser = build_parser()
    for command, expected in (("train", registry.names(trains=True)),
                              ("play", registry.names())):
        action = next(a for a in parser._subparsers._group_actions[0].choices[command]._actions
                      if a.dest == "brain")
        assert action.choices == expected and "toy" in expected
        assert "--agent" in action.option_strings  # the old name still works


def test_an_unknown_brain_is_one_line_naming_the_allowed_ones(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--brain", "dqn"])
    assert exit_.value.code == 2
    assert "invalid choice: 'dqn' (choose from 'ea', 'td3', 'ddpg')" in capsys.readouterr().err


def test_cars_of_a_brain_without_such_a_setting_is_an_error(toy, tmp_path, capsys):
    assert main(["train", "--brain", "toy", "--cars", "3", "--out", str(tmp_path / "t")]) == 2
    assert "--cars: the brain toy has no setting for its cars" in capsys.readouterr().err


def test_every_kind_s_model_file_loads_back_as_a_driver(tmp_path):
    for kind in registry.BRAINS:
        if kind.model_file is None:
            continue
        from racer.config import Config

        brain = kind.build(Config(), 0, registry.Inputs())
        if not brain.can_save:  # the EA has a model once a generation has finished
            from racer.training import Session

            Session(brain, 0, max_ticks=20).run(1)
        brain.save(tmp_path / kind.model_file)
        driver = registry.load_brain(tmp_path)
        assert driver.act(np.zeros((1, 6), dtype=np.float32)).shape == (1, 2)
        (tmp_path / kind.model_file).unlink()
