"""racer sweep: the spec checked before anything starts, and a real sweep on a local Ray
cluster of two workers (trials of seconds), its trials equal to direct racer train runs,
a failing trial retried and named while the others finish, and --resume redoing nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from racer.cli import main
from racer.config import config_to_toml, load_config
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
])
def test_a_bad_spec_is_one_line_before_anything_starts(tmp_path, capsys, text, needle):
    path = spec(tmp_path, text.replace('"B"', json.dumps(str(BASE))))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert needle in error and error.count("\n") == 1 and str(path) in error or "nowhere" in error
    assert not out.exists()


def rows_without_wall_time(path: Path) -> list[list]:
    history = History.read_csv(path / "history.csv")
    keep = [c for c in history.columns if c != "wall_s"]
    return [[r[c] for c in keep] for r in history.rows]


def test_a_sweep_on_ray_matches_direct_runs_retries_a_failure_and_resumes(tmp_path, capsys):
    bad_track = tmp_path / "broken.json"
    bad_track.write_text("{}")
    path = spec(tmp_path, f"""
[sweep]
base = {json.dumps(str(BASE))}
seeds = [3, 4]
eval_tracks = 2
retries = 1
milestones = [1]
[grid]
"run.track" = ["", {json.dumps(str(bad_track))}]
"run.generations" = [2]
"run.validate_every" = [1]
"run.validation_tracks" = [2]
"evolution.population" = [6]
"evolution.tracks_per_generation" = [2]
""")
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet",
                 "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["trials"] == 4 and summary["finished"] == 2 and summary["failed"] == 2
    assert "trial setting1-seed3 failed" in captured.err and "broken.json" in captured.err
    assert json.loads((out / "trials" / "setting1-seed3.failed").read_text()) == 2  # retried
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

    # --resume redoes no finished trial.
    stamp = (trial / "history.csv").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--quiet", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["finished"] == 2 and (trial / "history.csv").stat().st_mtime_ns == stamp


def test_a_sweep_directory_is_not_overwritten(tmp_path, capsys):
    path = spec(tmp_path, f'[sweep]\nbase = {json.dumps(str(BASE))}\nseeds = [0]\n')
    out = tmp_path / "full"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "holds files already" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "no sweep to resume" in capsys.readouterr().err
