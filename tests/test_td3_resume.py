"""TD3 resumes exactly and consistently: a run stopped after any episode, killed at a random
moment, or killed between the writes of its checkpoint, resumed with racer train --resume,
writes the uninterrupted run's history (with save_memory); without the memory its counters
still match its weights."""

from __future__ import annotations

import errno
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from racer.agents import registry
from racer.agents import td3 as td3_module
from racer.agents.td3 import TD3Brain, load_payload
from racer.cli import main
from racer.config import load_config
from racer.errors import RacerError
from racer.training import Session, train
from racer.training import rundir as rundir_module
from racer.training.evaluate import Validation
from racer.training.history import History

EPISODES = 6
TINY = """[run]
brain = "td3"
seed = 3
episodes = 6
max_ticks = 60
validate_every = 2
validation_tracks = 1

[td3]
warmup = 40
learning_starts = 16
batch_size = 8
memory = 2000
min_episode_updates = 20
actor_hidden = [8]
critic_hidden = [8]
save_memory = {memory}
{more}
"""
VARIANTS = {
    "uniform": {},
    "prioritized": {"cars": 2, "prioritized": "true", "noise": '"gaussian"',
                    "updates_per": '"tick"', "updates": 1.5},
}


def toml(tmp_path: Path, variant: str = "uniform", memory: bool = True) -> Path:
    more = "\n".join(f"{key} = {value}" for key, value in VARIANTS[variant].items())
    path = tmp_path / f"{variant}-{memory}.toml"
    path.write_text(TINY.format(memory=str(memory).lower(), more=more))
    return path


def start(config: Path, out: Path) -> train.Run:
    return train.start(train.settled(load_config(config), str(config)), out)


def rows(out: Path) -> list[list]:
    """history.csv's rows, every column but wall_s."""
    history = History.read_csv(out / "history.csv")
    keep = [c for c in history.columns if c != "wall_s"]
    return [[r[c] for c in keep] for r in history.rows]


def finish(out: Path) -> list[list]:
    """Resume the run in out to its total; its rows."""
    train.go(train.resume(out))
    return rows(out)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The rows of each variant's run from start to end, computed once."""
    made: dict[str, list[list]] = {}

    def of(variant: str) -> list[list]:
        if variant not in made:
            base = tmp_path_factory.mktemp(variant)
            train.go(start(toml(base, variant), base / "run"))
            made[variant] = rows(base / "run")
            assert len(made[variant]) == EPISODES
        return made[variant]

    return of


@pytest.mark.parametrize("variant,stop_after", [("uniform", 1), ("uniform", 3),
                                                ("uniform", 5), ("prioritized", 2)])
def test_a_run_stopped_after_k_episodes_resumes_to_the_same_history(
        tmp_path, uninterrupted, variant, stop_after):
    out = tmp_path / "run"
    run = start(toml(tmp_path, variant), out)
    train.go(run, should_stop=lambda: len(run.session.history) >= stop_after)
    assert len(rows(out)) == stop_after
    assert finish(out) == uninterrupted(variant)


