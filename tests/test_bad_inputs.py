"""Every bad input a user can give racer ends in one line on stderr naming the file or flag,
what is wrong and what is allowed, with exit status 2 and nothing half-made on disk: tracks
too big or too far away, files that are not models, sizes too big to allocate, seeds out of
range, benchmarks that would never end."""

from __future__ import annotations

import io
import json
import os
import pickle
import struct
import threading
import tracemalloc
import warnings
import zipfile
import zlib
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


# ------------------------------------------------------------- issue 27 §1: limits before work


def promptly(call, seconds: float = 60.0):
    """call()'s result, or a failure when it has not returned within ``seconds``: a FIFO
    opened for reading waits for a writer for ever (none is ever opened here), and the test
    fails rather than hangs (the call is left behind in a daemon thread)."""
    outcome: dict = {}

    def run() -> None:
        try:
            outcome["value"] = call()
        except BaseException as error:  # re-raised in the test's thread
            outcome["error"] = error

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still running after {seconds} s: it waits on the file"
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def zip_bomb(path: Path, name: str, megabytes: int) -> Path:
    """A zip of one entry ``name`` that inflates to ``megabytes`` MB of zeros, from a
    thousandth of that: deflate blocks of 1 MB of zeros, each ended by a full flush, are the
    same bytes, so the archive is made in a fraction of a second, its CRC and sizes true
    (zipfile's testzip inflates it whole without a complaint)."""
    chunk = bytes(2**20)
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = deflate.compress(chunk) + deflate.flush(zlib.Z_FULL_FLUSH)
    data = block * megabytes + deflate.flush()
    crc = 0
    for _ in range(megabytes):
        crc = zlib.crc32(chunk, crc)
    size, packed, encoded = megabytes * 2**20, len(data), name.encode()
    local = struct.pack("<4s5H3L2H", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, packed, size,
                        len(encoded), 0) + encoded
    central = struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, crc, packed,
                          size, len(encoded), 0, 0, 0, 0, 0, 0) + encoded
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 1, 1, len(central),
                      len(local) + packed, 0)
    path.write_bytes(local + data + central + end)
    return path


