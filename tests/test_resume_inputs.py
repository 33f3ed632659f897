"""racer train --resume of a damaged run directory, and the inputs a run is resumed from: one
line naming the file or key and what is allowed, exit status 2, and every file of the
directory byte-identical afterwards; a resumed run keeps its own copy of its track."""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from racer.cli import main
from racer.track import generate_track
from racer.training.history import History

TINY = """[run]
brain = "td3"
seed = 3
episodes = 2
max_ticks = 40
{track}
[td3]
warmup = 20
learning_starts = 8
batch_size = 8
memory = 500
min_episode_updates = 4
actor_hidden = [4]
critic_hidden = [4]
"""


def train(*argv) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return main(["train", "--quiet", *map(str, argv)])


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    """A finished two-episode TD3 run."""
    folder = tmp_path_factory.mktemp("made")
    config = folder / "tiny.toml"
    config.write_text(TINY.format(track=""))
    assert train("--config", config, "--out", folder / "run") == 0
    return folder / "run"


def files(path: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(path.iterdir())}


def refused_resume(capsys, run: Path, *needles: str) -> None:
    before = files(run)
    code = train("--resume", run, "--episodes", 4)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert str(needle) in lines[0], (needle, lines[0])
    assert files(run) == before  # byte for byte, no lock left


def copy(made: Path, tmp_path: Path, extra_row: bool = True) -> Path:
    """A copy of the run; extra_row: history.csv one row past state.npz (a kill between the
    two writes), which a resume that went ahead would drop."""
    run = tmp_path / "run"
    shutil.copytree(made, run)
    if extra_row:
        lines = (run / "history.csv").read_text().splitlines()
        last = lines[-1].split(",")
        last[0] = str(int(last[0]) + 1)
        (run / "history.csv").write_text("\n".join([*lines, ",".join(last)]) + "\n")
    return run


def test_a_truncated_state_is_refused(made, tmp_path, capsys):
    run = copy(made, tmp_path)
    raw = (run / "state.npz").read_bytes()
    (run / "state.npz").write_bytes(raw[: len(raw) // 2])
    refused_resume(capsys, run, run / "state.npz", "not a saved state")


@pytest.mark.parametrize("old, new", [("transitions", "transfers"), ("mean", "avg")])
def test_an_edited_history_header_is_refused(made, tmp_path, capsys, old, new):
    run = copy(made, tmp_path)
    text = (run / "history.csv").read_text()
    (run / "history.csv").write_text(text.replace(old, new, 1))
    refused_resume(capsys, run, run / "history.csv", "header")


def test_a_run_of_the_torch_learner_is_refused_and_its_model_still_drives(made, tmp_path,
                                                                          capsys):
    """racer before the numpy learner: a state.npz of only the index (older still), or a
    checkpoint with torch's optimizers; its model.pt (version 2) still evaluates."""
    run = copy(made, tmp_path)
    np.savez(run / "state.npz", index=np.array(2))
    refused_resume(capsys, run, run, "older racer", "start the run afresh")
    payload = torch.load(run / "model.pt", weights_only=True)
    payload["version"] = 2
    payload["actor_opt"] = payload.pop("actor_adam")
    torch.save(payload, run / "old.pt")
    assert main(["eval", str(run / "old.pt"), "--tracks", "1"]) == 0


@pytest.mark.parametrize("brain", ["ddpg", "ea"])
def test_a_config_whose_brain_was_changed_is_refused(made, tmp_path, capsys, brain):
    run = copy(made, tmp_path)
    text = (run / "config.toml").read_text()
    (run / "config.toml").write_text(text.replace('brain = "td3"', f'brain = "{brain}"', 1))
    refused_resume(capsys, run, run / "config.toml", "run.brain", "td3")


def test_a_bad_model_payload_is_refused_naming_the_file(made, tmp_path, capsys):
    for name, change, needle in (
            ("hidden.pt", lambda p: p.update(actor_hidden=[10**9]), "actor_hidden"),
            ("inf.pt", lambda p: p["actor"]["0.weight"].fill_(float("inf")), "infinity")):
        payload = torch.load(made / "model.pt", weights_only=True)
        change(payload)
        path = tmp_path / name
        torch.save(payload, path)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = main(["eval", str(path), "--tracks", "1"])
        lines = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and not caught, lines
        assert str(path) in lines[0] and needle in lines[0] and "allowed" in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hidden.pt", "inf.pt"]


def test_a_resumed_run_keeps_its_own_copy_of_the_track(tmp_path, capsys, monkeypatch):
    track = tmp_path / "mine.json"
    track.write_text(json.dumps(generate_track(5).to_json_dict()))
    config = tmp_path / "tiny.toml"
    config.write_text(TINY.format(track=f'track = "{track.name}"').replace("episodes = 2",
                                                                          "episodes = 1"))
    monkeypatch.chdir(tmp_path)
    assert train("--config", config.name, "--out", "run") == 0
    run = tmp_path / "run"
    assert (run / "track.json").is_file()
    other = tmp_path / "elsewhere"
    other.mkdir()
    monkeypatch.chdir(other)
    track.write_text(json.dumps(generate_track(9).to_json_dict()))  # the original, edited
    reference = tmp_path / "reference"
    shutil.copytree(run, reference)
    assert train("--resume", run, "--episodes", 2) == 0
    os.unlink(track)  # gone altogether: the copy still serves
    assert train("--resume", reference, "--episodes", 2) == 0
    first, second = (History.read_csv(r / "history.csv") for r in (run, reference))
    keep = [c for c in first.columns if c != "wall_s"]
    assert [[r[c] for c in keep] for r in first.rows] == [[r[c] for c in keep]
                                                          for r in second.rows]
    assert len(first) == 2
    # A sweep's trial of that config resumes its run too (its config names the copy).
    from racer.config import load_config
    from racer.training.train import settled
    from racer.training.tune import _resumed

    monkeypatch.chdir(tmp_path)
    resumed = _resumed(run, settled(load_config(config.name), config.name))
    assert resumed is not None
    resumed.run_dir.close()
