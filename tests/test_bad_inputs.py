"""Every bad input a user can give racer ends in one line on stderr naming the file or flag,
what is wrong and what is allowed, with exit status 2 and nothing half-made on disk: tracks
too big or too far away, files that are not models, sizes too big to allocate, seeds out of
range, benchmarks that would never end."""

from __future__ import annotations

import io
import json
import pickle
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

from racer.agents.mlp import MLPPopulation
from racer.agents.models import save_network
from racer.car.params import CarParams
from racer.cli import main
from racer.track import generate_track


def refused(capsys, argv: list[str], *needles: str) -> str:
    """Run racer with argv: exit status 2, one line on stderr holding every needle, no
    warning; returns the line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert not caught, [str(w.message) for w in caught]
    for needle in needles:
        assert str(needle) in lines[0], (needle, lines[0])
    return lines[0]


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ------------------------------------------------------------------- tracks


def track_json(path: Path, scale: float = 1.0, shift: float = 0.0) -> Path:
    data = generate_track(3).to_json_dict()
    for key in ("left", "right", "gates"):
        data[key] = (np.array(data[key]) * scale + shift).tolist()
    x, y, angle = data["spawn"]
    data["spawn"] = [x * scale + shift, y * scale + shift, angle]
    path.write_text(json.dumps(data))
    return path


def ring(n: int, radius: float) -> np.ndarray:
    """(n, 2, 2) gates round a circle, counter-clockwise, the road 192 px wide."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    unit = np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.stack([unit * (radius - 96.0), unit * (radius + 96.0)], axis=1)


def gates_csv(path: Path, gates: np.ndarray) -> Path:
    np.savetxt(path, gates.reshape(-1, 4), delimiter=",", fmt="%.17g")
    return path


def eval_track(path: Path) -> list[str]:
    return ["eval", "--brain", "pursuit", "--tracks", "1", "--track", str(path)]


def test_a_track_json_of_100000_wall_points_is_refused(tmp_path, capsys):
    gates = ring(100_000, 200_000.0)
    data = {"format": "racer-track", "version": 1, "name": "huge", "seed": None,
            "left": gates[:, 0].tolist(), "right": gates[:, 1].tolist(),
            "gates": gates[::2000].tolist(), "spawn": [200_000.0, 0.0, 90.0], "cells": []}
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(data))
    refused(capsys, eval_track(path), path, "100,000", "at most 10,000")


def test_a_gates_csv_of_100000_rows_is_refused(tmp_path, capsys):
    path = gates_csv(tmp_path / "huge.csv", ring(100_000, 200_000.0))
    refused(capsys, eval_track(path), path, "100,000", "at most 10,000")


@pytest.mark.parametrize("scale,shift,needle", [
    (20.0, 0.0, "50,000 px"),          # 76,800 px wide: the walls span too far
    (1000.0, 0.0, "1,000,000 px"),     # coordinates in the millions
    (1.0, 1e12, "1,000,000 px"),       # a small track, far away
])
def test_a_track_too_big_or_too_far_away_is_refused(tmp_path, capsys, scale, shift, needle):
    path = track_json(tmp_path / "big.json", scale, shift)
    refused(capsys, eval_track(path), path, needle)


