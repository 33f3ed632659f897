"""`racer race`: saved models of every kind and the pursuit driver, one car each on one
track, each with its own car; results per car (position, laps, best lap, finish)."""

import json

import numpy as np
import pytest
from test_models import original_save

from racer.agents.pursuit import PursuitBrain
from racer.car import CarParams
from racer.cli import main
from racer.errors import RacerError
from racer.race.lineup import Entrant, Lineup, unique_names
from racer.race.lineup import lineup as make_lineup
from racer.race.race import HeadlessRace
from racer.track import generate_track

RESULT_KEYS = {"position", "name", "checkpoints", "laps", "best_lap", "finish_s", "crashed"}


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """An EA run directory, a TD3 run's best.pt, and an original-game save with its car."""
    root = tmp_path_factory.mktemp("models")
    ea, td3 = root / "ea-run", root / "td3-run"
    assert main(["train", "--generations", "3", "--out", str(ea), "--quiet"]) == 0
    assert main(["train", "--brain", "td3", "--episodes", "3", "--out", str(td3),
                 "--quiet"]) == 0
    save, _ = original_save(root)
    return [str(ea), str(td3 / "model.pt"), str(save)]


def test_race_headless_json_ranks_two_saved_models_and_the_pursuit_driver(models, capsys):
    assert main(["race", models[0], models[1], "--pursuit", "--seed", "3", "--laps", "1",
                 "--headless", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["track_seed"] == 3 and out["laps"] == 1
    results = out["results"]
    assert [r["position"] for r in results] == [1, 2, 3]
    assert {r["name"] for r in results} == {"ea-run", "model", "pursuit"}
    assert all(set(r) == RESULT_KEYS for r in results)
    first = results[0]
    assert first["name"] == "pursuit" and first["laps"] == 1 and not first["crashed"]
    assert first["finish_s"] is not None and first["best_lap"] == pytest.approx(first["finish_s"])
    for r in results[1:]:  # barely trained: behind, by checkpoints
        assert r["checkpoints"] <= first["checkpoints"]


def test_each_car_drives_with_its_own_dynamics(models):
    lineup = make_lineup([models[2]], pursuit=True)
    race = HeadlessRace(lineup, generate_track(1), n_laps=1)
    params = race.world.params
    saved = CarParams(acceleration=2.0, friction=0.95, max_speed=35.0, rotation_speed=3.5)
    assert lineup.params == [saved, CarParams()]
    assert not np.array_equal(params[:, 0], params[:, 1])  # one column per car


def test_the_pursuit_driver_drives_its_own_car_among_others():
    """A driver that reads the world answers for every car: its own row is taken."""
    alone = HeadlessRace(Lineup([Entrant("p", PursuitBrain(1))]), generate_track(2), n_laps=1).run()
    pack = HeadlessRace(Lineup([Entrant(f"p{i}", PursuitBrain(1)) for i in range(3)]),
                generate_track(2), n_laps=1).run()
    assert {r["finish_s"] for r in pack} == {alone[0]["finish_s"]}  # the same drive, thrice
    assert [r["position"] for r in pack] == [1, 2, 3]


def test_positions_finished_first_then_by_checkpoints():
    lineup = Lineup([Entrant("p", PursuitBrain(1)), Entrant("slow", StandStill())])
    results = HeadlessRace(lineup, generate_track(0), n_laps=1).run()
    assert [r["name"] for r in results] == ["p", "slow"]
    assert results[1]["finish_s"] is None and results[1]["laps"] == 0
    assert results[1]["checkpoints"] == 1  # the spawn's, on the first tick


class StandStill(PursuitBrain):
    def act(self, obs):
        return np.zeros((len(obs), 2))


def test_names_repeat_with_a_number():
    assert unique_names(["best", "best", "pursuit", "best"]) == [
        "best", "best (2)", "pursuit", "best (3)"]


def test_bad_race_input_is_one_line(capsys, tmp_path):
    assert main(["race", "--headless"]) == 2
    assert "needs at least one driver" in capsys.readouterr().err
    assert main(["race", "--pursuit", "--human", "--headless"]) == 2
    assert "--human drives with the window" in capsys.readouterr().err
    assert main(["race", "--pursuit", "--laps", "0", "--headless"]) == 2
    assert "--laps 0" in capsys.readouterr().err
    assert main(["race", str(tmp_path / "nothing"), "--headless"]) == 2
    assert "nothing" in capsys.readouterr().err
    with pytest.raises(RacerError):
        HeadlessRace(Lineup([Entrant("p", PursuitBrain(1))]), generate_track(0), n_laps=0)


def test_a_finished_car_s_result_is_what_it_had_when_it_finished():
    lineup = Lineup([Entrant("p", PursuitBrain(1)), Entrant("q", StandStill())])
    race = HeadlessRace(lineup, generate_track(0), n_laps=1)
    while race.record.finished_at[0] < 0:
        race.step()
    at_finish = int(race.world.score[0])
    for _ in range(100):  # it drives on; the other has not finished
        race.step()
    first = race.record.results(race.world)[0]
    assert race.world.score[0] > at_finish and first["checkpoints"] == at_finish
    assert first["laps"] == 1 and at_finish == len(race.world.checkpoints) + 1
