"""Model files: our network file (.npz), the original game's JSON saves, and the names a
run directory gives model files.

Our network file (``model.npz``, read with ``allow_pickle=False``) holds ``format`` =
"racer-mlp", ``version``, ``genomes (n, P)`` float64, ``shape``, ``biases``, ``hidden``,
``car`` (a record with one field per car parameter, by name; files before version 2 hold
the 4 numbers in ``racer.car.params.NAMES`` order) and ``generation``.

The original game's save: ``{"settings": {"acceleration", "friction", "max_speed",
"rotation_speed", "shape", ...}, "weights": [W1, W2, ...]}``, each W an (in, out) list of
lists; no biases, linear hidden layers, sigmoid outputs, steer = 2 * out0 - 1.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from racer.agents.mlp import HIDDEN, MLPPopulation, genome_size, too_big
from racer.car.params import NAMES, CarParams, car_record, car_table
from racer.config import MAX_LAYERS
from racer.errors import ConfigError, RacerError
from racer.files import (
    NO_PICKLES,
    JsonError,
    atomic_write,
    parse_json,
    read_bytes,
    read_npz,
    read_text,
    short_reason,
    zip_sizes,
)

FORMAT, VERSION = "racer-mlp", 2
NETWORK_FILE = "model.npz"
"""Where a run directory keeps a network (the EA's best)."""
TORCH_FILE = "model.pt"
"""Where a run directory keeps a TD3 / DDPG model (actor, critics, optimizers)."""
NETWORK_LIMIT = 160 * 2**20
"""The most bytes a network file (.npz) may hold, unpacked: the largest population racer
builds (mlp.MAX_VALUES float64, 160,000,000 bytes) and room for the rest."""
SAVE_LIMIT = 64 * 2**20
"""The most bytes an original-game save (.json) may hold (the game's are under 10 kB)."""
TORCH_LIMIT = 256 * 2**20
"""The most bytes a TD3 / DDPG model file (.pt) may hold, packed or unpacked: the largest
networks td3 builds (config.MAX_TD3_VALUES) take 240 MB with their targets and Adam's
moments; the default's, 75 kB."""


class ModelError(RacerError):
    """A file that is not a model racer can load."""


def save_network(path: str | os.PathLike[str], networks: MLPPopulation, generation: int,
                 params: CarParams) -> None:
    """Write networks (usually one) and the car they drive as our .npz, atomically."""
    arrays = {
        "format": np.array(FORMAT), "version": np.array(VERSION),
        "genomes": networks.genomes, "shape": np.array(networks.shape, dtype=np.int64),
        "biases": np.array(networks.biases), "hidden": np.array(networks.hidden),
        "car": car_record(params),
        "generation": np.array(generation, dtype=np.int64),
    }
    atomic_write(path, lambda temp: np.savez(temp, **arrays), suffix=".npz")


def load_network(path: str | os.PathLike[str]) -> tuple[MLPPopulation, CarParams]:
    """Our .npz or an original-game .json: the networks and the car they were trained on."""
    source = str(path)
    if Path(path).suffix.lower() == ".json":
        return load_original_save(path)
    arrays = read_npz(path, "a racer model file", ModelError, NETWORK_LIMIT)
    if str(arrays.get("format", "")) != FORMAT:
        raise ModelError(f"{source}: not a racer network file (no format '{FORMAT}')")
    try:
        shape = _layer_sizes(source, arrays["shape"])
        biases, hidden = bool(arrays["biases"]), str(arrays["hidden"])
        genomes = np.asarray(arrays["genomes"], dtype=np.float64)
        car = car_table(arrays["car"])
    except KeyError as error:
        raise ModelError(f"{source}: key {error.args[0]!r} missing") from None
    except (TypeError, ValueError) as error:
        raise ModelError(f"{source}: malformed ({short_reason(error)})") from None
    _check_network(source, shape, hidden)
    if genomes.ndim != 2 or genomes.shape[1] != genome_size(shape, biases):
        raise ModelError(f"{source}: genomes of shape {genomes.shape} do not fit a "
                         f"{'-'.join(map(str, shape))} network")
    if len(genomes) == 0:
        raise ModelError(f"{source}: holds no network (genomes of shape {genomes.shape}); "
                         "allowed: at least one")
    if not np.isfinite(genomes).all():
        raise ModelError(f"{source}: weights hold NaN or infinity; allowed: finite numbers")
    return MLPPopulation(genomes, shape, biases, hidden), _car(source, car)


def _layer_sizes(source: str, shape: np.ndarray) -> list[int]:
    """The ``shape`` array of a network file as layer sizes: whole numbers, not booleans."""
    if shape.ndim != 1 or shape.dtype.kind not in "iu":
        raise ModelError(f"{source}: shape {shape.tolist()!r}; allowed: a list of whole "
                         "numbers (layer sizes)")
    return [int(s) for s in shape]


def load_original_save(path: str | os.PathLike[str]) -> tuple[MLPPopulation, CarParams]:
    """The original game's JSON save: one network and its car settings."""
    source = str(path)
    text = read_text(path, "a saved network", ModelError, SAVE_LIMIT)
    try:
        data = parse_json(text)
    except JsonError as error:
        raise ModelError(f"{source}: not a JSON save ({error})") from None
    if not isinstance(data, dict) or "settings" not in data or "weights" not in data:
        raise ModelError(f"{source}: an original-game save needs keys 'settings' and 'weights'")
    settings, weights = data["settings"], data["weights"]
    if not isinstance(settings, dict) or not isinstance(weights, list):
        raise ModelError(f"{source}: 'settings' must be an object and 'weights' a list")
    shape = settings.get("shape")
    if not isinstance(shape, list) or not all(isinstance(s, int) and not isinstance(s, bool)
                                              for s in shape):
        shown = repr(shape) if len(repr(shape)) <= 60 else repr(shape)[:56] + " ..."
        raise ModelError(f"{source}: settings.shape = {shown[:60]}; allowed: a list of "
                         "whole numbers (layer sizes)")
    _check_network(source, shape, "linear")
    if len(weights) != len(shape) - 1:
        raise ModelError(f"{source}: {len(weights)} weight matrices for shape {shape}")
    parts = []
    for layer, (w, n_in, n_out) in enumerate(zip(weights, shape[:-1], shape[1:], strict=True)):
        try:
            matrix = np.array(w, dtype=np.float64)
        except (TypeError, ValueError):
            matrix = np.zeros(0)
        if matrix.shape != (n_in, n_out) or not np.isfinite(matrix).all():
            raise ModelError(f"{source}: weights[{layer}] must be {n_in} rows of {n_out} "
                             "finite numbers")
        parts.append(matrix.ravel())
    car = {k: settings[k] for k in NAMES if k in settings}
    for key, value in car.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ModelError(f"{source}: settings.{key} = {value!r}; allowed: a number")
    genome = np.concatenate(parts)[None, :]
    return MLPPopulation(genome, shape, False, "linear"), _car(source, car)


def _check_network(source: str, shape: list[int], hidden: str) -> None:
    """ModelError unless ``shape`` is a network racer builds: 6 inputs, 2 outputs, at most
    MAX_LAYERS layers and MAX_VALUES parameters (mlp.too_big), checked before anything is
    allocated."""
    if len(shape) > MAX_LAYERS:
        raise ModelError(f"{source}: a network of {len(shape):,} layers; allowed: at most "
                         f"{MAX_LAYERS}, input and output included")
    if len(shape) < 2 or shape[0] != 6 or shape[-1] != 2 or min(shape) < 1:
        raise ModelError(f"{source}: network shape {shape}; allowed: 6 inputs, 2 outputs")
    problem = too_big(1, shape, False)
    if problem is not None:
        raise ModelError(f"{source}: network shape {shape}: {problem}")
    if hidden not in HIDDEN:
        raise ModelError(f"{source}: hidden activation {hidden!r}; allowed: {', '.join(HIDDEN)}")


def _car(source: str, values: dict) -> CarParams:
    try:
        return CarParams.from_dict(values, "car")
    except ConfigError as error:
        raise ModelError(f"{source}: {error}") from None


def check_torch_file(path: str | os.PathLike[str]) -> bytes:
    """The bytes of a TD3 model file, once they are a whole zip archive (the container
    torch.save writes) of at most TORCH_LIMIT bytes packed and unpacked; else ModelError
    naming the file: an empty file, a raw pickle, a zip bomb, a truncated or damaged file
    never reaches torch.load. The sizes come from the zip's directory, before any entry is
    unpacked."""
    import io
    import zipfile
    import zlib

    raw = read_bytes(path, "a model file", ModelError, TORCH_LIMIT)
    if not raw.startswith(b"PK"):
        why = ("an empty file, 0 bytes" if not raw
               else f"a raw Python pickle; {NO_PICKLES}" if raw.startswith(b"\x80")
               else "not a zip archive, the format torch.save writes")
        raise ModelError(f"{path}: not a racer TD3 model ({why})")
    try:
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            too_much = zip_sizes(archive, len(raw), TORCH_LIMIT)
            if too_much is not None:
                raise ModelError(f"{path}: not a racer TD3 model: {too_much}")
            damaged = archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, RuntimeError,
            NotImplementedError, zlib.error) as error:
        raise ModelError(f"{path}: not a racer TD3 model: truncated or damaged "
                         f"({short_reason(error)})") from None
    if damaged is not None:
        raise ModelError(f"{path}: not a racer TD3 model: truncated or damaged (entry "
                         f"{damaged} fails its checksum)")
    return raw
