"""Every loader of a user's file, fed random bytes and random TOML, JSON, CSV and .npz-like
inputs (and valid files with one part changed, cut short or with a byte flipped), either
loads or raises a RacerError (one line for the CLI); never any other exception.

The loaders: load_config (TOML), the track readers (JSON, gates CSV), registry.load_brain
(.npz, .json, .pt), History.read_csv, and the sweep spec loader load_spec."""

from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from racer.agents import registry
from racer.agents.mlp import MLPPopulation
from racer.agents.models import save_network
from racer.car.params import CarParams
from racer.config import Config, load_config
from racer.errors import RacerError
from racer.track import Track, generate_track
from racer.training.history import History
from racer.training.sweep import load_spec

pytestmark = pytest.mark.filterwarnings(r"ignore::UserWarning:torch\..*")
"""torch.load warns of pickle protocols it was not written with (the CLI keeps these off the
screen; racer.agents.td3.load_payload does not yet)."""

FUZZ = settings(max_examples=int(os.environ.get("RACER_FUZZ_EXAMPLES", "40")), deadline=None,
                database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def loads_or_refuses(load, path: Path) -> None:
    try:
        load(path)
    except RacerError as error:
        assert "\n" not in str(error), str(error)


def write(tmp_path: Path, name: str, data: bytes | str) -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def mangled(raw: bytes) -> st.SearchStrategy[bytes]:
    """raw cut short, or with one byte changed."""
    cut = st.integers(0, len(raw) - 1).map(lambda n: raw[:n])
    flip = st.tuples(st.integers(0, len(raw) - 1), st.integers(1, 255)).map(
        lambda f: raw[:f[0]] + bytes([raw[f[0]] ^ f[1]]) + raw[f[0] + 1:])
    return st.one_of(cut, flip)


LOADERS = {
    "config.toml": load_config,
    "spec.toml": load_spec,
    "track.json": Track.load,
    "gates.csv": Track.from_gates_csv,
    "model.npz": registry.load_brain,
    "save.json": registry.load_brain,
    "model.pt": registry.load_brain,
    "history.csv": History.read_csv,
}


MAGIC = st.sampled_from([b"", b"PK\x03\x04", b"\x93NUMPY\x01\x00", b"\x80\x04", b"\xef\xbb\xbf",
                         b"[", b"{"])


@pytest.mark.parametrize("name", sorted(LOADERS))
@FUZZ
@given(raw=st.tuples(MAGIC, st.binary(max_size=400)).map(b"".join))
def test_random_bytes_are_loaded_or_refused(tmp_path, name, raw):
    loads_or_refuses(LOADERS[name], write(tmp_path, name, raw))


# --------------------------------------------------------------------- TOML

SCALARS = st.one_of(st.booleans(), st.integers(-2**70, 2**70), st.integers(-3, 100),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
VALUES = st.one_of(SCALARS, st.lists(st.one_of(st.integers(-3, 2**40), st.booleans()),
                                     max_size=4))
FIELDS = sorted({f for section in Config.__dataclass_fields__
                 for f in getattr(Config(), section).__dataclass_fields__} | {"agent", "x"})
TABLES = ["run", "car", "evolution", "td3", "sweep", "grid", "other"]


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    return "[" + ", ".join(toml_value(v) for v in value) + "]"


def toml_text(tables: dict) -> str:
    lines = []
    for table, keys in tables.items():
        lines.append(f"[{table}]")
        lines += [f'"{key}" = {toml_value(value)}' for key, value in keys.items()]
    return "\n".join(lines) + "\n"


TOML = st.dictionaries(st.sampled_from(TABLES), st.dictionaries(
    st.sampled_from(FIELDS), VALUES, max_size=5), max_size=4).map(toml_text)


@FUZZ
@given(text=TOML)
def test_random_configs_are_loaded_or_refused(tmp_path, text):
    loads_or_refuses(load_config, write(tmp_path, "config.toml", text))


GRID = st.dictionaries(st.sampled_from([f"{t}.{f}" for t in TABLES[:4] for f in FIELDS[:40]]
                                       + ["run.seed", "nonsense"]),
                       st.lists(SCALARS, max_size=3) | SCALARS, max_size=3)
SWEEP = st.fixed_dictionaries({}, optional={
    "base": st.sampled_from(["base.toml", "missing.toml", ""]) | st.text(max_size=5),
    "seeds": st.lists(st.integers(-2, 2**32), max_size=4) | SCALARS,
    "eval_tracks": VALUES, "retries": VALUES, "milestones": VALUES, "other": VALUES})


@FUZZ
@given(sweep=SWEEP, grid=GRID, base=TOML)
def test_random_sweep_specs_are_loaded_or_refused(tmp_path, sweep, grid, base):
    write(tmp_path, "base.toml", base)
    text = toml_text({"sweep": sweep}) + "[grid]\n" + "".join(
        f'"{k}" = {toml_value(v)}\n' for k, v in grid.items())
    loads_or_refuses(load_spec, write(tmp_path, "spec.toml", text))


# --------------------------------------------------------------------- JSON

JSON = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70)
                    | st.floats(allow_nan=True) | st.text(max_size=5),
                    lambda inner: st.lists(inner, max_size=5)
                    | st.dictionaries(st.text(max_size=5), inner, max_size=5), max_leaves=30)
