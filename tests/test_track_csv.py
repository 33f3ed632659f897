"""Gate CSVs, the original game's track format (racer/track/formats.py, Track.from_gates_csv):
what loads, what a bad file gets, and the tracks whose straight tile holds a single gate,
768 px from the next, that the original game races and racer must too."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.agents.pursuit import PursuitController
from racer.car.params import CHECKPOINT_RADIUS
from racer.cli import main
from racer.errors import TrackError
from racer.track import HALF_WIDTH, TILE, Track, generate_track
from racer.track import validate as v
from racer.world import World

# ----------------------------------------------------------------- helpers


def rectangle_gates(width: float = 1600.0, height: float = 1000.0, step: float = 200.0):
    """A hand-made loop: gates every `step` px round a rectangle, counter-clockwise, the left
    wall inside; at the corners the gate lies along the bisector. Returns (K, 2, 2) px."""
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    centre = []
    for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1], strict=True):
        n = round(math.hypot(x1 - x0, y1 - y0) / step)
        for i in range(n):
            centre.append((x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n))
    c = np.array(centre) + 500.0
    prev = c - np.roll(c, 1, axis=0)
    nxt = np.roll(c, -1, axis=0) - c
    tangent = prev / np.linalg.norm(prev, axis=1, keepdims=True) + nxt / np.linalg.norm(
        nxt, axis=1, keepdims=True
    )
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    return np.stack([c + HALF_WIDTH * normal, c - HALF_WIDTH * normal], axis=1)


def write_csv(path: Path, gates: np.ndarray, header: bool = True) -> Path:
    lines = ["x_left,y_left,x_right,y_right"] if header else []
    for (xl, yl), (xr, yr) in gates.tolist():
        lines.append(f"{xl!r},{yl!r},{xr!r},{yr!r}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


TILES = ("straight", "straight", "curve", "curve", "straight", "straight", "curve", "curve")
"""A tile loop of the original's kind: 4 x 2 tiles of 768 px, a stadium run counter-clockwise
from the bottom-left straight; each curve tile a quarter circle of radius 384 px."""
STRAIGHTS = [i for i, kind in enumerate(TILES) if kind == "straight"]


def _centre(s: float) -> tuple[np.ndarray, np.ndarray]:
    """The loop's centre line at arc length s px (0 <= s < lap): (point, unit tangent). Two
    straights of 2 tiles at y = 384 and 1,152 px, two half circles round (768, 768) and
    (2,304, 768) px."""
    r, straight, bend = TILE / 2, 2 * TILE, math.pi * TILE / 2
    for y, heading, centre in ((r, 1.0, (3 * TILE, TILE)), (TILE + r, -1.0, (TILE, TILE))):
        if s < straight:
            x0 = TILE if heading > 0 else 3 * TILE
            return np.array([x0 + heading * s, y]), np.array([heading, 0.0])
        s -= straight
        if s < bend:
            a = -heading * math.pi / 2 + s / r
            u = np.array([math.cos(a), math.sin(a)])
            return np.array(centre) + r * u, np.array([-u[1], u[0]])
        s -= bend
    raise ValueError(f"{s} px past the lap")


def tile_loop_gates(single: int | None = None, start_tile: int = 0) -> np.ndarray:
    """(K, 2, 2) gates of the TILES loop, about 192 px apart as the original's: 4 a straight
    tile, 3 a curve, the first on the tile's entry edge. Tile ``single`` (a straight) holds
    that edge gate only, 768 px from the next; the gates begin at tile ``start_tile``'s
    entry edge (``single + 1``: the long gap runs from the last gate to the first)."""
    lengths = [TILE if kind == "straight" else math.pi * TILE / 4 for kind in TILES]
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    order = [(start_tile + k) % len(TILES) for k in range(len(TILES))]
    gates = []
    for i in order:
        count = 1 if i == single else (4 if TILES[i] == "straight" else 3)
        for j in range(count):
            point, (tx, ty) = _centre(edges[i] + lengths[i] * j / count)
            normal = np.array([-ty, tx])  # the driver's left
            gates.append([point + HALF_WIDTH * normal, point - HALF_WIDTH * normal])
    return np.array(gates)


def gaps(track: Track) -> np.ndarray:
    """(K,) px from checkpoint i to checkpoint i + 1 (the last: to the first)."""
    cp = track.checkpoints
    return np.hypot(*(np.roll(cp, -1, axis=0) - cp).T)


def refused(capsys, path: Path, *needles: str) -> str:
    """``racer eval --brain pursuit --track path``: exit status 2, one line on stderr naming
    the file and holding every needle, no warning; returns the line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(["eval", "--brain", "pursuit", "--tracks", "1", "--track", str(path)])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert not caught, [str(w.message) for w in caught]
    for needle in (str(path), *needles):
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