def lying_zip(path: Path, name: str) -> Path:
    """A zip whose one entry claims 4,000,000,000 bytes unpacked from 1 kB."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(name, bytes(1024))
    raw = bytearray(buffer.getvalue())
    for signature, offset in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        at = raw.index(signature) + offset
        raw[at:at + 4] = struct.pack("<L", 4_000_000_000)
    path.write_bytes(bytes(raw))
    return path


def torch_payload(path: Path, **changes) -> Path:
    """A TD3 model.pt of ours with some entries of its payload changed."""
    import torch

    torch_model(path)
    payload = torch.load(path, weights_only=True)
    payload.update(changes)
    torch.save(payload, path)
    return path


def deep_npz(path: Path) -> None:
    """A network file of 100,000 layers of one neuron: 100,000 weights, 800 kB."""
    shape = (6, *[1] * 99_998, 2)
    np.savez(path, **network_arrays(np.zeros((1, 6 + 99_997 + 2)), shape))


LIMITED_MODELS = {
    "bomb.pt": (lambda p: zip_bomb(p, "archive/data.pkl", 300), "at most 256 MB"),
    "bomb.npz": (lambda p: zip_bomb(p, "genomes.npy", 200), "at most 160 MB"),
    "lying.pt": (lambda p: lying_zip(p, "archive/data.pkl"), "4,000,000,000 bytes"),
    "lying.npz": (lambda p: lying_zip(p, "genomes.npy"), "4,000,000,000 bytes"),
    "empty.pt": (lambda p: p.write_bytes(b""), "empty"),
    "empty.npz": (lambda p: p.write_bytes(b""), "empty"),
    "deep.npz": (deep_npz, "at most 10"),
    "layers.json": (lambda p: p.write_text(json.dumps(
        {"settings": {"shape": [6, *[1] * 1000, 2]}, "weights": []})), "at most 10"),
    "wide.pt": (lambda p: torch_payload(p, actor_hidden=[4096] * 8), "5,000,000"),
    "bigint.json": (lambda p: p.write_text(
        '{"settings": {"shape": [6, 2]}, "weights": [[[1' + "0" * 400 + ", 0]]]}"),
        "too large"),
    "bigspeed.json": (lambda p: p.write_text(
        '{"settings": {"shape": [6, 2], "max_speed": 1' + "0" * 400 + '}, "weights": []}'),
        "too large"),
}


@pytest.mark.usefixtures("memory_cap")
@pytest.mark.parametrize("name", sorted(LIMITED_MODELS))
def test_a_model_past_a_limit_is_refused_before_it_is_unpacked(tmp_path, capsys, monkeypatch,
                                                               name):
    """Zip bombs (a true one, and a directory that lies), empty files, too many layers or
    parameters, integers past a float's range: one line, and the model file is not
    unpacked (tracemalloc's peak stays far below what the bombs hold)."""
    import racer.agents.td3  # noqa: F401  (torch imported before memory is traced)

    make, needle = LIMITED_MODELS[name]
    path = tmp_path / name
    make(path)
    monkeypatch.chdir(tmp_path)
    before = listing(tmp_path)
    tracemalloc.start()
    try:
        refused(capsys, ["eval", path, "--tracks", "1"], path, needle)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100 * 2**20, f"{peak / 2**20:.0f} MB allocated"
    assert listing(tmp_path) == before


LIMITED_CONFIGS = [
    ("[evolution]\ntracks_per_generation = 100000\n", "evolution.tracks_per_generation"),
    ("[evolution]\npopulation = 10000\ntracks_per_generation = 100\n", "at most 100,000 cars"),
    ("[evolution]\ninit_scale = 1e300\n", "evolution.init_scale"),
    ("[evolution]\nmutation_rate = 1e300\n", "evolution.mutation_rate"),
    ("[evolution]\nshape = [6, " + "1, " * 1000 + "2]\n", "2 to 10 layer sizes"),
    ("[run]\nbrain = 'td3'\n[td3]\nactor_hidden = [4096, 4096, 4096]\n", "5,000,000"),
    ("[run]\nbrain = 'td3'\n[td3]\ncritic_hidden = [1, 1, 1, 1, 1, 1, 1, 1, 1]\n",
     "td3.critic_hidden"),
    ("[run]\nvalidation_tracks = 100000\n", "run.validation_tracks"),
    ("[car]\nmax_speed = 1" + "0" * 400 + "\n", "car.max_speed"),
    ("[td3]\nactor_lr = -1" + "0" * 400 + "\n", "td3.actor_lr"),
    ("[run]\nseed = 1" + "0" * 5000 + "\n", "4,300 digits"),
    ("# " + "x" * 2**21 + "\n", "at most 1 MB"),
]


@pytest.mark.usefixtures("memory_cap")
@pytest.mark.parametrize("text,needle", LIMITED_CONFIGS)
def test_every_size_a_config_asks_for_has_a_maximum(tmp_path, capsys, text, needle):
    config = tmp_path / "big.toml"
    config.write_text(text)
    out = tmp_path / "run"
    line = refused(capsys, ["train", "--config", config, "--out", out, "--quiet"], config,
                   needle)
    assert len(line) < 400, line
    assert listing(tmp_path) == ["big.toml"]


LIMITED_SPECS = [
    ("retries = 1000000", "sweep.retries"),
    ("milestones = [100000000000]", "sweep.milestones"),
    (f"milestones = {list(range(1, 201))}", "at most 100"),
    ("eval_tracks = 1000000", "sweep.eval_tracks"),
    (f"seeds = {list(range(20_000))}", "at most 10,000"),
    ("seeds = [0, 1]\n[grid]\n'run.max_ticks' = " + str(list(range(1, 6001))), "12,000 trials"),
    ("seeds = [0]\n[grid]\n'car.max_speed' = [1" + "0" * 400 + "]", "car.max_speed"),
]


@pytest.mark.usefixtures("memory_cap")
@pytest.mark.parametrize("text,needle", LIMITED_SPECS)
def test_every_count_a_sweep_spec_asks_for_has_a_maximum(tmp_path, capsys, text, needle):
    spec = tmp_path / "spec.toml"
    seeds = "" if "seeds" in text else "seeds = [0]\n"
    spec.write_text(f"[sweep]\nbase = 'ea'\n{seeds}{text}\n")
    line = refused(capsys, ["sweep", spec, "--out", tmp_path / "out"], spec, needle)
    assert len(line) < 400, line
    assert listing(tmp_path) == ["spec.toml"]


@pytest.mark.parametrize("tracks", [0, 10_001, 10**9])
def test_eval_tracks_has_a_maximum(tmp_path, capsys, monkeypatch, tracks):
    monkeypatch.chdir(tmp_path)
    refused(capsys, ["eval", "--brain", "pursuit", "--tracks", tracks], f"--tracks {tracks}",
            "from 1 to 10,000")
    assert listing(tmp_path) == []


def test_eval_builds_its_tracks_as_they_race(monkeypatch):
    """Not every track before the first drive: a chunk at a time, with the scores of one
    World of them all."""
    from racer.agents.network import NetworkBrain
    from racer.training import evaluate as scoring
    from racer.world import World

    built, at_first_step = {}, []
    make, step = scoring.generate_track, World.step

    def counted_make(seed: int):
        built[seed] = make(seed)
        return built[seed]

    def counted_step(world, actions):
        if not at_first_step:
            at_first_step.append(len(built))
        return step(world, actions)

    monkeypatch.setattr(scoring, "generate_track", counted_make)
    monkeypatch.setattr(World, "step", counted_step)
    monkeypatch.setattr(scoring, "CHUNK", 2)
    brain = NetworkBrain(MLPPopulation.random(np.random.default_rng(0), 1), CarParams())
    chunked = scoring.evaluate(brain, scoring.seeded_tracks(5, 0), max_ticks=100)
    assert at_first_step == [2] and sorted(built) == list(range(5))
    monkeypatch.setattr(scoring, "CHUNK", 64)
    assert chunked == scoring.evaluate(brain, [built[s] for s in range(5)], max_ticks=100)


@pytest.mark.usefixtures("memory_cap")
def test_a_vector_env_of_too_many_envs_is_refused_before_it_is_built():
    """100,000 sub-envs took over 12 GB and ended in numba's SystemError."""
    import gymnasium

    from racer import ENV_ID
    from racer.env.vector import RaceVectorEnv
    from racer.errors import RacerError

    for make in (lambda: RaceVectorEnv(num_envs=100_000),
                 lambda: gymnasium.make_vec(ENV_ID, num_envs=100_000)):
        with pytest.raises(RacerError) as caught:
            promptly(make)
        assert str(caught.value) == "num_envs = 100,000; allowed: a whole number from 1 to 10,000"


def big_int_track(path: Path, key: str, where: tuple[int, ...]) -> Path:
    """A track JSON with one number, at data[key][where...], a 400-digit integer."""
    data = generate_track(3).to_json_dict()
    data["cells"] = [list(c) for c in data["cells"]]
    holder = data
    if key == "seed":
        data["seed"] = "BIG"
    else:
        holder = data[key]
        for index in where[:-1]:
            holder = holder[index]
        holder[where[-1]] = "BIG"
    path.write_text(json.dumps(data).replace('"BIG"', "-1" + "0" * 400))
    return path


@pytest.mark.parametrize("key,where", [
    ("left", (5, 0)), ("right", (0, 1)), ("gates", (3, 1, 0)), ("spawn", (0,)),
    ("spawn", (2,)), ("seed", ()), ("cells", (0, 1))])
def test_an_integer_too_large_for_a_float_in_a_track_is_one_line(tmp_path, capsys, key, where):
    path = big_int_track(tmp_path / "big.json", key, where)
    out = tmp_path / "run"
    refused(capsys, eval_track(path), path, "(401 digits) is too large")
    refused(capsys, ["train", "--track", path, "--generations", "1", "--out", out], path,
            "too large")
    assert listing(tmp_path) == ["big.json"]


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
@pytest.mark.parametrize("argv,name", [
    (["eval", "--brain", "pursuit", "--track", "{}"], "track.json"),
    (["eval", "--brain", "pursuit", "--track", "{}"], "gates.csv"),
    (["eval", "{}", "--tracks", "1"], "model.npz"),
    (["eval", "{}", "--tracks", "1"], "model.pt"),
    (["eval", "{}", "--tracks", "1"], "save.json"),
    (["train", "--config", "{}", "--out", "run"], "config.toml"),
    (["play", "--headless", "--ticks", "1", "--config", "{}"], "config.toml"),
    (["race", "--headless", "--pursuit", "--config", "{}"], "config.toml"),
    (["sweep", "{}", "--out", "out"], "spec.toml"),
])
def test_only_regular_files_are_read(tmp_path, capsys, monkeypatch, kind, argv, name):
    """A FIFO (no one ever writes to it: opened to read, it would wait for ever), a device
    (/dev/zero: endless zeros; /dev/urandom: endless bytes) or a directory is refused at
    once, naming what it is."""
    monkeypatch.chdir(tmp_path)
    if kind == "fifo":
        path, needle = fifo(tmp_path / name), "is a named pipe (FIFO)"
    elif kind == "device":  # a link named as the file (a model's kind is its file's ending)
        path, needle = tmp_path / name, "is a character device"
        path.symlink_to("/dev/zero" if "eval" in argv else "/dev/urandom")
    else:
        path, needle = tmp_path / name, "is a directory"
        path.mkdir()
        if "model" in name or "save" in name:
            needle = "not a run directory"
    before = listing(tmp_path)
    promptly(lambda: refused(capsys, [a.format(path) for a in argv], path, needle))
    assert listing(tmp_path) == before


def test_a_sweep_base_that_is_a_fifo_is_refused(tmp_path, capsys):
    fifo(tmp_path / "base.toml")
    spec = tmp_path / "spec.toml"
    spec.write_text("[sweep]\nbase = 'base.toml'\nseeds = [0]\n")
    promptly(lambda: refused(capsys, ["sweep", spec, "--out", tmp_path / "out"], "base.toml",
                             "named pipe"))
    assert listing(tmp_path) == ["base.toml", "spec.toml"]


EMPTY_PATHS = [  # (the option or argument, a command line giving it "")
    ("--load", ["play", "--headless", "--ticks", "1", "--load", ""]),
    ("--config", ["play", "--headless", "--ticks", "1", "--config", ""]),
    ("--track", ["play", "--headless", "--ticks", "1", "--track", ""]),
    ("--screenshot", ["play", "--headless", "--ticks", "1", "--screenshot", ""]),
    ("--config", ["train", "--generations", "1", "--config", ""]),
    ("--out", ["train", "--generations", "1", "--out", ""]),
    ("--resume", ["train", "--resume", ""]),
    ("--track", ["train", "--generations", "1", "--track", ""]),
    ("MODEL", ["eval", "", "--tracks", "1"]),
    ("--track", ["eval", "--brain", "pursuit", "--tracks", "1", "--track", ""]),
    ("MODEL", ["race", "--headless", "--pursuit", ""]),
    ("--track", ["race", "--headless", "--pursuit", "--track", ""]),
    ("--config", ["race", "--headless", "--pursuit", "--config", ""]),
    ("RUN_DIR", ["plot", ""]),
    ("SPEC", ["sweep", "", "--out", "out"]),
    ("--out", ["sweep", "spec.toml", "--out", ""]),
]


@pytest.mark.parametrize("name,argv", EMPTY_PATHS, ids=lambda v: v if isinstance(v, str)
                         else " ".join(v))
def test_an_empty_path_is_refused_everywhere(tmp_path, capsys, monkeypatch, name, argv):
    """"" is no file: --config "" read as no --config (the defaults), sweep --out "" swept
    into the working directory."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text("[sweep]\nbase = 'ea'\nseeds = [0]\n")
    line = refused(capsys, argv, f"{name} '': an empty path; allowed:")
    assert line.startswith(f"racer: error: {name} ''"), line
    assert listing(tmp_path) == ["spec.toml"]


def test_every_path_option_refuses_an_empty_path():
    """Every option and argument that takes a file or directory goes through PathArgument,
    and the test above holds a case of each."""
    import argparse

    from racer.cli import build_parser
    from racer.cli.common import PathArgument

    paths = {"FILE", "DIR", "PATH", "PNG", "MODEL", "SPEC", "RUN_DIR", "NAME|TOML"}
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = set()
    for command, sub in commands.choices.items():
        for action in sub._actions:
            if action.metavar in paths or isinstance(action, PathArgument):
                assert isinstance(action, PathArgument), (command, action.option_strings)
                seen.add((command, (action.option_strings or [action.metavar])[0]))
    assert seen == {(argv[0], name) for name, argv in EMPTY_PATHS}
