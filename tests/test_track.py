"""Tests for racer.track: grid loops, tile pieces, generated tracks, JSON files and the
Track constructor (gate CSVs: tests/test_track_csv.py)."""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from racer.errors import RacerError, TrackError
from racer.track import TILE, Track, all_loops, canonical_loop, generate_track
from racer.track.pieces import EDGES, SLOTS, make_piece, piece_table, port_point

SEEDS = st.integers(min_value=0, max_value=2**31 - 1)
MANY = settings(max_examples=1000, deadline=None, database=None)
SOME = settings(max_examples=200, deadline=None, database=None)
FILES = settings(
    max_examples=25,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


# ----------------------------------------------------------------- helpers


def arc_positions(track: Track) -> np.ndarray:
    """Where each checkpoint lies along the closed centre line, px from centerline[0]: found
    by projecting it onto the nearest centre-line segment (independent of how it was made)."""
    c = track.centerline
    a, b = c, np.roll(c, -1, axis=0)
    u = b - a
    seg = np.hypot(u[:, 0], u[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg)])[:-1]
    q = track.checkpoints
    w = q[:, None, :] - a[None]
    t = np.clip(np.sum(w * u[None], axis=2) / (seg * seg)[None], 0.0, 1.0)
    d = np.hypot(*np.moveaxis(w - t[..., None] * u[None], -1, 0))
    j = np.argmin(d, axis=1)
    rows = np.arange(len(q))
    assert d[rows, j].max() < 1e-6, "a checkpoint is not on the centre line"
    return (cum[j] + t[rows, j] * seg[j]) % track.lap_length