# ----------------------------------------------------------------- CSV files


def test_header_is_only_allowed_on_the_first_row(tmp_path):
    path = write_csv(tmp_path / "two.csv", rectangle_gates())
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "x,y,x,y", *lines[1:]]))
    with pytest.raises(TrackError, match=r"two\.csv: row 2: 'x' is not a number"):
        Track.from_gates_csv(path)


def test_gates_csv_rectangle_loads(tmp_path):
    gates = rectangle_gates()
    path = tmp_path / "rect.csv"
    lines = ["x_left,y_left,x_right,y_right"]
    for i, ((xl, yl), (xr, yr)) in enumerate(gates.tolist()):
        lines.append(f"{xl!r}, {yl!r}, {xr!r}, {yr!r}")
        if i == 4:
            lines.append("")  # blank lines are skipped
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    track = Track.from_gates_csv(path)
    assert len(track.checkpoints) == len(gates) == 26
    assert np.array_equal(track.gates, gates)
    assert np.array_equal(track.left, gates[:, 0]) and np.array_equal(track.right, gates[:, 1])
    assert np.allclose(track.checkpoints, gates.mean(axis=1))
    x, y, angle = track.spawn
    assert (x, y) == (500.0, 500.0) and angle == 0.0  # gate 0's midpoint, facing gate 1
    assert track.name == "rect" and track.seed is None and track.cells == ()
    assert track.lap_length == pytest.approx(2 * (1600 + 1000))
    assert Track.from_file(path).gates.tobytes() == track.gates.tobytes()


def test_gates_csv_of_a_generated_track_loads(tmp_path):
    track = generate_track(11)
    loaded = Track.from_gates_csv(write_csv(tmp_path / "gen.csv", track.gates, header=False))
    assert np.array_equal(loaded.gates, track.gates)
    assert loaded.spawn[:2] == track.spawn[:2]


def test_gates_csv_closed_by_repeating_the_first_gate_loads(tmp_path):
    gates = rectangle_gates()
    path = write_csv(tmp_path / "closed.csv", np.concatenate([gates, gates[:1]]))
    assert np.array_equal(Track.from_gates_csv(path).gates, gates)


def test_missing_file_names_the_file(tmp_path):
    for read in (Track.from_gates_csv, Track.load, Track.from_file):
        with pytest.raises(TrackError, match=r"nothere\.csv: no such file"):
            read(tmp_path / "nothere.csv")


def test_directory_names_the_file(tmp_path):
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    for read in (Track.from_gates_csv, Track.load, Track.from_file):
        with pytest.raises(TrackError, match=r"folder\.csv: is a directory"):
            read(folder)


@pytest.mark.parametrize("row, line, message", [
    (6, "1.0,2.0,oops,4.0", r"row 7: 'oops' is not a number"),
    (6, "1.0,2.0,3.0", r"row 7: expected 4 numbers x_left,y_left,x_right,y_right, got 3"),
    (3, "1.0,nan,3.0,4.0", r"row 4: values must be finite"),
])
def test_a_bad_row_names_the_file_and_the_row(tmp_path, row, line, message):
    path = write_csv(tmp_path / "bad.csv", rectangle_gates())
    lines = path.read_text().splitlines()
    lines[row] = line
    path.write_text("\n".join(lines))
    with pytest.raises(TrackError, match=r"bad\.csv: " + message):
        Track.from_gates_csv(path)