def test_a_run_killed_at_a_random_moment_resumes_to_the_same_history(tmp_path, uninterrupted):
    out, config = tmp_path / "run", toml(tmp_path)
    chooser = random.Random()
    after_rows, delay = chooser.randint(0, EPISODES - 1), chooser.uniform(0.0, 0.2)
    process = subprocess.Popen([sys.executable, "-m", "racer.cli", "train", "--config",
                                str(config), "--out", str(out), "--quiet"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        history, deadline = out / "history.csv", time.time() + 60
        while time.time() < deadline and process.poll() is None and not (
                (out / "state.npz").exists()
                and len(history.read_text().splitlines()) > after_rows):
            time.sleep(0.002)
        time.sleep(delay)
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait(timeout=60)
    moment = f"killed {delay:.3f} s after row {after_rows}"
    done = len(rows(out))
    with np.load(out / "state.npz") as state:
        assert int(state["index"]) in (done, done - 1), moment  # a row goes before its state
    assert main(["train", "--resume", str(out), "--quiet"]) == 0, moment
    assert rows(out) == uninterrupted("uniform"), moment


class Killed(BaseException):
    """A kill, as no handler in racer catches it."""


def fail_call(monkeypatch, owner, name: str, call: int) -> None:
    """Make owner.name raise Killed on its call-th call (from 1)."""
    real, calls = getattr(owner, name), []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == call:
            raise Killed(name)
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, failing)


# episode 2's writes: model.pt is its model's third, state.npz its state's fourth (one
# goes at the start)
WRITES = {"state": (rundir_module, "save_state", 4), "model": (TD3Brain, "save", 3)}


@pytest.mark.parametrize("write", sorted(WRITES))
def test_a_kill_inside_the_checkpoints_writes_resumes_exactly(tmp_path, uninterrupted,
                                                              monkeypatch, write):
    """Killed in episode 2's save: its model.pt written and state.npz not (or neither)."""
    out = tmp_path / "run"
    fail_call(monkeypatch, *WRITES[write])
    with pytest.raises(Killed):
        train.go(start(toml(tmp_path), out))
    monkeypatch.undo()
    assert len(rows(out)) == 3  # episode 2's row went first; resume runs it again
    assert finish(out) == uninterrupted("uniform")


def test_without_the_memory_a_killed_run_resumes_with_counters_that_match_its_weights(
        tmp_path, monkeypatch):
    """Killed between episode 2's model.pt and its state.npz: the resumed run starts at
    episode 2 with the learner of the end of episode 1, not with episode 2's weights."""
    out = tmp_path / "run"
    fail_call(monkeypatch, *WRITES["state"])
    with pytest.raises(Killed):
        train.go(start(toml(tmp_path, memory=False), out))
    monkeypatch.undo()
    assert load_payload(out / "model.pt")["episode"] == 3  # ahead of the state: 2
    finish(out)
    history = History.read_csv(out / "history.csv")
    assert [r["index"] for r in history.rows] == list(range(EPISODES))
    # every car-step of every episode stored one transition, each episode once
    assert [r["transitions"] for r in history.rows] == \
        np.cumsum([r["car_steps"] for r in history.rows]).tolist()
    updates = [r["updates"] for r in history.rows]
    assert updates == sorted(updates)
    model = load_payload(out / "model.pt")
    assert (model["episode"], model["transitions"], model["critic_updates"]) == \
        (EPISODES, history.rows[-1]["transitions"], updates[-1])
    assert not (out / "memory.npz").exists()


def test_an_older_racers_state_is_refused_unless_nothing_was_learned(tmp_path):
    """Before the checkpoint, state.npz held only the index and the torch learner lay in
    model.pt: this learner cannot continue it. Stopped before its first episode, nothing was
    learned and the run starts."""
    out = tmp_path / "run"
    run = start(toml(tmp_path, memory=False), out)
    train.go(run, should_stop=lambda: len(run.session.history) >= 2)
    np.savez(out / "state.npz", index=np.array(2))
    with pytest.raises(RacerError, match="older racer.*start the run afresh"):
        train.resume(out)
    (out / "model.pt").unlink()
    (out / "history.csv").write_text((out / "history.csv").read_text().splitlines()[0] + "\n")
    np.savez(out / "state.npz", index=np.array(0))
    train.go(train.resume(out, episodes=1))
    assert len(rows(out)) == 1 and load_payload(out / "model.pt")["episode"] == 1


def test_validation_draws_nothing_from_the_training_random_states(tmp_path):
    """The same run with and without validation trains the same: every column but the
    validation's (and wall_s) agrees."""
    config = train.settled(load_config(toml(tmp_path)), "test")

    def training_rows(validation) -> list[list]:
        brain = registry.build(config)
        session = Session(brain, config.run.seed, max_ticks=config.run.max_ticks,
                          validation=validation)
        picked = ("index", "max", "mean", "alive", "car_steps", "transitions", "updates")
        return [[r[c] for c in picked] for r in session.run(4)]

    assert training_rows(Validation(1, 1)) == training_rows(None)


def test_a_disk_that_fills_inside_a_model_save_is_one_line_and_the_run_resumes_exactly(
        tmp_path, uninterrupted, monkeypatch, capsys):
    """The disk fills half-way through episode 2's model.pt: one line naming it, the model
    and state of episode 1 left whole, no temp file, no lock; the resumed run is the
    uninterrupted one. (torch's own file writer would fail inside its zip container with a
    RuntimeError: model.pt is written by a plain write of torch.save's bytes.)"""
    out, real, calls = tmp_path / "run", td3_module._write, []

    def fills_up(path: str, data) -> None:
        calls.append(path)
        if len(calls) == 3:
            with open(path, "wb") as f:
                f.write(bytes(data)[: len(data) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(path, data)

    monkeypatch.setattr(td3_module, "_write", fills_up)
    capsys.readouterr()
    assert main(["train", "--config", str(toml(tmp_path)), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert f"{out / 'model.pt'}: {os.strerror(errno.ENOSPC)}" in err
    assert "racer train --resume" in err
    assert sorted(p.name for p in out.iterdir()) == ["best.pt", "config.toml", "history.csv",
                                                     "history.png", "model.pt", "state.npz"]
    assert load_payload(out / "model.pt")["episode"] == 2
    with np.load(out / "state.npz") as state:
        assert int(state["index"]) == 2
    monkeypatch.undo()
    assert main(["train", "--resume", str(out), "--quiet"]) == 0
    assert rows(out) == uninterrupted("uniform")
