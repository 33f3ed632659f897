"""racer sweep: the whole spec and the address checked before Ray starts, and a real sweep
on a local Ray cluster of two workers (trials of seconds), its trials equal to direct racer
train runs, a trial that fails as it runs (a full disk) retried and named while the others
finish, exit status 1, and --resume running only what is left (nothing: no Ray at all)."""

from __future__ import annotations

import errno
import json
import os
import socket
import sys
from pathlib import Path

import pytest

from racer.cli import main
from racer.config import config_to_toml, load_config
from racer.training import tune as tune_module
from racer.training.history import History

CONFIGS = Path(__file__).parent.parent / "configs"
BASE = CONFIGS / "ea.toml"


def spec(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text,needle", [
    ('[sweep]\nbase = "B"\nseeds = [0]\ncolour = 1\n', "unknown key sweep.colour"),
    ('[sweep]\nbase = "B"\nseeds = [0]\n[grid]\n"evolution.sugar" = [1]\n',
     "grid key 'evolution.sugar' is not a setting"),
    ('[sweep]\nbase = "B"\nseeds = [0]\n[grid]\n"run.generations" = []\n',
     "grid.run.generations = []; allowed: a non-empty list"),
    ('[sweep]\nbase = "B"\nseeds = [0]\n[grid]\n"evolution.population" = [1]\n',
     "evolution.population is out of range"),
    ('[sweep]\nbase = "B"\nseeds = [0]\n[grid]\n"run.generations" = ["many"]\n',
     "run.generations = 'many'; allowed: a whole number"),
    ('[sweep]\nbase = "B"\nseeds = []\n', "sweep.seeds = []"),
    ('[sweep]\nseeds = [0]\n', "sweep.base is missing"),
    ('[sweep]\nbase = "nowhere.toml"\nseeds = [0]\n', "nowhere.toml: no such file"),
    ('[sweep]\nbase = "B"\nseeds = [0]\n[tea]\n', "unknown table [tea]"),
    ('grid = 3\n[sweep]\nbase = "B"\nseeds = [0]\n', "grid = 3; allowed: a table"),
    ('sweep = "x"\n', "sweep = 'x'; allowed: a table"),
])
def test_a_bad_spec_is_one_line_before_anything_starts(tmp_path, capsys, text, needle):
    path = spec(tmp_path, text.replace('"B"', json.dumps(str(BASE))))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert needle in error and error.count("\n") == 1 and str(path) in error or "nowhere" in error
    assert not out.exists()


@pytest.fixture
def no_ray(monkeypatch):
    """Ray must not start: ray.init fails the test."""
    import ray

    def init(*args, **kwargs):
        pytest.fail("ray.init was called")

    monkeypatch.setattr(ray, "init", init)


def one_line(capsys) -> str:
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "Traceback" not in error, error
    return error


def test_every_trials_track_is_loaded_before_ray_starts(tmp_path, capsys, no_ray):
    broken = tmp_path / "broken.json"
    broken.write_text("{}")
    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0, 1]\n'
                          f'[grid]\n"run.track" = ["", {json.dumps(str(broken))}]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    error = one_line(capsys)
    assert str(path) in error and "run.track" in error and str(broken) in error
    assert not out.exists()


@pytest.fixture
def silent_port():
    """A port where something accepts connections (the kernel does, for a listening socket)
    and never answers."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)
        yield listener.getsockname()[1]


@pytest.mark.parametrize("address, needle", [
    ("nohost", "not a Ray address"), ("h:99999", "not a Ray address"),
    ("ray://:10001", "not a Ray address"), ("a b:1", "not a Ray address"),
    ("127.0.0.1:1", "no Ray cluster answers there"),
    ("ray://127.0.0.1:1", "no Ray cluster answers there"),
    ("127.0.0.1:SILENT", "no Ray cluster answers there (nothing within 0.2 s)"),
])
def test_an_address_that_is_malformed_or_silent_is_one_line_and_no_ray(
        tmp_path, capsys, monkeypatch, no_ray, silent_port, address, needle):
    """ray.init waits without end for a cluster that does not answer: the address is checked
    first, within PROBE_SECONDS to connect and as many to hear back."""
    monkeypatch.setattr(tune_module, "PROBE_SECONDS", 0.2)
    address = address.replace("SILENT", str(silent_port))
    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--address", address]) == 2
    error = one_line(capsys)
    assert f"--address {address}" in error.replace("'", "") and needle in error, error
    monkeypatch.setenv("RAY_ADDRESS", address)
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert f"RAY_ADDRESS {address}" in one_line(capsys).replace("'", "")
    assert not out.exists()


def test_an_out_on_a_full_disk_is_one_line(tmp_path, capsys, monkeypatch, no_ray):
    def full(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(tune_module, "atomic_write_text", full)
    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert f"{out / 'spec.toml'}: {os.strerror(errno.ENOSPC)}" in one_line(capsys)


def test_a_trial_whose_error_ray_cannot_read_back_is_named_as_failed(tmp_path, capsys):
    """A full disk leaves Ray's error file of a trial empty, and reading it back an EOFError:
    the report names the trial from its own record, or says that it has none."""
    from racer.training.sweep import load_spec

    class Unreadable:
        config = {"setting": 0, "seed": 1}

        @property
        def error(self):
            raise EOFError("Ran out of input")

    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0, 1]\n')
    out = tmp_path / "out"
    (out / "trials").mkdir(parents=True)
    (out / "trials" / "setting0-seed0.failed").write_text(
        json.dumps({"attempts": 2, "error": "x/state.npz: No space left on device"}))
    summary = tune_module.report(load_spec(path), out, [Unreadable()])
    assert summary["failed"] == 2 and summary["finished"] == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["racer: trial setting0-seed0 failed (2 attempts): x/state.npz: No space "
                     "left on device",
                     "racer: trial setting0-seed1 failed: Ray could not read its error back "
                     "(EOFError: Ran out of input; a full disk?)"]


def run_trial(params: dict, spec, out: str) -> dict:
    """racer's run_trial, on a disk that is full for setting 1's trials: every .npz write
    fails (the first: its state at the start), which only running the trial finds out. (Its
    name is the trainable's: Ray's, which a resume must give again.)"""
    import errno
    import os

    import numpy

    from racer.training import tune

    def savez(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    real = numpy.savez
    if params["setting"] == 1:
        numpy.savez = savez
    try:
        return tune.run_trial(params, spec, out)
    finally:
        numpy.savez = real


def rows_without_wall_time(path: Path) -> list[list]:
    history = History.read_csv(path / "history.csv")
    keep = [c for c in history.columns if c != "wall_s"]
    return [[r[c] for c in keep] for r in history.rows]


def test_a_sweep_on_ray_matches_direct_runs_retries_a_failure_and_resumes(tmp_path, capsys,
                                                                          monkeypatch):
    path = spec(tmp_path, f"""
