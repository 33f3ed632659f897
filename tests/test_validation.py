"""Validation while training: the current model scored on fixed held-out tracks every few
generations or episodes, the best kept as best.*, used by eval and play unless --final,
and kept exactly across a resume."""

from __future__ import annotations

import json

import numpy as np

from racer.cli import main
from racer.training import TRAIN_SEED_BASE
from racer.training.evaluate import VALIDATION_SEED_BASE
from racer.training.history import History


def small(tmp_path, every=2, tracks=3):
    config = tmp_path / "small.toml"
    config.write_text(f"[run]\nvalidate_every = {every}\nvalidation_tracks = {tracks}\n"
                      "[evolution]\npopulation = 10\ntracks_per_generation = 2\n")
    return str(config)


def test_validation_tracks_are_neither_trained_on_nor_racer_eval_s():
    assert 30 < VALIDATION_SEED_BASE and VALIDATION_SEED_BASE + 1000 <= TRAIN_SEED_BASE


def test_every_few_generations_the_model_is_validated_and_the_best_kept(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--config", small(tmp_path), "--generations", "6", "--seed", "2",
                 "--out", str(out), "--quiet"]) == 0
    rows = History.read_csv(out / "history.csv").rows
    scored = [r["index"] for r in rows if r["val_mean"] is not None]
    assert scored == [1, 3, 5]
    assert all(r["val_mean"] is None for r in rows if r["index"] not in scored)
    assert (out / "best.npz").is_file() and (out / "model.npz").is_file()
    capsys.readouterr()

    # eval scores the best by default and says so; --final the latest
    assert main(["eval", str(out), "--tracks", "3", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == str(out / "best.npz")
    assert main(["eval", str(out), "--tracks", "3", "--final", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == str(out / "model.npz")

    # best.npz is the model of the row with the best validation score: it scores that again
    best = max((r for r in rows if r["val_mean"] is not None), key=lambda r: r["val_mean"])
    assert main(["eval", str(out), "--tracks", "3", "--seed", str(VALIDATION_SEED_BASE),
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mean"] == best["val_mean"]


def test_a_resumed_run_keeps_its_validation_history_and_best_exactly(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    config = small(tmp_path)
    main(["train", "--config", config, "--generations", "6", "--seed", "5", "--out",
          str(whole), "--quiet"])
    main(["train", "--config", config, "--generations", "3", "--seed", "5", "--out",
          str(part), "--quiet"])
    main(["train", "--resume", str(part), "--generations", "6", "--quiet"])
    a, b = (History.read_csv(d / "history.csv") for d in (whole, part))
    assert a.rows and [r["val_mean"] for r in a.rows] == [r["val_mean"] for r in b.rows]
    with np.load(whole / "best.npz") as x, np.load(part / "best.npz") as y:
        assert np.array_equal(x["genomes"], y["genomes"])


def test_a_run_without_validation_has_no_val_mean_and_no_best(tmp_path):
    out = tmp_path / "run"
    assert main(["train", "--config", small(tmp_path, every=0), "--generations", "2",
                 "--out", str(out), "--quiet"]) == 0
    assert "val_mean" not in History.read_csv(out / "history.csv").columns
    assert not (out / "best.npz").exists()
    # and it resumes as it was, without validating
    assert main(["train", "--resume", str(out), "--generations", "3", "--quiet"]) == 0
    assert "val_mean" not in History.read_csv(out / "history.csv").columns


def test_td3_validates_a_frozen_copy_of_its_actor(tmp_path, capsys):
    out = tmp_path / "td3"
    config = tmp_path / "td3.toml"
    config.write_text("[run]\nbrain = 'td3'\nvalidate_every = 1\nvalidation_tracks = 2\n"
                      "max_ticks = 60\n[td3]\nwarmup = 50\nlearning_starts = 50\n"
                      "batch_size = 32\n")
    assert main(["train", "--config", str(config), "--episodes", "2", "--out", str(out),
                 "--quiet"]) == 0
    rows = History.read_csv(out / "history.csv").rows
    assert all(r["val_mean"] is not None for r in rows) and (out / "best.pt").is_file()
