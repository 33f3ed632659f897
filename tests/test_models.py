"""Model files: ours round-trip, the original game's saves load and drive, bad files fail
with one line naming the file."""

import json

import numpy as np
import pytest

from racer.agents.mlp import MLPPopulation
from racer.agents.models import ModelError, load_network, save_network
from racer.agents.network import NetworkBrain
from racer.agents.registry import model_path
from racer.car import CarParams
from racer.track import generate_track
from racer.world import World


def original_save(tmp_path, shape=(6, 4, 3, 2), **settings):
    rng = np.random.default_rng(0)
    weights = [rng.uniform(-1, 1, (a, b)).tolist() for a, b in
               zip(shape[:-1], shape[1:], strict=True)]
    data = {"settings": {"name": "test", "acceleration": 2, "max_speed": 35,
                         "rotation_speed": 3.5, "shape": list(shape), "max_score": 77,
                         "gen_count": 24, "friction": 0.95, **settings},
            "weights": weights}
    path = tmp_path / "save.json"
    path.write_text(json.dumps(data))
    return path, weights


def test_an_original_game_save_loads_with_its_car_and_computes_as_the_game_did(tmp_path):
    path, weights = original_save(tmp_path)
    networks, params = load_network(path)
    assert params == CarParams(acceleration=2.0, friction=0.95, max_speed=35.0,
                               rotation_speed=3.5)
    x = np.random.default_rng(1).random((1, 6))
    h = x[0]
    for w in weights:  # the game: plain dot products, a sigmoid at the end
        h = h @ np.array(w)
    expected = 1 / (1 + np.exp(-h))
    np.testing.assert_allclose(networks.forward(x)[0], expected, atol=1e-12)


def test_an_original_game_save_drives(tmp_path):
    networks, params = load_network(original_save(tmp_path)[0])
    driver = NetworkBrain(networks, params, n_cars=3)
    world = World(generate_track(1), 3, params)
    for _ in range(50):
        world.step(driver.act(world.observe()))
    assert world.tick == 50 and (world.x != world.track.spawn[0]).any()


def test_our_network_file_round_trips(tmp_path):
    networks = MLPPopulation.random(np.random.default_rng(0), 1, (6, 8, 2), biases=True,
                                    hidden="tanh")
    params = CarParams(max_speed=25.0)
    save_network(tmp_path / "model.npz", networks, 12, params)
    loaded, loaded_params = load_network(tmp_path / "model.npz")
    assert np.array_equal(loaded.genomes, networks.genomes) and loaded_params == params
    assert (loaded.shape, loaded.biases, loaded.hidden) == ((6, 8, 2), True, "tanh")
    assert model_path(tmp_path) == tmp_path / "model.npz"
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # no temp file left


@pytest.mark.parametrize("make,needle", [
    (lambda p: p.write_bytes(b"PK\x03\x04 truncated"), "not a racer model file"),
    (lambda p: p.write_text("hello"), "not a racer model file"),
    (lambda p: np.savez(p, weights=np.zeros(3)), "not a racer network file"),
])
def test_a_file_that_is_not_a_model_names_the_file(tmp_path, make, needle):
    path = tmp_path / "model.npz"
    make(path)
    with pytest.raises(ModelError, match=needle) as error:
        load_network(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_a_truncated_model_file_names_the_file(tmp_path):
    path = tmp_path / "model.npz"
    save_network(path, MLPPopulation.random(np.random.default_rng(0), 1), 0, CarParams())
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ModelError, match="model.npz"):
        load_network(path)


@pytest.mark.parametrize("change,needle", [
    ({"weights": [[1, 2]]}, "weight matrices"),
    ({"settings": {"shape": [5, 2]}, "weights": [[[0, 0]] * 5]}, "6 inputs"),
    ({"settings": {"shape": [6, 2], "max_speed": 500}, "weights": [[[0, 0]] * 6]}, "max_speed"),
    ({"settings": {"shape": [6, 2]}, "weights": [[[0, 0, 0]] * 6]}, "6 rows of 2"),
])
def test_a_bad_original_save_names_the_file_and_the_fault(tmp_path, change, needle):
    path, _ = original_save(tmp_path)
    data = json.loads(path.read_text())
    for key, value in change.items():
        data[key] = {**data[key], **value} if isinstance(value, dict) else value
    path.write_text(json.dumps(data))
    with pytest.raises(ModelError, match=needle) as error:
        load_network(path)
    assert "save.json" in str(error.value)


def test_a_directory_without_a_model_is_not_a_run(tmp_path):
    with pytest.raises(ModelError, match="not a run directory"):
        model_path(tmp_path)


DATA = __import__("pathlib").Path(__file__).parent / "data"
OLD_CAR = CarParams(acceleration=2.0, friction=0.9, max_speed=35.0, rotation_speed=3.5)
"""The car of tests/data/model_v1.*, files written before the car was a table of names."""


def test_a_network_file_of_version_1_loads_with_its_car_by_position():
    networks, car = load_network(DATA / "model_v1.npz")
    assert car == OLD_CAR and networks.shape == (6, 4, 4, 2)
    obs = np.full((1, 6), 0.5, dtype=np.float32)
    assert np.isfinite(networks.act(obs)).all()


def test_a_td3_model_of_version_1_loads_with_its_car_by_position():
    from racer.agents.td3 import load_actor

    actor, car = load_actor(DATA / "model_v1.pt")
    assert car == OLD_CAR


def test_model_files_store_the_car_as_a_table_of_names(tmp_path):
    import torch

    from racer.agents.td3 import TD3Brain
    from racer.config import TD3Config

    networks = MLPPopulation.random(np.random.default_rng(0), 1)
    save_network(tmp_path / "model.npz", networks, 0, OLD_CAR)
    with np.load(tmp_path / "model.npz", allow_pickle=False) as data:
        record = data["car"]
    assert record.dtype.names == ("acceleration", "friction", "max_speed", "rotation_speed")
    assert float(record["max_speed"]) == 35.0
    assert load_network(tmp_path / "model.npz")[1] == OLD_CAR

    TD3Brain(TD3Config(actor_hidden=(4,), critic_hidden=(4,)), 0, OLD_CAR).save(
        tmp_path / "model.pt")
    payload = torch.load(tmp_path / "model.pt", weights_only=True)
    assert payload["car"] == {"acceleration": 2.0, "friction": 0.9, "max_speed": 35.0,
                              "rotation_speed": 3.5}
