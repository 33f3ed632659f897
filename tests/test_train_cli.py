"""`racer train`, `racer eval` and `racer plot` as a user runs them."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from racer.cli import main
from racer.training.history import History


def racer(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "racer.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


def same_scores(a: History, b: History) -> bool:
    keep = [c for c in a.columns if c != "wall_s"]
    return [[r[c] for c in keep] for r in a.rows] == [[r[c] for c in keep] for r in b.rows]


def test_train_writes_a_run_directory(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--generations", "3", "--seed", "1", "--out", str(out),
                 "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "config.toml", "history.csv", "history.png", "model.npz", "state.npz"]
    history = History.read_csv(out / "history.csv")
    assert len(history) == 3 and history.columns[:3] == ("index", "max", "mean")
    assert "3 generations" in capsys.readouterr().out
    assert (out / "history.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_eval_of_a_run_directory_prints_the_figures(tmp_path, capsys):
    out = tmp_path / "run"
    main(["train", "--generations", "2", "--out", str(out), "--quiet"])
    capsys.readouterr()
    assert main(["eval", str(out), "--tracks", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"mean", "median", "min", "max", "lap_share", "crash_share", "tracks"} <= set(result)
    assert result["tracks"] == 3 and 0 <= result["crash_share"] <= 1


def test_eval_of_the_pursuit_driver_laps_every_track(capsys):
    assert main(["eval", "--brain", "pursuit", "--tracks", "4", "--seed", "10", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["lap_share"] == 1.0 and result["crash_share"] == 0.0 and result["min"] >= 40


def test_resume_continues_the_history_an_unbroken_run_would_have(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    main(["train", "--generations", "6", "--seed", "3", "--out", str(whole), "--quiet"])
    main(["train", "--generations", "3", "--seed", "3", "--out", str(part), "--quiet"])
    main(["train", "--resume", str(part), "--generations", "6", "--quiet"])
    assert same_scores(History.read_csv(part / "history.csv"),
                       History.read_csv(whole / "history.csv"))


def test_a_row_past_the_saved_state_is_run_again_on_resume(tmp_path):
    # A run killed after writing its history row but before saving its state.
    whole, part = tmp_path / "whole", tmp_path / "part"
    main(["train", "--generations", "4", "--seed", "5", "--out", str(whole), "--quiet"])
    main(["train", "--generations", "2", "--seed", "5", "--out", str(part), "--quiet"])
    state = (part / "state.npz").read_bytes()
    main(["train", "--resume", str(part), "--generations", "3", "--quiet"])
    (part / "state.npz").write_bytes(state)  # the state of generation 2, a row of 3 on disk
    main(["train", "--resume", str(part), "--generations", "4", "--quiet"])
    assert same_scores(History.read_csv(part / "history.csv"),
                       History.read_csv(whole / "history.csv"))


def test_ctrl_c_stops_after_the_current_generation_with_everything_saved(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "racer.cli", "train", "--generations", "100000", "--out",
         str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        history = out / "history.csv"
        if history.exists() and len(history.read_text().splitlines()) >= 3:
            break
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert "stopping after this generation" in stderr
    rows = len(History.read_csv(out / "history.csv"))
    with np.load(out / "state.npz") as state:
        assert int(state["index"]) == rows
    assert f"{rows} generations" in stdout
    assert main(["train", "--resume", str(out), "--generations", str(rows + 1), "--quiet"]) == 0


@pytest.mark.parametrize("config,needle", [
    ("[evolution]\npopulaton = 40\n", "unknown key evolution.populaton"),
    ("[evolution]\nmutation_rate = -1\n", "evolution.mutation_rate"),
    ("[car]\nfriction = 1.5\n", "friction"),
    ("[run]\nseed = 'one'\n", "run.seed"),
    ("[evolution\n", "not valid TOML"),
])
def test_a_bad_config_is_one_line_naming_the_file_and_key(tmp_path, config, needle):
    path = tmp_path / "bad.toml"
    path.write_text(config)
    done = racer("train", "--config", str(path), "--out", str(tmp_path / "run"))
    assert done.returncode == 2 and needle in done.stderr and "bad.toml" in done.stderr
    assert done.stderr.count("\n") == 1 and not (tmp_path / "run").exists()


def test_an_existing_run_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "run"
    main(["train", "--generations", "1", "--out", str(out), "--quiet"])
    before = (out / "history.csv").read_bytes()
    done = racer("train", "--generations", "1", "--out", str(out))
    assert done.returncode == 2 and "--force" in done.stderr
    assert (out / "history.csv").read_bytes() == before


@pytest.mark.parametrize("args,needle", [
    (["eval", "NOWHERE"], "NOWHERE: no such file or run directory"),
    (["train", "--resume", "NOWHERE"], "NOWHERE: no such run directory"),
    (["plot", "NOWHERE"], "NOWHERE: no such run directory"),
    (["eval"], "MODEL or --brain pursuit"),
])
def test_missing_runs_and_models_are_one_line_errors(args, needle):
    done = racer(*args)
    assert done.returncode == 2 and needle in done.stderr and done.stderr.count("\n") == 1


def test_a_directory_that_is_not_a_run_cannot_resume(tmp_path):
    (tmp_path / "history.csv").write_text("index,max,mean\n")
    done = racer("train", "--resume", str(tmp_path))
    assert done.returncode == 2 and "not a run directory" in done.stderr


def test_a_truncated_model_is_a_one_line_error(tmp_path):
    out = tmp_path / "run"
    main(["train", "--generations", "1", "--out", str(out), "--quiet"])
    model = out / "model.npz"
    model.write_bytes(model.read_bytes()[:100])
    done = racer("eval", str(out))
    assert done.returncode == 2 and "model.npz" in done.stderr and "Traceback" not in done.stderr


def test_plot_redraws_the_history(tmp_path, capsys):
    out = tmp_path / "run"
    main(["train", "--generations", "2", "--out", str(out), "--quiet"])
    os.remove(out / "history.png")
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    assert (out / "history.png").exists() and "history.png" in capsys.readouterr().out


def test_train_and_eval_on_a_track_file(tmp_path, capsys):
    from racer.track import generate_track

    track = tmp_path / "mine.json"
    generate_track(21).save(track)
    out = tmp_path / "run"
    assert main(["train", "--generations", "2", "--track", str(track), "--out", str(out),
                 "--quiet"]) == 0
    assert all(r["track_seed"] == -1 for r in History.read_csv(out / "history.csv").rows)
    capsys.readouterr()
    assert main(["eval", str(out), "--track", str(track), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tracks"] == 1


@pytest.mark.parametrize("agent", ["td3", "ddpg"])
def test_td3_and_ddpg_train_resume_and_evaluate(tmp_path, agent, capsys):
    out = tmp_path / agent
    assert main(["train", "--brain", agent, "--episodes", "2", "--seed", "1", "--out",
                 str(out), "--quiet"]) == 0
    history = History.read_csv(out / "history.csv")
    assert history.columns[-3:] == ("transitions", "updates", "val_mean") and len(history) == 2
    assert main(["train", "--resume", str(out), "--episodes", "3", "--quiet"]) == 0
    rows = History.read_csv(out / "history.csv").rows
    assert [r["index"] for r in rows] == [0, 1, 2]
    assert rows[2]["transitions"] > rows[1]["transitions"]
    capsys.readouterr()
    assert main(["eval", str(out), "--tracks", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tracks"] == 2


def test_bench_per_and_td3_print_their_figures(capsys):
    assert main(["bench", "td3", "--seconds", "0.4", "--json"]) == 0
    td3 = json.loads(capsys.readouterr().out)
    assert td3["updates_per_s"] > 0 and td3["batch"] == 512
    assert main(["bench", "per", "--json"]) == 0
    per = json.loads(capsys.readouterr().out)
    assert per["ms_at_10k"] > 0 and per["ms_at_1m"] > 0