def signed_area(points: np.ndarray) -> float:
    """Shoelace area px^2 of a closed polygon (positive when counter-clockwise)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def assert_same(a: Track, b: Track) -> None:
    for attr in ("left", "right", "gates", "checkpoints", "walls", "centerline"):
        x, y = getattr(a, attr), getattr(b, attr)
        assert x.shape == y.shape and x.dtype == y.dtype
        assert x.tobytes() == y.tobytes(), attr
    assert a.spawn == b.spawn
    assert a.seed == b.seed and a.name == b.name and a.cells == b.cells
    assert a.lap_length == b.lap_length and a.bounds == b.bounds


# ------------------------------------------------------------------- loops


def test_there_are_exactly_71_loops_of_10_12_and_14_cells():
    loops = all_loops()
    assert len(loops) == 71
    assert Counter(len(loop) for loop in loops) == {10: 28, 12: 29, 14: 14}
    assert all_loops(10) is loops  # computed once
    assert len(set(loops)) == 71
    assert {canonical_loop(loop) for loop in loops} == set(loops)


@pytest.mark.parametrize("loop", all_loops())
def test_each_loop_is_a_simple_cycle_of_edge_adjacent_cells(loop):
    assert len(set(loop)) == len(loop)
    for col, row in loop:
        assert 0 <= col < 5 and 0 <= row < 3
    for (c0, r0), (c1, r1) in zip(loop, loop[1:] + loop[:1], strict=True):
        assert abs(c0 - c1) + abs(r0 - r1) == 1


def test_canonical_loop_ignores_rotation_and_direction():
    loop = all_loops()[17]
    assert canonical_loop(loop[5:] + loop[:5]) == loop
    assert canonical_loop(loop[::-1]) == loop


# ------------------------------------------------------------------ pieces


def test_every_piece_runs_from_its_entry_port_to_its_exit_port():
    table = piece_table()
    assert len(table) == 4 * 3 * 3 * 3
    for (e_in, s_in, e_out, s_out), piece in table.items():
        assert np.array_equal(piece.points[0], port_point(e_in, s_in))
        assert np.array_equal(piece.points[-1], port_point(e_out, s_out))
        assert np.allclose(np.linalg.norm(piece.tangents, axis=1), 1.0, atol=1e-12)
        inward = {"bottom": (0, 1), "top": (0, -1), "left": (1, 0), "right": (-1, 0)}
        assert np.array_equal(piece.tangents[0], inward[e_in])
        assert np.array_equal(piece.tangents[-1], -np.array(inward[e_out]))
        left, right = piece.walls()
        for wall in (left, right):  # the road stays inside its tile
            assert wall.min() >= 0.0 and wall.max() <= TILE


def test_piece_kinds_and_sampling():
    straight = make_piece("bottom", 1, "top", 1)
    assert straight.kind == "straight" and len(straight.points) == 3
    assert make_piece("left", 0, "right", 2).kind == "sbend"
    assert make_piece("bottom", 0, "left", 2).kind == "curve"
    for piece in piece_table().values():
        chord = np.diff(piece.points, axis=0)
        assert np.all(np.hypot(chord[:, 0], chord[:, 1]) > 1.0)  # no repeated samples
        heading = np.degrees(np.arctan2(piece.tangents[:, 1], piece.tangents[:, 0]))
        turn = np.abs((np.diff(heading) + 180.0) % 360.0 - 180.0)
        assert turn.max() <= 7.5 + 1e-9  # arcs every <= 7.5 degrees


def test_curve_uses_the_largest_arc_that_fits():
    # Enter the bottom edge at x = 128 heading up, leave the right edge at y = 640:
    # 128 + 640 >= 768, so no straight before an arc of radius 640 centred at (768, 0).
    piece = make_piece("bottom", 0, "right", 2)
    r = np.hypot(piece.points[:, 0] - TILE, piece.points[:, 1])
    assert np.allclose(r, 640.0)
    # x = 128, y = 128: an arc of radius 128 centred at (256, 0), then straight right.
    piece = make_piece("bottom", 0, "right", 0)
    on_arc = piece.points[:, 0] <= 256.0
    r = np.hypot(piece.points[on_arc, 0] - 256.0, piece.points[on_arc, 1])
    assert np.allclose(r, 128.0)
    assert np.all(piece.points[~on_arc, 1] == 128.0)


def test_neighbouring_tiles_agree_on_port_positions():
    for slot in range(3):
        right_edge = port_point("right", slot) + (0.0, 0.0)
        left_of_next = port_point("left", slot) + (TILE, 0.0)
        assert np.array_equal(right_edge, left_of_next)
        top_edge = port_point("top", slot)
        bottom_of_next = port_point("bottom", slot) + (0.0, TILE)
        assert np.array_equal(top_edge, bottom_of_next)
    assert SLOTS == (128.0, 384.0, 640.0) and EDGES[0] == "bottom"


# --------------------------------------------------------- generated tracks


@MANY
@given(seed=SEEDS)
def test_every_generated_track_is_valid_with_40_to_50_equally_spaced_checkpoints(seed):
    track = generate_track(seed)
    track.validate()
    k = len(track.checkpoints)
    assert 40 <= k <= 50
    assert track.gates.shape == (k, 2, 2)
    assert track.walls.shape == (2 * len(track.left), 2, 2)
    # Consecutive checkpoints are equally spaced along the centre line, from its start.
    s = arc_positions(track)
    assert s[0] == pytest.approx(0.0, abs=1e-6) or s[0] == pytest.approx(track.lap_length)
    gaps = np.diff(np.concatenate([s, [s[0] + track.lap_length]])) % track.lap_length
    assert np.allclose(gaps, track.lap_length / k, atol=1e-6)
    # The spawn is checkpoint 0, facing checkpoint 1.
    x, y, angle = track.spawn
    assert (x, y) == tuple(track.checkpoints[0]) == tuple(track.centerline[0])
    dx, dy = track.checkpoints[1] - track.checkpoints[0]
    assert angle == pytest.approx(math.degrees(math.atan2(dy, dx)))


@SOME
@given(seed=SEEDS)
def test_road_is_192_px_wide_with_left_on_the_drivers_left(seed):
    track = generate_track(seed)
    c, left, right = track.centerline, track.left, track.right
    assert np.allclose(np.hypot(*(c - left).T), 96.0, atol=1e-6, rtol=0)
    assert np.allclose(np.hypot(*(c - right).T), 96.0, atol=1e-6, rtol=0)
    ahead = np.roll(c, -1, axis=0) - c
    side = left - c
    assert np.all(ahead[:, 0] * side[:, 1] - ahead[:, 1] * side[:, 0] > 0)
    xmin, ymin, xmax, ymax = track.bounds
    assert 0 <= xmin and 0 <= ymin and xmax <= 5 * TILE and ymax <= 3 * TILE
    # The tile cells in driving order form one of the 71 loops.
    assert canonical_loop(track.cells) in set(all_loops())


def test_arrays_are_float64_and_read_only():
    track = generate_track(3)
    for arr in (track.left, track.right, track.gates, track.checkpoints, track.walls):
        assert arr.dtype == np.float64 and not arr.flags.writeable
    assert track.checkpoints is track.checkpoints and track.walls is track.walls
    with pytest.raises(ValueError):
        track.left[0, 0] = 1.0


def test_same_seed_gives_the_same_track():
    for seed in (0, 1, 12345, 2**31 - 1):
        assert_same(generate_track(seed), generate_track(seed))


def test_different_seeds_usually_give_different_tracks():
    keys = {generate_track(seed).left.tobytes() for seed in range(100)}
    assert len(keys) >= 95


def test_both_directions_of_travel_occur():
    signs = Counter(np.sign(signed_area(generate_track(s).centerline)) for s in range(200))
    assert signs[1.0] > 50 and signs[-1.0] > 50


def test_all_71_loops_come_up():
    seen = {canonical_loop(generate_track(seed).cells) for seed in range(3000)}
    assert seen == set(all_loops())


def test_start_is_on_a_straight_when_the_loop_has_one():
    # Checkpoint 0 sits in the middle of a straight piece: the road runs straight along the
    # spawn heading for half a tile either way, and the heading is a multiple of 90 degrees.
    straight_starts = 0
    for seed in range(100):
        track = generate_track(seed)
        x, y, angle = track.spawn
        if angle % 90.0 == 0.0:
            straight_starts += 1
            d = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
            for pt in (track.centerline[1], track.centerline[-1]):
                off = pt - (x, y)
                assert abs(off[0] * d[1] - off[1] * d[0]) < 1e-6
    assert straight_starts > 50


def test_generate_track_rejects_bad_seeds():
    with pytest.raises(ValueError):
        generate_track(-1)


# ---------------------------------------------------------------- JSON files


@FILES
@given(seed=SEEDS)
def test_json_round_trip_is_exact(tmp_path, seed):
    track = generate_track(seed)
    path = tmp_path / f"track-{seed}.json"
    track.save(path)
    loaded = Track.load(path)
    assert_same(track, loaded)
    assert Track.from_file(str(path)).gates.tobytes() == track.gates.tobytes()
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["format"] == "racer-track" and data["version"] == 1
    assert set(data) == {
        "format", "version", "name", "seed", "left", "right", "gates", "spawn", "cells"
    }


def test_save_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "a.json"
    generate_track(1).save(path)
    assert os.listdir(tmp_path) == ["a.json"]
    before = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(TrackError, match="a.json"):
        generate_track(2).save(path)
    assert os.listdir(tmp_path) == ["a.json"]  # no temporary file left behind
    assert path.read_bytes() == before  # the old file untouched


def test_save_to_a_missing_directory_names_the_file(tmp_path):
    with pytest.raises(TrackError, match="b.json"):
        generate_track(1).save(tmp_path / "missing" / "b.json")


def track_dict(seed: int = 7) -> dict:
    return generate_track(seed).to_json_dict()


def write_json(path: Path, data) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_missing_key_names_the_file_and_the_key(tmp_path):
    data = track_dict()
    del data["gates"]
    path = write_json(tmp_path / "nogates.json", data)
    with pytest.raises(TrackError, match=r"nogates\.json: key 'gates' missing"):
        Track.load(path)


@pytest.mark.parametrize(
    "key, value",
    [
        ("left", "not a list"),
        ("right", [[1.0, 2.0, 3.0]]),
        ("gates", [[[0, 0], [1, "x"]]]),
        ("spawn", [1.0, 2.0]),
        ("seed", 1.5),
        ("name", 3),
        ("cells", [[1, 2, 3]]),
        ("format", "something-else"),
        ("version", 2),
    ],
)
def test_wrong_types_name_the_file_and_the_key(tmp_path, key, value):
    data = track_dict()
    data[key] = value
    path = write_json(tmp_path / "bad.json", data)
    with pytest.raises(TrackError, match=rf"bad\.json: key '{key}'"):
        Track.load(path)


def test_bad_json_names_the_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "racer-track", "left": [', encoding="utf-8")
    with pytest.raises(TrackError, match=r"broken\.json: not valid JSON"):
        Track.load(path)
    path.write_text("[1, 2, 3]", encoding="utf-8")
    with pytest.raises(TrackError, match=r"broken\.json"):
        Track.load(path)


def test_non_utf8_file_names_the_file(tmp_path):
    path = tmp_path / "latin.json"
    path.write_bytes(b'{"name": "caf\xe9"}')
    with pytest.raises(TrackError, match=r"latin\.json: not UTF-8"):
        Track.from_file(path)


def test_checkpoint_off_the_road_is_an_error(tmp_path):
    data = track_dict()
    data["gates"][5] = [[-5000.0, -5000.0], [-4900.0, -5000.0]]
    path = write_json(tmp_path / "offroad.json", data)
    with pytest.raises(TrackError, match=r"offroad\.json: checkpoint 5 .* not on the road"):
        Track.load(path)


def test_spawn_near_a_wall_is_an_error(tmp_path):
    data = track_dict()
    track = generate_track(7)
    inward = track.centerline[0] - track.left[0]
    x, y = track.left[0] + inward * (10.0 / 96.0)
    data["spawn"] = [float(x), float(y), 0.0]
    path = write_json(tmp_path / "spawn.json", data)
    with pytest.raises(TrackError, match=r"spawn\.json: spawn .* 10\.0 px from a wall"):
        Track.load(path)


def test_constructor_rejects_non_finite_and_too_small_tracks():
    track = generate_track(7)
    left = np.array(track.left)
    left[3, 0] = np.nan
    with pytest.raises(TrackError, match="^src: left wall holds a non-finite"):
        Track(left, track.right, track.gates, source="src")
    with pytest.raises(TrackError, match="^track: the road needs at least 3 cross-sections"):
        Track(track.left[:2], track.right[:2], track.gates)
    with pytest.raises(TrackError, match="^track: the track needs at least 2 gates, got 1"):
        Track(track.left, track.right, track.gates[:1])
    with pytest.raises(TrackError, match="^track: the track needs at least 2 gates, got 0"):
        Track(track.left, track.right, track.gates[:0])
    with pytest.raises(TrackError, match="right wall must have the left wall's shape"):
        Track(track.left, track.right[:-1], track.gates)
    with pytest.raises(TrackError, match=r"left wall must have shape \(P, 2\)"):
        Track(track.left.ravel(), track.right.ravel(), track.gates)
    with pytest.raises(TrackError, match=r"gates must have shape \(K, 2, 2\)"):
        Track(track.left, track.right, track.checkpoints)
    with pytest.raises(TrackError, match="gates must be an array of numbers"):
        Track(track.left, track.right, [[[0, 0], [1, 1]], [[0, 0]]])
    for spawn in ((1.0, 2.0), (1.0, math.inf, 0.0), "abc", ("x", 0.0, 0.0)):
        with pytest.raises(TrackError, match="^track: spawn must be 3 finite numbers"):
            Track(track.left, track.right, track.gates, spawn)


def test_a_bad_file_names_the_file_in_constructor_errors(tmp_path):
    data = track_dict()
    data["left"] = data["left"][:-1]
    path = write_json(tmp_path / "short.json", data)
    with pytest.raises(TrackError, match=r"short\.json: right wall must have the left wall's"):
        Track.load(path)
    data = track_dict()
    data["spawn"] = [0.0, float("nan"), 0.0]  # json.dumps writes NaN, json.loads reads it
    path = write_json(tmp_path / "nan.json", data)
    with pytest.raises(TrackError, match=r"nan\.json: spawn must be 3 finite numbers"):
        Track.load(path)


def test_track_error_is_a_racer_error():
    assert issubclass(TrackError, RacerError)