def test_crossing_walls_are_an_error(tmp_path):
    gates = rectangle_gates()
    gates[[3, 4]] = gates[[4, 3]]  # a bow-tie
    path = write_csv(tmp_path / "bowtie.csv", gates)
    with pytest.raises(TrackError, match=r"bowtie\.csv: walls cross each other near \("):
        Track.from_gates_csv(path)


def test_swapped_gate_sides_are_an_error(tmp_path):
    gates = rectangle_gates()
    gates[5] = gates[5, ::-1]  # left and right exchanged at one gate
    path = write_csv(tmp_path / "twist.csv", gates)
    with pytest.raises(TrackError, match=r"twist\.csv: walls cross"):
        Track.from_gates_csv(path)


def test_empty_csv_is_an_error(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("x_left,y_left,x_right,y_right\n\n", encoding="utf-8")
    with pytest.raises(TrackError, match=r"empty\.csv: no gate rows"):
        Track.from_gates_csv(path)


# ------------------------------------------- a straight tile with a single gate

# Where the 768 px gap falls: (the straight tile with one gate, the tile the gates begin at).
LONG_GAPS = {
    "mid-lap": (4, 0),          # between gates 14 and 15
    "last-to-first": (5, 6),    # the closing gap, where the original's tracks often have it
    "first-to-second": (0, 0),  # the spawn faces a checkpoint 768 px away
}


@pytest.mark.parametrize("where", LONG_GAPS)
def test_a_straight_tile_with_a_single_gate_loads(tmp_path, where):
    single, start = LONG_GAPS[where]
    gates = tile_loop_gates(single, start)
    track = Track.from_gates_csv(write_csv(tmp_path / "long.csv", gates))
    assert np.array_equal(track.gates, gates) and len(track.checkpoints) == 25
    gap = gaps(track)
    long = int(np.argmax(gap))
    assert gap[long] == pytest.approx(TILE)
    assert np.median(gap) < 200 and np.sort(gap)[-2] < 210  # one long gap, the rest usual
    assert long == {"mid-lap": 14, "last-to-first": 24, "first-to-second": 0}[where]
    for wall in (track.left, track.right):  # the walls join across it, straight
        a, b = wall[long], wall[(long + 1) % len(wall)]
        assert np.hypot(*(b - a)) == pytest.approx(TILE)
    assert v._first_wall_contact(track.walls, len(track.left)) is None


@settings(max_examples=40, deadline=None, database=None)
@given(st.sampled_from(STRAIGHTS), st.integers(0, len(TILES) - 1), st.booleans())
def test_the_long_gap_validates_wherever_the_gates_begin(single, start, reverse):
    gates = tile_loop_gates(single, start)
    if reverse:  # driven clockwise: the sides swap
        gates = gates[::-1, ::-1]
    Track(gates[:, 0], gates[:, 1], gates).validate()


@pytest.mark.parametrize("where", LONG_GAPS)
def test_pursuit_laps_a_track_with_a_long_gap_and_its_checkpoint_counts(where):
    gates = tile_loop_gates(*LONG_GAPS[where])
    track = Track(gates[:, 0], gates[:, 1], gates)
    k = len(track.checkpoints)
    after_gap = (int(np.argmax(gaps(track))) + 1) % k
    world, driver = World(track, 1), PursuitController(track)
    near = []  # at each point scored: the checkpoints within reach of the car
    while not (result := world.step(driver.act_world(world))).done:
        if result.gained[0]:
            d = np.hypot(*(track.checkpoints - (world.x[0], world.y[0])).T)
            near.append(set(np.flatnonzero(d < CHECKPOINT_RADIUS).tolist()))
    assert world.alive[0] and world.score[0] == len(near) >= 2 * k
    # every point scored is the next checkpoint in order, the one after the gap included
    firsts = [j for j in range(k) if all((j + e) % k in n for e, n in enumerate(near))]
    assert firsts == [0], near[:3]  # the spawn's own checkpoint first, as the original counts
    reached = [(firsts[0] + e) % k for e in range(len(near))]
    assert reached.count(after_gap) >= 2  # once a lap, like any other


def test_racer_eval_races_a_track_whose_last_gate_is_768_px_from_the_first(tmp_path,
                                                                              capsys):
    path = write_csv(tmp_path / "long.csv", tile_loop_gates(*LONG_GAPS["last-to-first"]))
    code = main(["eval", "--brain", "pursuit", "--tracks", "1", "--track", str(path),
                 "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and result["lap_share"] == 1.0 and result["crash_share"] == 0.0


def test_the_spawn_checkpoint_of_an_original_csv_counts_on_the_first_tick(tmp_path):
    """The original game's car targets the checkpoint at its spawn first and reaches it at
    once: the same drive scores one more than a count that starts at the next gate."""
    track = Track.from_gates_csv(write_csv(tmp_path / "rect.csv", rectangle_gates()))
    world = World(track, 2)
    assert world.score.tolist() == [0, 0] and world.next_checkpoint.tolist() == [0, 0]
    result = world.step(np.array([[0.0, 0.0], [0.0, 1.0]]))  # one stands still
    assert result.gained.tolist() == [1, 1] and world.next_checkpoint.tolist() == [1, 1]


# ------------------------------------------------------ what cannot be raced


def _line() -> np.ndarray:
    """Gates along a straight road that never turns: not a loop."""
    x = np.arange(10) * 192.0
    return np.stack([np.stack([x, x * 0 + 96], 1), np.stack([x, x * 0 - 96], 1)], axis=1)


def _apart() -> np.ndarray:
    """Each gate's ends trace a loop of their own, 1,000 px apart: no road between them."""
    a = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    u = np.stack([np.cos(a), np.sin(a)], axis=1) * 200.0
    return np.stack([u, u + (1000.0, 0.0)], axis=1)


def _narrow_start() -> np.ndarray:
    gates = tile_loop_gates(*LONG_GAPS["last-to-first"])
    gates[0] = gates[0].mean(axis=0) + (gates[0] - gates[0].mean(axis=0)) * 40 / 192
    return gates


def _bow_tie() -> np.ndarray:
    gates = tile_loop_gates(*LONG_GAPS["last-to-first"])
    gates[[3, 4]] = gates[[4, 3]]
    return gates


UNRACEABLE = {  # name: (gates, what the one line says)
    "line": (_line, "walls cross each other near (1728, 96) (left wall segment 8 folds back"),
    "bow-tie": (_bow_tie, "walls cross each other near"),
    "apart": (_apart, "spawn (700, 0) is not on the road (between the walls)"),
    "narrow": (_narrow_start, "spawn (768, 1152) is 20.0 px from a wall; a car needs 30 px"),
    "two": (lambda: tile_loop_gates()[:2], "2 gates; allowed: at least 3"),
    "one": (lambda: tile_loop_gates()[:1], "1 gate; allowed: at least 3"),
}


@pytest.mark.parametrize("name", UNRACEABLE)
def test_a_gate_csv_that_cannot_be_raced_is_refused_in_one_line(tmp_path, capsys, name):
    gates, needle = UNRACEABLE[name]
    refused(capsys, write_csv(tmp_path / f"{name}.csv", gates()), needle)


def test_three_gates_closing_by_repeating_the_first_are_two(tmp_path):
    gates = tile_loop_gates()[[0, 9, 0]]
    with pytest.raises(TrackError, match=r"3\.csv: 2 gates; allowed: at least 3"):
        Track.from_gates_csv(write_csv(tmp_path / "3.csv", gates))