[sweep]
base = {json.dumps(str(BASE))}
seeds = [3, 4]
eval_tracks = 2
retries = 1
milestones = [1]
[grid]
"evolution.population" = [6, 4]
"run.generations" = [2]
"run.validate_every" = [1]
"run.validation_tracks" = [2]
"evolution.tracks_per_generation" = [2]
""")
    out = tmp_path / "sweep"
    import ray.cloudpickle

    # the trials run in Ray's worker processes, which cannot import this test module
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        with monkeypatch.context() as patch:
            patch.setattr(tune_module, "run_trial", run_trial)
            assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet",
                         "--json"]) == 1  # trials failed; the others' report is written
    finally:
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["trials"] == 4 and summary["finished"] == 2 and summary["failed"] == 2
    failed = [line for line in captured.err.splitlines() if "trial setting1-seed3" in line]
    assert failed == [f"racer: trial setting1-seed3 failed (2 attempts): {out}/runs/"
                      f"setting1-seed3/state.npz: {os.strerror(errno.ENOSPC)}"]  # retried
    assert "racer: 2 of 4 trials failed" in captured.err and "Traceback" not in captured.err
    assert json.loads((out / "trials" / "setting1-seed3.failed").read_text())["attempts"] == 2
    (setting,) = summary["settings"]
    assert setting["n"] == 2 and setting["eval_min"] <= setting["eval_mean"] <= setting["eval_max"]
    assert len(setting["ci95"]) == 2
    for name in ("summary.csv", "summary.md", "curves.png"):
        assert (out / name).is_file()
    assert (out / "summary.csv").read_text().count("\n") == 3
    # Each row: the best model's eval beside the last's, the best validation and when.
    import csv

    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        assert float(row["best_by_1"]) <= float(row["best"])
        assert row["last_mean"] and row["last_crash_share"] and row["best_val"]
        assert row["best_at"] in ("0", "1")

    # A trial is exactly the run racer train makes with its settings and seed.
    trial = out / "runs" / "setting0-seed4"
    direct = tmp_path / "direct"
    settings = tmp_path / "settings.toml"
    config = load_config(BASE).with_overrides("evolution", population=6,
                                               tracks_per_generation=2)
    config = config.with_overrides("run", validate_every=1, validation_tracks=2)
    settings.write_text(config_to_toml(config))
    assert main(["train", "--config", str(settings), "--seed", "4", "--generations", "2",
                 "--out", str(direct), "--quiet"]) == 0
    assert sorted(p.name for p in trial.iterdir()) == sorted(p.name for p in direct.iterdir())
    assert rows_without_wall_time(trial) == rows_without_wall_time(direct)
    assert (trial / "config.toml").read_text() == (direct / "config.toml").read_text()

    # --resume, the disk no longer full, runs the failed trials again and redoes no finished
    # one; once every trial has finished, a resume reports without starting Ray at all.
    stamp = (trial / "history.csv").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--quiet", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert (again["finished"], again["failed"]) == (4, 0)
    assert (trial / "history.csv").stat().st_mtime_ns == stamp
    import ray

    monkeypatch.setattr(ray, "init", lambda *a, **k: pytest.fail("ray.init was called"))
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == again


def test_a_sweep_directory_is_not_overwritten(tmp_path, capsys):
    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0]\n')
    out = tmp_path / "full"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "holds files already" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "no sweep to resume" in capsys.readouterr().err