TRACK = generate_track(5).to_json_dict()


@FUZZ
@given(key=st.sampled_from(sorted(TRACK) + ["extra"]), value=JSON, whole=JSON)
def test_random_track_json_is_loaded_or_refused(tmp_path, key, value, whole):
    loads_or_refuses(Track.load, write(tmp_path, "track.json", json.dumps(whole)))
    changed = {**TRACK, key: value}
    loads_or_refuses(Track.load, write(tmp_path, "track.json", json.dumps(changed)))


SAVE = {"settings": {"shape": [6, 3, 2], "acceleration": 2, "max_speed": 35},
        "weights": [[[0.1] * 3] * 6, [[0.2] * 2] * 3]}


@FUZZ
@given(part=st.sampled_from(["settings", "weights", "shape", "max_speed"]), value=JSON,
       whole=JSON)
def test_random_original_saves_are_loaded_or_refused(tmp_path, part, value, whole):
    loads_or_refuses(registry.load_brain, write(tmp_path, "save.json", json.dumps(whole)))
    data = json.loads(json.dumps(SAVE))
    if part in ("settings", "weights"):
        data[part] = value
    else:
        data["settings"][part] = value
    loads_or_refuses(registry.load_brain, write(tmp_path, "save.json", json.dumps(data)))


# ---------------------------------------------------------------------- CSV

FIELD = st.one_of(st.floats(allow_nan=True).map(repr), st.integers(-10**6, 10**6).map(str),
                  st.sampled_from(["", " ", "nan", "inf", "x", "1_0", "1e999"]))
ROWS = st.lists(st.lists(FIELD, min_size=0, max_size=6).map(",".join), max_size=30)
GATES = [",".join(repr(v) for v in g) for g in generate_track(2).gates.reshape(-1, 4).tolist()]


@FUZZ
@given(rows=ROWS, index=st.integers(0, len(GATES) - 1), row=st.lists(FIELD, max_size=6))
def test_random_gate_csv_is_loaded_or_refused(tmp_path, rows, index, row):
    loads_or_refuses(Track.from_gates_csv, write(tmp_path, "gates.csv", "\n".join(rows)))
    changed = GATES[:index] + [",".join(row)] + GATES[index + 1:]
    loads_or_refuses(Track.from_gates_csv, write(tmp_path, "gates.csv", "\n".join(changed)))


@FUZZ
@given(header=st.lists(st.sampled_from(["index", "max", "mean", "wall_s", "", "a,b"]),
                       max_size=5).map(",".join), rows=ROWS)
def test_random_history_csv_is_loaded_or_refused(tmp_path, header, rows):
    text = "\n".join(["index,max,mean", *rows])
    loads_or_refuses(History.read_csv, write(tmp_path, "history.csv", text))
    text = "\n".join([header, *rows])
    loads_or_refuses(History.read_csv, write(tmp_path, "history.csv", text))


# ---------------------------------------------------------------------- NPZ


def npz_bytes(arrays: dict) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def network_file() -> bytes:
    path = Path(__file__).parent / ".fuzz-network.npz"
    save_network(path, MLPPopulation.random(np.random.default_rng(0), 1), 3, CarParams())
    raw = path.read_bytes()
    path.unlink()
    return raw


NETWORK = network_file()
with np.load(io.BytesIO(NETWORK)) as _data:
    _buffer = io.BytesIO()
    np.savez_compressed(_buffer, **{k: _data[k] for k in _data.files})
    PACKED = _buffer.getvalue()
ARRAYS = hnp.arrays(st.sampled_from([np.float64, np.int64, np.bool_, np.dtype("U4")]),
                    hnp.array_shapes(min_dims=0, max_dims=3, max_side=5))
KEYS = st.sampled_from(["format", "version", "genomes", "shape", "biases", "hidden", "car",
                        "generation", "other"])


@FUZZ
@given(arrays=st.dictionaries(KEYS, ARRAYS, max_size=8), key=KEYS, value=ARRAYS,
       raw=mangled(NETWORK) | mangled(PACKED))
def test_random_npz_models_are_loaded_or_refused(tmp_path, arrays, key, value, raw):
    loads_or_refuses(registry.load_brain, write(tmp_path, "model.npz", npz_bytes(arrays)))
    with np.load(io.BytesIO(NETWORK)) as data:
        changed = {k: data[k] for k in data.files} | {key: value}
    loads_or_refuses(registry.load_brain, write(tmp_path, "model.npz", npz_bytes(changed)))
    loads_or_refuses(registry.load_brain, write(tmp_path, "model.npz", raw))


# ----------------------------------------------------------------------- PT


def torch_file() -> bytes:
    from racer.agents.td3 import TD3Brain
    from racer.config import TD3Config

    path = Path(__file__).parent / ".fuzz-model.pt"
    TD3Brain(TD3Config(actor_hidden=(4,), critic_hidden=(4,), memory=1000), 0).save(path)
    raw = path.read_bytes()
    path.unlink()
    return raw


