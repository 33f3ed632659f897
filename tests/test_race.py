"""`racer race`: saved models of every kind and the pursuit driver, one car each on one
track, each with its own car; results per car (position, laps, best lap, finish)."""

import json
from pathlib import Path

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
    assert out["track_seed"] == 3 and out["laps"] == 1 and out["grace_s"] == 10
    results = out["results"]
    assert [r["position"] for r in results] == [1, 2, 3]
    assert {r["name"] for r in results} == {"EA g3 s0", "TD3 e3 s0", "pursuit"}
    winner = results[0]["finish_s"]  # the others neither finish nor all crash: the grace
    assert out["duration_s"] <= winner + 10 + 1e-9
    assert all(set(r) == RESULT_KEYS for r in results)
    first = results[0]
    assert first["name"] == "pursuit" and first["laps"] == 1 and not first["crashed"]
    assert first["finish_s"] is not None and first["best_lap"] == pytest.approx(first["finish_s"])
    for r in results[1:]:  # barely trained: behind, by checkpoints
        assert r["checkpoints"] <= first["checkpoints"]
    assert out["time_limit_s"] == 45  # a lap's
    assert main(["race", models[0], models[1], "--pursuit", "--seed", "3", "--laps", "1",
                 "--time-limit", "4", "--headless", "--json"]) == 0
    cut = json.loads(capsys.readouterr().out)  # the limit cut it: no one finished
    assert cut["time_limit_s"] == cut["duration_s"] == 4
    assert [r["finish_s"] for r in cut["results"]] == [None] * 3
    assert [r["position"] for r in cut["results"]] == [1, 2, 3]
    checkpoints = [r["checkpoints"] for r in cut["results"]]  # ranked by checkpoints
    assert checkpoints == sorted(checkpoints, reverse=True) and checkpoints[0] > 1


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


def test_a_finished_car_is_parked_at_the_line_and_counts_no_more():
    lineup = Lineup([Entrant("p", PursuitBrain(1)), Entrant("q", StandStill())])
    race = HeadlessRace(lineup, generate_track(0), n_laps=1)
    while race.record.finished_at[0] < 0:
        race.step()
    world = race.world
    at_finish, where = int(world.score[0]), (float(world.x[0]), float(world.y[0]))
    assert world.speed[0] == 0 and not world.alive[0]  # parked on the tick it finished
    for _ in range(100):  # the other has not finished: the race goes on
        assert not race.step()
    assert (world.x[0], world.y[0]) == where and world.score[0] == at_finish
    first, second = race.record.results(world)
    assert first["checkpoints"] == at_finish and not first["crashed"]
    assert first["laps"] == 1 and at_finish == len(world.checkpoints) + 1
    board = race.record.standings(world)  # the leaderboard says what the results say
    assert [r["car"] for r in board] == [0, 1] and board[0]["finished"]
    assert [(r["rank"], r["name"], r["checkpoints"]) for r in board] == [
        (x["position"], x["name"], x["checkpoints"]) for x in (first, second)]
    assert not board[0]["crashed"] and board[0]["lap"] + 1 == 1  # its last lap, shown


def test_a_race_ends_its_grace_after_the_winner_when_a_car_stalls():
    lineup = Lineup([Entrant("p", PursuitBrain(1)), Entrant("q", StandStill())])
    race = HeadlessRace(lineup, generate_track(0), n_laps=1, grace_s=2.0)
    results = race.run()
    assert results[0]["finish_s"] is not None and results[1]["finish_s"] is None
    assert race.duration_s == pytest.approx(results[0]["finish_s"] + 2.0)
    assert race.world.tick < race.world.max_ticks  # not the time limit


def test_a_race_ends_when_every_car_has_finished():
    lineup = Lineup([Entrant(f"p{i}", PursuitBrain(1)) for i in range(3)])
    race = HeadlessRace(lineup, generate_track(2), n_laps=1, grace_s=30.0)
    results = race.run()
    assert race.duration_s == max(r["finish_s"] for r in results)


def test_a_race_ends_at_its_time_limit_when_told_one():
    lineup = Lineup([Entrant("q", StandStill())])
    race = HeadlessRace(lineup, generate_track(0), n_laps=1, max_ticks=200)
    race.run()
    assert race.duration_s == 5.0


