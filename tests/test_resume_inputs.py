"""racer train --resume of a damaged run directory, and the inputs a run is resumed from: one
line naming the file or key and what is allowed, exit status 2, and every file of the
directory byte-identical afterwards; a resumed run keeps its own copy of its track."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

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


# ----------------------------------------------- a state.npz damaged array by array

DAMAGES = ("shape", "dtype", "sign", "nan", "huge")
"""What a damage does to one saved array (or one entry of TD3's learner checkpoint): another
shape, another type, a negative value where none can be, NaN, a value past the type's."""
NON_NEGATIVE = {"index", "memory_position", "memory_size", "memory_capacity",
                "memory_sample_calls", "memory_priorities", "memory_max_priority",
                "memory_dones", "v"}
"""Arrays (and learner entries, by their last name) that can never be negative."""
EA_RUN = "[evolution]\npopulation = 4\ntracks_per_generation = 1\n\n" \
         "[run]\nbrain = \"ea\"\ngenerations = 2\nmax_ticks = 60\nvalidate_every = 0\n"
TD3_RUN = TINY.format(track="") + "cars = 2\nprioritized = true\nsave_memory = true\n"
DAMAGE = settings(max_examples=int(os.environ.get("RACER_FUZZ_EXAMPLES", "30")),
                  deadline=None, database=None,
                  suppress_health_check=[HealthCheck.function_scoped_fixture,
                                         HealthCheck.too_slow])


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """A finished EA run and a finished TD3 run of two cars with its prioritized memory."""
    folder = tmp_path_factory.mktemp("runs")
    made = {}
    for brain, text in (("ea", EA_RUN), ("td3", TD3_RUN)):
        (folder / f"{brain}.toml").write_text(text)
        assert train("--config", folder / f"{brain}.toml", "--out", folder / brain) == 0
        made[brain] = folder / brain
    return made


def damaged(value, how: str, name: str, where: int):
    """value (a numpy array, a torch tensor or a Python number or text from a checkpoint)
    damaged as ``how`` says at element ``where`` (modulo its size), or None when that
    damage leaves nothing wrong with it (a negative weight, say)."""
    if isinstance(value, torch.Tensor):
        damage = damaged(value.numpy(), how, name, where)
        if isinstance(damage, np.ndarray) and damage.dtype.kind == "U":  # no str tensors
            damage = value.numpy().astype(np.int64 if value.is_floating_point()
                                          else np.float64)
        return None if damage is None else torch.from_numpy(np.ascontiguousarray(damage))
    if not isinstance(value, np.ndarray):  # a checkpoint's count, number or text
        if how == "shape":
            return [value, value]
        if how == "dtype":
            return str(value) if isinstance(value, int | float) else 3
        if how == "sign":
            return -abs(value) - 1 if name in NON_NEGATIVE or isinstance(value, int | float) \
                else None
        if how == "nan":
            return math.nan
        return 2**62 if isinstance(value, int) else math.inf if isinstance(value, float) \
            else "9" * 5000
    array, kind = np.array(value), value.dtype.kind
    if how == "shape":
        return array[None] if array.ndim == 0 or where % 2 else array[:-1]
    if how == "dtype":
        others = [t for t in ("float64", "int64", "bool", "complex128", "U8")
                  if np.dtype(t).kind not in ({"i": "iu", "u": "iu"}.get(kind, kind))]
        if value.dtype == np.uint8:  # bytes: uint8 or nothing
            others = ["int64", "float64", "U8"]
        if kind == "U":
            return np.ones(array.shape, others[where % len(others)])
        return array.astype(others[where % len(others)])
    flat = array.reshape(-1)
    if how == "sign":
        if name not in NON_NEGATIVE or kind not in "iuf" or kind == "u":
            return None
        flat = flat.astype(np.int64 if kind == "i" else array.dtype)
        flat[where % max(flat.size, 1)] = -abs(flat[where % flat.size]) - 1
        return flat.reshape(array.shape)
    if how == "nan":
        if kind == "U":
            return np.full(array.shape, np.nan)
        flat = flat.astype(np.float64) if kind != "f" else flat
        flat[where % flat.size] = np.nan
        return flat.reshape(array.shape)
    if kind == "U":
        return np.array("x" * 100_000)
    flat = flat.astype(np.int64 if kind in "iub" else np.float64)
    flat[where % flat.size] = 2**62 if kind in "iub" else np.inf
    return flat.reshape(array.shape)


def refused_in_one_line(run: Path, arrays: dict, tmp: Path, *needles: str) -> None:
    """state.npz of run replaced by arrays, in a copy: a resume is exit 2, one line naming
    state.npz and needles, every file as it was."""
    copy = tmp / "run"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(run, copy)
    np.savez(copy / "state.npz", **arrays)
    before = files(copy)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = train("--resume", copy, "--generations" if "genomes" in arrays
                     else "--episodes", 4)
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in lines[0], lines
    assert f"{copy / 'state.npz'}: " in lines[0], lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert files(copy) == before  # byte for byte, no lock left


def state_of(run: Path) -> dict[str, np.ndarray]:
    with np.load(run / "state.npz") as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize("brain", ["ea", "td3"])
@DAMAGE
@given(data=st.data())
def test_a_state_with_any_array_damaged_is_refused_naming_it(runs, tmp_path, brain, data):
    state = state_of(runs[brain])
    key = data.draw(st.sampled_from(sorted(state)), "key")
    how = data.draw(st.sampled_from(DAMAGES), "how")
    value = damaged(state[key], how, key, data.draw(st.integers(0, 2**20), "where"))
    assume(value is not None)
    state[key] = value
    refused_in_one_line(runs[brain], state, tmp_path, key)


def checkpoint_entries(payload: dict, path: tuple = ()) -> list[tuple]:
    """The paths of every entry of TD3's learner checkpoint (nested tables walked)."""
    found = []
    for name, value in payload.items():
        if isinstance(value, dict):
            found += checkpoint_entries(value, path + (name,))
        else:
            found.append(path + (name,))
    return found


@DAMAGE
@given(data=st.data())
def test_a_td3_checkpoint_with_any_entry_damaged_is_refused_naming_it(runs, tmp_path, data):
    """The learner's checkpoint inside state.npz (torch.save's bytes): weights, optimizer
    moments, counters, random states, the noise's processes."""
    state = state_of(runs["td3"])
    payload = torch.load(io.BytesIO(state["learner"].tobytes()), weights_only=True)
    path = data.draw(st.sampled_from(checkpoint_entries(payload)), "entry")
    how = data.draw(st.sampled_from(DAMAGES), "how")
    table = payload
    for name in path[:-1]:
        table = table[name]
    value = damaged(table[path[-1]], how, path[-1], data.draw(st.integers(0, 2**20), "where"))
    assume(value is not None)
    table[path[-1]] = value
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    state["learner"] = np.frombuffer(buffer.getvalue(), dtype=np.uint8)
    refused_in_one_line(runs["td3"], state, tmp_path, f"learner.{'.'.join(path)}")