@pytest.fixture(scope="module")
def torch_model() -> bytes:
    return torch_file()


@FUZZ
@given(data=st.data())
def test_mangled_torch_models_are_loaded_or_refused(tmp_path, torch_model, data):
    raw = data.draw(mangled(torch_model))
    loads_or_refuses(registry.load_brain, write(tmp_path, "model.pt", raw))


# ------------------------------------------- issue 27: numbers past a float, zips that lie


def number_paths(value, path: tuple = ()):
    """The place of every number in nested lists and objects, as key and index paths."""
    if isinstance(value, dict):
        for key, inner in value.items():
            yield from number_paths(inner, (*path, key))
    elif isinstance(value, list | tuple):
        for index, inner in enumerate(value):
            yield from number_paths(inner, (*path, index))
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield path


HUGE = st.tuples(st.sampled_from(["", "-"]), st.integers(1, 9), st.integers(310, 6000)).map(
    lambda t: f"{t[0]}{t[1]}" + "0" * (t[2] - 1))
"""An integer literal of 310 to 6,000 digits: beyond a float (about 1.8e308), and past 4,300
digits beyond what Python's int() reads from text."""


def with_literal(data, path: tuple, literal: str) -> str:
    """data as JSON text, the number at ``path`` replaced by ``literal``."""
    data = json.loads(json.dumps(data))
    holder = data
    for step in path[:-1]:
        holder = holder[step]
    holder[path[-1]] = "HUGE-NUMBER"
    return json.dumps(data).replace('"HUGE-NUMBER"', literal)


def refuses(load, path: Path, needle: str) -> None:
    with pytest.raises(RacerError) as caught:
        load(path)
    assert "\n" not in str(caught.value) and needle in str(caught.value), str(caught.value)


TRACK_NUMBERS = sorted(number_paths(TRACK), key=str)
SAVE_NUMBERS = sorted(number_paths(SAVE), key=str)


@FUZZ
@given(place=st.sampled_from(TRACK_NUMBERS), literal=HUGE)
def test_an_integer_past_a_float_anywhere_in_a_track_is_refused(tmp_path, place, literal):
    """Coordinates, gates, the spawn and its angle, the seed, the cells: json reads such a
    number as a Python int, which float() refuses with OverflowError."""
    refuses(Track.load, write(tmp_path, "track.json", with_literal(TRACK, place, literal)),
            "is too large")


@FUZZ
@given(place=st.sampled_from(SAVE_NUMBERS), literal=HUGE)
def test_an_integer_past_a_float_anywhere_in_a_save_is_refused(tmp_path, place, literal):
    refuses(registry.load_brain, write(tmp_path, "save.json", with_literal(SAVE, place, literal)),
            "is too large")


BIG = st.one_of(HUGE, st.integers(-2**4000, 2**4000).map(str))


@FUZZ
@given(table=st.sampled_from(TABLES[:4]), key=st.sampled_from(FIELDS), literal=BIG,
       in_list=st.booleans())
def test_configs_with_integers_past_a_float_are_loaded_or_refused(tmp_path, table, key,
                                                                  literal, in_list):
    value = f"[6, {literal}, 2]" if in_list else literal
    loads_or_refuses(load_config, write(tmp_path, "config.toml", f'[{table}]\n"{key}" = {value}\n'))
    write(tmp_path, "base.toml", "")
    spec = f"[sweep]\nbase = 'base.toml'\nseeds = [0]\n[grid]\n'{table}.{key}' = [{value}]\n"
    loads_or_refuses(load_spec, write(tmp_path, "spec.toml", spec))


def central_records(raw: bytes) -> list[int]:
    """Where a zip's central directory records start."""
    found, at = [], raw.find(b"PK\x01\x02")
    while at >= 0:
        found.append(at)
        at = raw.find(b"PK\x01\x02", at + 4)
    return found


@FUZZ
@given(data=st.data(), which=st.sampled_from(["npz", "packed npz", "pt"]),
       field=st.sampled_from([20, 24]), claim=st.integers(0, 2**32 - 1))
def test_a_zip_directory_that_lies_is_refused_unpacked(tmp_path, torch_model, data, which,
                                                       field, claim):
    """A model whose zip directory claims any compressed (20) or unpacked (24) size for any
    entry loads or is refused, and nothing is unpacked past what the directory allows: the
    memory Python allocates stays under 64 MB however much is claimed."""
    import tracemalloc

    raw = {"npz": NETWORK, "packed npz": PACKED, "pt": torch_model}[which]
    record = data.draw(st.sampled_from(central_records(raw)))
    changed = bytearray(raw)
    changed[record + field:record + field + 4] = claim.to_bytes(4, "little")
    path = write(tmp_path, "model.pt" if which == "pt" else "model.npz", bytes(changed))
    tracemalloc.start()
    try:
        loads_or_refuses(registry.load_brain, path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20, f"{peak / 2**20:.0f} MB"