def test_the_cli_s_grace_default_is_the_race_s():
    from racer.cli import race as cli
    from racer.config import RaceConfig
    from racer.race.race import GRACE_S, MAX_TIME_LIMIT_S, TIME_PER_LAP

    assert cli.GRACE_S == GRACE_S == RaceConfig().grace_s
    assert RaceConfig().time_limit_s == 3 * TIME_PER_LAP  # the window's race: 3 laps
    assert (cli.TIME_PER_LAP, cli.MAX_TIME_LIMIT_S) == (TIME_PER_LAP, MAX_TIME_LIMIT_S)
    RaceConfig(time_limit_s=MAX_TIME_LIMIT_S).check("config")  # the config's most, too
    with pytest.raises(RacerError):
        RaceConfig(time_limit_s=MAX_TIME_LIMIT_S + 1).check("config")


def race_json(capsys, *args) -> dict:
    assert main(["race", "--pursuit", "--seed", "2", "--laps", "1", "--headless", "--json",
                 *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_racer_race_time_limit_cuts_the_race_and_is_checked(capsys):
    out = race_json(capsys, "--time-limit", "5")
    (only,) = out["results"]
    assert out["time_limit_s"] == out["duration_s"] == 5 and only["finish_s"] is None
    assert main(["race", "--pursuit", "--seed", "2", "--laps", "1", "--time-limit", "5",
                 "--headless"]) == 0
    assert "its time limit, 5 s, cut it" in capsys.readouterr().out
    for bad in ("0", "-3", "nan", "inf", "3601"):
        assert main(["race", "--pursuit", "--time-limit", bad, "--headless"]) == 2
        err = capsys.readouterr().err
        assert f"--time-limit {bad}" in err and "from 1 to 3600" in err
        assert len(err.strip().splitlines()) == 1


def test_racer_race_takes_the_time_limit_and_grace_of_config_s_race_table(capsys, tmp_path):
    config = tmp_path / "race.toml"
    config.write_text("[race]\ntime_limit_s = 7\ngrace_s = 2\n")
    out = race_json(capsys, "--config", str(config))
    assert (out["time_limit_s"], out["grace_s"], out["duration_s"]) == (7, 2, 7)
    out = race_json(capsys, "--config", str(config), "--time-limit", "30", "--grace", "1")
    assert (out["time_limit_s"], out["grace_s"]) == (30, 1)  # the options come first
    assert out["results"][0]["finish_s"] == out["duration_s"] < 30  # it finished: over
    config.write_text("[race]\ntime_limit_s = 0\n")
    assert main(["race", "--pursuit", "--config", str(config), "--headless"]) == 2
    assert "race.time_limit_s" in capsys.readouterr().err


def test_racer_race_json_says_each_finish_and_the_race_s_duration(capsys):
    assert main(["race", "--pursuit", "--seed", "2", "--laps", "1", "--grace", "3",
                 "--headless", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (only,) = out["results"]
    assert out["grace_s"] == 3 and out["duration_s"] == only["finish_s"]  # all finished
    assert main(["race", "--pursuit", "--grace", "-1", "--headless"]) == 2
    assert "--grace -1" in capsys.readouterr().err


def test_park_stops_cars_where_they_are_and_a_world_of_parked_cars_is_done():
    from racer.world import World

    world = World(generate_track(0), 2)
    for _ in range(20):
        world.step(np.array([[0.0, 1.0], [0.0, 1.0]]))
    x, y, score = world.x.copy(), world.y.copy(), world.score.copy()
    world.park([0])
    assert world.speed[0] == 0 and not world.alive[0] and world.n_alive == 1
    result = world.step(np.array([[0.0, 1.0], [0.0, 1.0]]))
    moved = np.hypot(world.x - x, world.y - y)
    assert moved[0] == 0 and world.score[0] == score[0] and moved[1] > 5
    assert not result.done
    world.park(np.array([False, True]))
    assert world.step(np.zeros((2, 2))).done


def test_drivers_are_named_by_brain_generations_or_episodes_and_seed(models):
    from racer.race.lineup import model_name

    ea, td3_model, save = models
    assert model_name(ea) == "EA g3 s0"
    assert model_name(td3_model) == "TD3 e3 s0"  # a model file in a run directory
    assert model_name(save) == Path(save).stem  # an original-game save: its file


def test_a_lineup_may_leave_out_a_model_that_does_not_load(models, tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "model.npz").write_bytes(b"not a model")
    with pytest.raises(RacerError):
        make_lineup([models[0], str(broken)], pursuit=True)
    lineup = make_lineup([models[0], str(broken)], pursuit=True, skip_unreadable=True)
    assert lineup.names == ["EA g3 s0", "pursuit"]
    assert len(lineup.skipped) == 1 and lineup.skipped[0].startswith("broken: ")