def test_a_track_ten_times_the_size_of_the_grid_loads(tmp_path, capsys):
    path = track_json(tmp_path / "x10.json", 10.0)
    assert main(eval_track(path) + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tracks"] == 1


def test_repeated_gate_rows_are_named_by_their_rows(tmp_path, capsys):
    gates = generate_track(3).gates
    path = gates_csv(tmp_path / "dup.csv", np.repeat(gates, 2, axis=0))
    line = refused(capsys, eval_track(path), path, "rows 1 and 2")
    assert "median" not in line


def test_training_on_a_bad_track_writes_nothing(tmp_path, capsys):
    path = track_json(tmp_path / "big.json", 1000.0)
    out = tmp_path / "run"
    refused(capsys, ["train", "--track", path, "--generations", "1", "--out", out, "--quiet"],
            path)
    assert not out.exists()


# ------------------------------------------------------------------- models


def network_arrays(genomes: np.ndarray, shape=(6, 4, 4, 2)) -> dict:
    return {"format": np.array("racer-mlp"), "version": np.array(2), "genomes": genomes,
            "shape": np.array(shape), "biases": np.array(False),
            "hidden": np.array("linear"), "car": np.array([1.0, 0.95, 30.0, 4.0]),
            "generation": np.array(0)}


def huge_header_npz(path: Path) -> None:
    """A model file whose genomes header claims 10**11 float64 (800 GB) but holds 64 bytes."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**11,)})
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("genomes.npy", header.getvalue() + bytes(64))
        for key, value in network_arrays(np.zeros((1, 48))).items():
            if key != "genomes":
                buffer = io.BytesIO()
                np.save(buffer, value)
                z.writestr(f"{key}.npy", buffer.getvalue())


def torch_model(path: Path, nan: bool = False) -> Path:
    import torch

    from racer.agents.td3 import TD3Brain
    from racer.config import TD3Config

    TD3Brain(TD3Config(), 0).save(path)
    if nan:
        payload = torch.load(path, weights_only=True)
        for tensor in payload["actor"].values():
            tensor.fill_(float("nan"))
        torch.save(payload, path)
    return path


MODELS = {
    "empty.npz": (lambda p: np.savez(p, **network_arrays(np.zeros((0, 48)))), "no network"),
    "model.npy": (lambda p: np.save(p, np.zeros(3)), "allowed: .json, .npz, .pt"),
    "array.npz": (lambda p: p.write_bytes(npy_bytes(np.zeros(3))), ".npy array"),
    "deep.json": (lambda p: p.write_text("[" * 100_000 + "]" * 100_000), "nested too deeply"),
    "bighead.npz": (huge_header_npz, "genomes"),
    "pickle.npz": (lambda p: p.write_bytes(pickle.dumps([1, 2])), "never loads pickles"),
    "object.npz": (lambda p: np.savez(p, genomes=np.array([{}], dtype=object)),
                   "never loads pickles"),
    "nan.npz": (lambda p: np.savez(p, **network_arrays(np.full((1, 48), np.nan))), "NaN"),
    "true.npz": (lambda p: np.savez(p, **network_arrays(np.zeros((1, 3)), np.ones(3, bool))),
                 "shape [True, True, True]"),
    "true.json": (lambda p: p.write_text(json.dumps(
        {"settings": {"shape": [6, True, 2]}, "weights": [[[0.0]] * 6, [[0.0, 0.0]]]})),
        "shape"),
    "junk.pt": (lambda p: p.write_bytes(b"not a torch file, just some text " * 5), "not"),
    "raw.pt": (lambda p: p.write_bytes(pickle.dumps({"format": "racer-td3"}, protocol=4)),
               "never loads pickles"),
    "nan.pt": (lambda p: torch_model(p, nan=True), "NaN"),
}


def npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


@pytest.mark.parametrize("name", sorted(MODELS))
def test_a_file_that_is_not_a_usable_model_is_refused_in_one_line(tmp_path, capsys, name):
    make, needle = MODELS[name]
    path = tmp_path / name
    make(path)
    before = listing(tmp_path)
    line = refused(capsys, ["eval", path, "--tracks", "1"], path, needle)
    for invitation in ("allow_pickle", "unsafely", "weights_only", "..."):
        assert invitation not in line
    assert listing(tmp_path) == before


@pytest.mark.parametrize("keep", [0.02, 0.3, 0.6, 0.95])
def test_a_truncated_torch_model_says_so(tmp_path, capsys, keep):
    path = torch_model(tmp_path / "model.pt")
    raw = path.read_bytes()
    path.write_bytes(raw[: int(len(raw) * keep)])
    line = refused(capsys, ["eval", path, "--tracks", "1"], path, "truncated")
    assert "Errno" not in line and "..." not in line


def test_a_good_network_file_still_drives(tmp_path, capsys):
    path = tmp_path / "model.npz"
    save_network(path, MLPPopulation.random(np.random.default_rng(0), 1), 0, CarParams())
    assert main(["eval", str(path), "--tracks", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tracks"] == 1


# ------------------------------------------------------------------ configs


CONFIGS = {
    "junk": (bytes(range(256)) * 4, "not UTF-8"),
    "population": (b"[evolution]\npopulation = 1000000000000\n", "evolution.population"),
    "shape": (b"[evolution]\nshape = [6, 1000000000, 2]\n", "evolution.shape"),
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_a_bad_config_is_refused_before_anything_is_written(tmp_path, capsys, name):
    text, needle = CONFIGS[name]
    config = tmp_path / f"{name}.toml"
    config.write_bytes(text)
    out = tmp_path / "run"
    refused(capsys, ["train", "--config", config, "--generations", "1", "--out", out,
                     "--quiet"], config, needle)
    refused(capsys, ["play", "--headless", "--brain", "ea", "--config", config, "--ticks", "5",
                     "--screenshot", tmp_path / "shot.png"], config, needle)
    assert listing(tmp_path) == [config.name]


def test_too_many_cars_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    refused(capsys, ["train", "--cars", 10**9, "--generations", "1", "--out", out], "--cars",
            "at most 10,000")
    refused(capsys, ["bench", "sim", "--cars", 10**9], "--cars", "at most 10,000")
    assert not out.exists()


@pytest.fixture
def memory_cap():
    """Until the limits are in place these configs allocate: past 4 GB more than this process
    holds, allocation fails (MemoryError) rather than waking the system's OOM killer."""
    import resource

    status = Path("/proc/self/status").read_text()
    held = int(next(line.split()[1] for line in status.splitlines()
                    if line.startswith("VmSize:"))) * 1024
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = held + 4 * 2**30
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard < 0 else min(cap, hard), hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@pytest.mark.usefixtures("memory_cap")
@pytest.mark.parametrize("text,needle", [
    ("[run]\nbrain = 'td3'\n[td3]\nmemory = 1000000000000\n", "td3.memory"),
    ("[run]\nbrain = 'td3'\n[td3]\nactor_hidden = [1000000000000]\n", "td3.actor_hidden"),
    ("[run]\nbrain = 'td3'\n[td3]\ncars = 1000000000\n", "td3.cars"),
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ("[run]\nbrain = 'td3'\n[td3]\nupdates = 1e300\n", "td3.updates"),
    ("[run]\nbrain = 'td3'\n[td3]\nmin_episode_updates = 10000000\n",
     "td3.min_episode_updates"),
    ("[run]\nbrain = 'td3'\nmax_ticks = 10000000\n", "run.max_ticks"),
    ("[run]\nbrain = 'td3'\nepisodes = 100000000\n", "run.episodes"),
])
def test_td3_sizes_and_deep_toml_are_refused(tmp_path, capsys, text, needle):
    config = tmp_path / "big.toml"
    config.write_text(text)
    out = tmp_path / "run"
    refused(capsys, ["train", "--config", config, "--episodes", "1", "--out", out, "--quiet"],
            config, needle)
    assert not out.exists()


@pytest.mark.usefixtures("memory_cap")
@pytest.mark.parametrize("where,needle", [
    ("spec", "nested too deeply"), ("base", "nested too deeply"), ("grid", "at most 10,000")])
def test_a_deep_or_huge_sweep_spec_is_refused(tmp_path, capsys, where, needle):
    deep = "a = " + "[" * 5000 + "]" * 5000 + "\n"
    base = tmp_path / "base.toml"
    base.write_text(deep if where == "base" else "[run]\nbrain = 'ea'\n")
    grid = "".join(f"'{key}' = {list(range(1, 11))}\n" for key in (
        "run.max_ticks", "run.generations", "run.episodes", "evolution.population",
        "td3.batch_size"))
    spec = tmp_path / "spec.toml"
    spec.write_text(deep if where == "spec" else
                    f"[sweep]\nbase = 'base.toml'\nseeds = [0]\n[grid]\n{grid}")
    named = base if where == "base" else spec
    refused(capsys, ["sweep", spec, "--out", tmp_path / "out"], named, needle)
    assert listing(tmp_path) == ["base.toml", "spec.toml"]


# -------------------------------------------------------------------- seeds


@pytest.mark.parametrize("argv", [
    ["bench", "sim", "--seconds", "0.1"],
    ["bench", "td3", "--seconds", "0.1"],
    ["bench", "per"],
    ["play", "--headless", "--ticks", "5"],
    ["train", "--generations", "1"],
    ["eval", "--brain", "pursuit", "--tracks", "1"],
])
@pytest.mark.parametrize("seed", [-1, 2**70])
def test_every_seed_flag_takes_the_same_range(tmp_path, capsys, monkeypatch, argv, seed):
    monkeypatch.chdir(tmp_path)
    refused(capsys, [*argv, "--seed", seed], f"--seed {seed}", "a whole number in [0, 2**31)")
    assert listing(tmp_path) == []


# -------------------------------------------------------------------- hangs


@pytest.mark.parametrize("what", ["sim", "td3"])
@pytest.mark.parametrize("seconds", ["inf", "nan", "-1", "0", "1e308", "3601"])
def test_a_benchmark_that_would_not_end_is_refused(capsys, what, seconds):
    refused(capsys, ["bench", what, "--seconds", seconds], "--seconds", "at most 3600")


# ------------------------------------------------------------------ history


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_a_history_with_nan_names_its_line(tmp_path, capsys, value):
    run = tmp_path / "run"
    run.mkdir()
    (run / "history.csv").write_text(f"index,max,mean\n0,1,2\n1,2,{value}\n")
    refused(capsys, ["plot", run], "history.csv", "line 3", value)
    assert listing(run) == ["history.csv"]
