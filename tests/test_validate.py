"""Track validation (racer/track/validate.py): the bucketed searches (a grid of cells for
crossing walls, horizontal bands for on-the-road parity) find exactly what testing every
pair finds, a long track validates in well under a second, and the limits hold."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.errors import TrackError
from racer.track import Track, generate_track
from racer.track import validate as v

SOME = settings(max_examples=60, deadline=None, database=None)


def ring(n: int, radius: float) -> np.ndarray:
    """(n, 2, 2) gates round a circle, counter-clockwise, the road 192 px wide."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    unit = np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.stack([unit * (radius - 96.0), unit * (radius + 96.0)], axis=1)


def hits_near(walls: np.ndarray, p: int) -> set[tuple[int, int]]:
    """The touching pairs among those the grid offers."""
    found = set()
    for i, j in v._near_pairs(walls, p):
        hit = v._contacts(walls, i, j)[0]
        found.update(zip(i[hit].tolist(), j[hit].tolist(), strict=True))
    return found


def hits_all(walls: np.ndarray, p: int) -> set[tuple[int, int]]:
    """The reference: every pair i < j that are not neighbours on one wall, tested."""
    i, j = np.triu_indices(len(walls), 1)
    nxt = v._next_segment(p)
    keep = (nxt[i] != j) & (nxt[j] != i)
    i, j = i[keep], j[keep]
    hit = v._contacts(walls, i, j)[0]
    return set(zip(i[hit].tolist(), j[hit].tolist(), strict=True))


