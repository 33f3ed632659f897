"""The rays that walk the road's quads (racer/car/walk.py) read exactly what the scan over
every nearby segment reads: the same float32 readings bit for bit, the same crashes, on
generated tracks, at any point of the road and heading, and off the road (the scan's
fallback). A track whose quads are not all convex does not walk."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.agents.pursuit import PursuitController
from racer.car import fast
from racer.car.pack import TrackPack
from racer.car.params import CAR_RADIUS, CarParams, params_array
from racer.car.road import Road
from racer.track import generate_track
from racer.world import World

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")


def read(pack: TrackPack, x, y, angle, track_index):
    """(obs (N, 6), crashed (N,)) of cars standing at x, y facing angle: one tick at rest."""
    n = len(x)
    state = np.array([x, y, angle, np.zeros(n)], dtype=np.float64)
    obs = np.zeros((n, 6), np.float32)
    gained, crashed = np.zeros(n, np.int64), np.zeros(n, bool)
    fast.tick(state, np.ones(n, bool), np.zeros(n, np.int64), params_array(CarParams(), n),
              np.zeros((n, 2)), np.asarray(track_index, np.int64), pack.meta, pack.segments,
              pack.cell_start, pack.cell_segs, pack.sections, pack.quad_start, pack.quad_list,
              np.full(n, -1, np.int64), pack.checkpoints, obs, gained, crashed,
              np.empty((3, 5)))
    return obs, crashed


def packs(tracks):
    """(walking, scanning) packs of the same tracks."""
    return [TrackPack([(Road.build(t, walk=w), t.checkpoints) for t in tracks])
            for w in (True, False)]


def road_points(track, rng, n, margin=0.0):
    """n points inside the road's quads (within ``margin`` of the road's width off a wall,
    if given, down to 1e-12 of it) with random headings: (x, y, angle). (A point exactly on
    a wall line is not inside the road: the walk may read its rays as leaving by another
    edge than the scan does.)"""
    p = len(track.left)
    q = rng.integers(0, p, n)
    a = rng.random(n)
    if margin:  # a share of the road's width off either wall, never on it
        off = np.exp(rng.uniform(np.log(1e-12), np.log(margin), n))
        a = np.where(rng.random(n) < 0.5, off, 1.0 - off)
    b = rng.random(n)
    left0, right0 = track.left[q], track.right[q]
    left1, right1 = track.left[(q + 1) % p], track.right[(q + 1) % p]
    near = left0 + (right0 - left0) * a[:, None]
    far = left1 + (right1 - left1) * a[:, None]
    point = near + (far - near) * b[:, None]
    return point[:, 0], point[:, 1], rng.uniform(0.0, 360.0, n)


def assert_same(tracks, x, y, angle, index):
    (walked, crash_w), (scanned, crash_s) = (read(p, x, y, angle, index) for p in packs(tracks))
    assert np.array_equal(walked.view(np.uint32), scanned.view(np.uint32))
    assert np.array_equal(crash_w, crash_s)
    return walked, crash_w


def test_generated_tracks_walk():
    for seed in range(20):
        road = Road.build(generate_track(seed))
        assert road.walkable and len(road.sections) == len(generate_track(seed).left)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), points=st.integers(0, 2**31 - 1))
def test_walked_readings_equal_the_scan_anywhere_on_the_road(seed, points):
    tracks = [generate_track(seed), generate_track(seed + 1)]
    rng = np.random.default_rng(points)
    parts = [road_points(t, rng, 1500) for t in tracks]
    x, y, angle = (np.concatenate(v) for v in zip(*parts, strict=True))
    index = np.repeat([0, 1], 1500)
    obs, crashed = assert_same(tracks, x, y, angle, index)
    assert crashed.any() and not crashed.all()  # both near walls and clear of them
    assert (obs[:, :5] < 1.0).any() and (obs[:, :5] == 1.0).any()


def test_walked_readings_equal_the_scan_next_to_the_walls_and_at_vertices():
    track = generate_track(7)
    rng = np.random.default_rng(3)
    x, y, angle = road_points(track, rng, 4000, margin=0.05)
    # rays aimed straight at wall vertices, from points on the road
    vx, vy, va = road_points(track, rng, 500)
    target = track.left[rng.integers(0, len(track.left), 500)]
    va = np.degrees(np.arctan2(target[:, 1] - vy, target[:, 0] - vx))
    assert_same([track], np.r_[x, vx], np.r_[y, vy], np.r_[angle, va],
                np.zeros(4500, np.int64))


def test_a_car_off_the_road_reads_as_the_scan_reads():
    track = generate_track(2)
    lo, hi = track.walls.reshape(-1, 2).min(axis=0), track.walls.reshape(-1, 2).max(axis=0)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(lo[0] - 400, hi[0] + 400, 3000), rng.uniform(lo[1] - 400, hi[1] + 400, 3000)
    angle = rng.uniform(0, 360, 3000)
    _, crashed = assert_same([track], x, y, angle, np.zeros(3000, np.int64))
    assert crashed.any()


def test_a_pursuit_lap_reads_the_same_walking_or_scanning():
    track = generate_track(11)
    driver = PursuitController(track)
    worlds = [World(track, 1) for _ in range(2)]
    worlds[1].raced_tracks.pack = packs([track])[1]  # the same World, its rays scanning
    walking, scanning = (w.raced_tracks.pack.meta[0, fast.WALK] for w in worlds)
    assert walking == 1.0 and scanning == 0
    for _ in range(1200):
        actions = driver.act_world(worlds[0])
        a, b = (w.step(actions) for w in worlds)
        assert np.array_equal(a.obs, b.obs) and np.array_equal(a.crashed, b.crashed)
        assert np.array_equal(worlds[0]._state, worlds[1]._state)
    assert worlds[0].score[0] > len(track.checkpoints)  # a lap and more


def ring(fold: bool = False):
    """A ring road of 16 sections, driven counter-clockwise (the left wall inside), as
    World takes a track (walls, left, right, checkpoints, spawn); ``fold``: one left point
    pushed back past the one before it, so two chords cross and two quads are not convex
    (Track would refuse such walls; a duck-typed track is not checked)."""
    t = 2 * np.pi * np.arange(16) / 16
    ring = np.stack([np.cos(t), np.sin(t)], axis=1)
    left, right = 600 * ring, 900 * ring
    if fold:
        left[5] = left[5] + 1.6 * (left[4] - left[5])
    nxt = np.roll(np.arange(16), -1)
    walls = np.concatenate([np.stack([left, left[nxt]], axis=1),
                            np.stack([right, right[nxt]], axis=1)])
    checkpoints = (left + right)[::2] / 2
    return SimpleNamespace(walls=walls, left=left, right=right, checkpoints=checkpoints,
                           spawn=(750.0, 0.0, 90.0))


def test_a_track_with_a_folded_quad_scans_instead():
    plain, folded = ring(), ring(fold=True)
    assert Road.build(plain).walkable
    assert not Road.build(folded).walkable and Road.build(folded).sections.shape == (0, 4)
    rng = np.random.default_rng(1)
    x, y, angle = road_points(plain, rng, 2000)
    assert_same([plain], x, y, angle, np.zeros(2000, np.int64))
    worlds = [World(folded, 4, backend=b) for b in ("numba", "numpy")]
    assert worlds[0].raced_tracks.pack.meta[0, fast.WALK] == 0.0
    actions = np.tile([[0.3, 1.0], [-0.2, 1.0]], (2, 1))
    for _ in range(40):
        a, b = (w.step(actions) for w in worlds)
        np.testing.assert_allclose(a.obs, b.obs, atol=1e-6)
    assert (a.obs[:, :5] < 1.0).any()


def test_clearance_lists_hold_every_wall_within_a_car_radius():
    track = generate_track(5)
    road = Road.build(track)
    rng = np.random.default_rng(2)
    x, y, _ = road_points(track, rng, 3000, margin=0.3)
    walls = track.walls.reshape(-1, 4)
    for px, py in zip(x, y, strict=True):
        cx = min(max(int((px - road.origin_x) // road.cell), 0), road.nx - 1)
        cy = min(max(int((py - road.origin_y) // road.cell), 0), road.ny - 1)
        c = cy * road.nx + cx
        listed = set(road.cell_segs[road.cell_start[c]:road.cell_start[c + 1]].tolist())
        a, b = walls[:, :2], walls[:, 2:]
        e = b - a
        u = np.clip(((px - a[:, 0]) * e[:, 0] + (py - a[:, 1]) * e[:, 1])
                    / (e * e).sum(axis=1), 0, 1)
        d = np.hypot(px - a[:, 0] - u * e[:, 0], py - a[:, 1] - u * e[:, 1])
        assert set(np.flatnonzero(d < CAR_RADIUS + 1.0).tolist()) <= listed


@settings(max_examples=2000, deadline=None)
@given(angle=st.one_of(st.floats(-720.0, 720.0), st.floats(allow_nan=False, allow_infinity=False),
                       st.sampled_from([0.0, -0.0, 360.0, -360.0, 720.0, -1e-300,
                                        359.99999999999994])))
def test_the_ticks_angle_wrap_is_pythons_modulo_bit_for_bit(angle):
    assert np.float64(fast.wrap(angle)).tobytes() == np.float64(angle % 360.0).tobytes()


@pytest.mark.parametrize("gates", ["rectangle", "tile loop", "long gap"])
def test_gate_csv_tracks_read_the_same_walking_or_scanning(gates, tmp_path):
    from test_track_csv import rectangle_gates, tile_loop_gates, write_csv

    from racer.track import Track

    made = {"rectangle": rectangle_gates, "tile loop": tile_loop_gates,
            "long gap": lambda: tile_loop_gates(single=0)}[gates]()
    track = Track.from_gates_csv(write_csv(tmp_path / "t.csv", made))
    rng = np.random.default_rng(4)
    x, y, angle = road_points(track, rng, 3000)
    nx, ny, na = road_points(track, rng, 2000, margin=0.2)
    assert_same([track], np.r_[x, nx], np.r_[y, ny], np.r_[angle, na],
                np.zeros(5000, np.int64))