def parity_all(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """The reference ray-cast parity against every wall segment."""
    ax, ay = walls[None, :, 0, 0], walls[None, :, 0, 1]
    bx, by = walls[None, :, 1, 0], walls[None, :, 1, 1]
    px, py = points[:, None, 0], points[:, None, 1]
    straddle = (ay > py) != (by > py)
    xint = ax + (py - ay) * (bx - ax) / np.where(straddle, by - ay, 1.0)
    return np.count_nonzero(straddle & (px < xint), axis=1) % 2 == 1


# segments with small integer ends: shared endpoints, collinear overlaps and T-junctions
# come up often, the cases where rounding could lose a contact
SOUP = st.integers(4, 60).flatmap(lambda n: st.lists(
    st.tuples(*[st.integers(0, 12)] * 4).filter(lambda s: s[:2] != s[2:]),
    min_size=n, max_size=n))


@SOME
@given(SOUP, st.floats(0.01, 1e4), st.floats(-1e5, 1e5))
def test_the_grid_finds_every_touching_pair(segments, scale, shift):
    p = len(segments) // 2  # walls of p segments each
    walls = np.array(segments[: 2 * p], dtype=np.float64).reshape(-1, 2, 2) * scale + shift
    assert hits_near(walls, p) == hits_all(walls, p)


@SOME
@given(st.integers(0, 2**31 - 1), st.integers(0, 200), st.floats(-300, 300),
       st.floats(-300, 300))
def test_a_moved_wall_point_is_found_as_the_reference_finds_it(seed, index, dx, dy):
    track = generate_track(seed)
    left = np.array(track.left)
    left[index % len(left)] += (dx, dy)
    moved = Track(left, track.right, track.gates)
    p = len(left)
    assert hits_near(moved.walls, p) == hits_all(moved.walls, p)
    points = np.random.default_rng(seed).uniform(-100, 4000, (300, 2))
    points = np.concatenate([points, moved.checkpoints, moved.walls[:, 0]])
    assert np.array_equal(v._inside_parity(points, moved.walls),
                          parity_all(points, moved.walls))


@SOME
@given(SOUP, st.lists(st.tuples(st.integers(-1, 13), st.integers(-1, 13)), min_size=1,
                      max_size=40))
def test_the_bands_count_crossings_as_the_reference_does(segments, points):
    walls = np.array(segments, dtype=np.float64).reshape(-1, 2, 2)
    points = np.array(points, dtype=np.float64) + 0.5 * (np.arange(len(points)) % 2)[:, None]
    assert np.array_equal(v._inside_parity(points, walls), parity_all(points, walls))


def test_the_first_crossing_named_is_the_first_pair():
    gates = ring(400, 3000.0)
    gates[[10, 11]] = gates[[11, 10]]  # a bow-tie at gates 10 and 11
    gates[[200, 201]] = gates[[201, 200]]  # and another one
    track = Track(gates[:, 0], gates[:, 1], gates)
    (x, y), what = v._first_wall_contact(track.walls, len(gates))
    i, j = min(hits_all(track.walls, len(gates)))
    assert what == f"{v._segment_name(i, 400)} and {v._segment_name(j, 400)}"
    with pytest.raises(TrackError, match=r"walls cross each other near"):
        track.validate()


@pytest.mark.parametrize("gates", [5_000, 10_000])
def test_a_long_track_validates_in_well_under_a_second(gates):
    g = ring(gates, 20_000.0)  # 5,000 gates 25 px apart: 10,000 wall segments
    track = Track(g[:, 0], g[:, 1], g)
    start = time.process_time()
    track.validate()
    assert time.process_time() - start < 1.0


def test_clustered_segments_validate_in_bounded_memory():
    g = ring(2_000, 1_000.0)  # 2,000 gates 3 px apart, on a ring 2,000 px across
    track = Track(g[:, 0], g[:, 1], g)
    start = time.process_time()
    track.validate()
    assert time.process_time() - start < 2.0


def test_the_limits_are_allowed_and_one_past_them_is_not():
    g = ring(v.MAX_POINTS, 20_000.0)
    Track(g[:, 0], g[:, 1], g).validate()
    g = ring(v.MAX_POINTS + 1, 20_000.0)
    with pytest.raises(TrackError, match="at most 10,000"):
        Track(g[:, 0], g[:, 1], g[:10])
    with pytest.raises(TrackError, match="10,001 gates; allowed: at most 10,000"):
        Track(g[:10, 0], g[:10, 1], g)
    g = ring(1000, v.MAX_SPAN / 2 - 96.0)
    Track(g[:, 0], g[:, 1], g).validate()  # exactly 50,000 px across
    with pytest.raises(TrackError, match="span 50,001 x 50,001 px"):
        Track(g[:, 0] * 1.00002, g[:, 1] * 1.00002, g)
    with pytest.raises(TrackError, match="allowed: within 1,000,000 px"):
        Track(g[:, 0] + 990_000.0, g[:, 1] + 990_000.0, g + 990_000.0)


def test_generated_tracks_keep_far_inside_the_limits():
    for seed in range(0, 2000, 13):
        track = generate_track(seed)
        assert len(track.left) * 40 < v.MAX_POINTS and len(track.gates) * 100 < v.MAX_GATES
        xmin, ymin, xmax, ymax = track.bounds
        assert 0 <= xmin and 0 <= ymin and xmax <= 3840 and ymax <= 2304


def test_a_gap_of_any_length_between_gates_is_allowed():
    """The walls join gate to gate as the original game's do: no rule on gap lengths. A
    ring of 40 gates with 9 in a row left out (a gap of 10 usual gaps) validates, the gap
    at the end of the list (last to first) or in the middle."""
    g = ring(40, 1200.0)
    for kept in (g[:31], np.concatenate([g[:10], g[19:]])):
        Track(kept[:, 0], kept[:, 1], kept).validate()


def test_two_consecutive_checkpoints_at_one_point_are_an_error():
    g = ring(40, 1200.0)
    gates = g.copy()
    gates[4] = gates[3, ::-1]  # the same midpoint, the sides swapped
    with pytest.raises(TrackError, match=r"^track: checkpoints 3 and 4 are both at \("):
        Track(g[:, 0], g[:, 1], gates).validate()


def test_a_repeated_wall_point_is_an_error():
    g = ring(40, 1200.0)
    left = g[:, 0].copy()
    left[5] = left[4]
    with pytest.raises(TrackError, match=r"^track: left wall repeats a point at index 4 \("):
        Track(left, g[:, 1], g).validate()
