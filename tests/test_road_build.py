"""Road.build and TrackPack.put, made cheap for a fresh track per episode, give exactly what
they gave before, bit for bit, over a few hundred generated tracks: the road of one compiled
call (fast.build_road) is the road of its parts called one by one, and the compiled pack
write is the numpy one."""

import math

import numpy as np
import pytest
from test_walk import ring

from racer.car import fast
from racer.car import pack as packing
from racer.car.pack import TrackPack
from racer.car.params import CAR_RADIUS
from racer.car.road import ROAD_CELL, Road
from racer.car.wallgrid import FAR, WallGrid
from racer.track import generate_track

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is off")

SEEDS = range(300)


def old_road(track) -> dict:
    """Road.build's arrays as it made them, a compiled call a part (fast.build_road does
    them all in one)."""
    walls = np.ascontiguousarray(track.walls, dtype=np.float64).reshape(-1, 4)
    sections = np.ascontiguousarray(np.column_stack([track.left, track.right]),
                                    dtype=np.float64)
    assert len(walls) == 2 * len(sections)
    if not fast.walk.walkable(sections):
        grid = WallGrid.build(walls)
        return dict(segments=grid.segments, cell_start=grid.cell_start,
                    cell_segs=grid.cell_segs, origin_x=grid.origin_x, origin_y=grid.origin_y,
                    cell=grid.cell, nx=grid.nx, ny=grid.ny, sections=np.zeros((0, 4)),
                    quad_start=np.zeros(1, np.int64), quad_list=np.zeros(0, np.int64),
                    walkable=False, walls=walls)
    segments, start, segs, ox, oy, nx, ny = fast.build_grid(
        walls, CAR_RADIUS + ROAD_CELL * math.sqrt(0.5), ROAD_CELL, FAR)
    quad_start, quad_list = fast.quad_lists(sections, ox, oy, ROAD_CELL, nx, ny)
    return dict(segments=segments, cell_start=start, cell_segs=segs, origin_x=ox, origin_y=oy,
                cell=ROAD_CELL, nx=nx, ny=ny, sections=sections, quad_start=quad_start,
                quad_list=quad_list, walkable=True, walls=walls)


def assert_identical(a, b) -> None:
    """Equal bit for bit, in type, dtype and shape too."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes()
    else:
        assert type(a) is type(b) and a == b


def assert_road(road: Road, expected: dict) -> None:
    for name, value in expected.items():
        assert_identical(getattr(road, name), value)


@pytest.fixture(scope="module")
def tracks():
    return [generate_track(seed) for seed in SEEDS]


def test_a_road_is_what_it_was(tracks):
    walked = 0
    for track in tracks:
        road = Road.build(track)
        assert_road(road, old_road(track))
        walked += road.walkable
    assert walked > len(tracks) // 2


def every_wall_near_each_centre(walls, radius, size) -> tuple[np.ndarray, np.ndarray]:
    """The grid lists by brute force, every wall against every cell's centre with the
    compiled test's arithmetic: (cell_start, cell_segs)."""
    segments, _, _, ox, oy, nx, ny = fast.build_grid(walls, radius, size, FAR)
    ax, ay, ex, ey, inverse = (segments[:-1, k][None, :] for k in (0, 1, 4, 5, 6))
    cy, cx = (index.reshape(-1, 1) for index in np.divmod(np.arange(nx * ny), nx))
    wx = ox + (cx + 0.5) * size - ax
    wy = oy + (cy + 0.5) * size - ay
    u = np.minimum(np.maximum((wx * ex + wy * ey) * inverse, 0.0), 1.0)
    dx, dy = wx - u * ex, wy - u * ey
    near = dx * dx + dy * dy <= radius * radius  # (cells, walls)
    return (np.concatenate([[0], np.cumsum(near.sum(axis=1))]).astype(np.int64),
            np.nonzero(near)[1].astype(np.int64))


@pytest.mark.parametrize("radius", [CAR_RADIUS + ROAD_CELL * math.sqrt(0.5), 345.0])
def test_a_cell_lists_exactly_the_walls_near_its_centre(tracks, radius):
    """The grid tests only the cells whose centre lies near a wall's box: it lists what
    testing every cell lists (the road's radius, and about a WallGrid's)."""
    for track in [*tracks[:60], ring(), ring(fold=True)]:
        walls = np.ascontiguousarray(track.walls, dtype=np.float64).reshape(-1, 4)
        _, start, segs, *_ = fast.build_grid(walls, radius, ROAD_CELL, FAR)
        expected_start, expected_segs = every_wall_near_each_centre(walls, radius, ROAD_CELL)
        assert_identical(start, expected_start)
        assert_identical(segs, expected_segs)


def test_odd_roads_are_what_they_were():
    """A duck-typed ring, one with a folded quad (it scans), one without left and right,
    and a road built not to walk."""
    plain, folded = ring(), ring(fold=True)
    assert_road(Road.build(plain), old_road(plain))
    assert_road(Road.build(folded), old_road(folded))
    assert not Road.build(folded).walkable
    track = generate_track(0)
    for road in (Road.build(type("Walls", (), {"walls": track.walls})()),
                 Road.build(track, walk=False)):
        grid = WallGrid.build(track.walls)
        assert not road.walkable and road.sections.shape == (0, 4)
        for name in ("segments", "cell_start", "cell_segs", "origin_x", "nx", "ny"):
            assert_identical(getattr(road, name), getattr(grid, name))


PACK_ARRAYS = ("segments", "cell_start", "cell_segs", "checkpoints", "sections", "quad_start",
               "quad_list", "meta")


def slot_view(pack: TrackPack, slot: int) -> list[np.ndarray]:
    """What the tick reads of a slot, wherever its regions lie: their used parts (less the
    offsets added to the indices) and its meta row (its offsets checked against where the
    regions begin, then left out)."""
    road, cps = pack._sources[slot]
    s0, c0, z0, p0, q0, u0, l0 = pack._start[slot].tolist()
    m, z = len(road.segments), len(road.cell_segs)
    meta = pack.meta[slot]
    offsets = {fast.CELL_BASE: c0, fast.CP_BASE: p0, fast.SEC_BASE: q0, fast.QUAD_BASE: u0,
               fast.SEG_BASE: s0, fast.ALL_FIRST: z0 + z}
    assert all(meta[j] == value for j, value in offsets.items())
    return [pack.segments[s0:s0 + m], pack.cell_start[c0:c0 + len(road.cell_start)] - z0,
            pack.cell_segs[z0:z0 + z + m - 1] - s0, pack.checkpoints[p0:p0 + len(cps)],
            pack.sections[q0:q0 + len(road.sections)],
            pack.quad_start[u0:u0 + len(road.quad_start)] - l0,
            pack.quad_list[l0:l0 + len(road.quad_list)],
            np.delete(meta, list(offsets))]


def test_a_put_writes_what_it_wrote(tracks, monkeypatch):
    """The compiled put against the numpy one over the same puts (both packs whole, the
    room left over from earlier tracks included), and each slot as a freshly laid out pack
    of the same tracks has it."""
    roads = [(Road.build(t), t.checkpoints) for t in tracks[:60]]
    roads.append((Road.build(tracks[60], walk=False), tracks[60].checkpoints))
    roads.append((Road.build(ring(fold=True)), ring(fold=True).checkpoints))
    first = roads[:4]
    fast_pack = TrackPack(first)
    with monkeypatch.context() as patch:
        patch.setattr(packing, "_place_slot", None)
        numpy_pack = TrackPack(first)
    for name in PACK_ARRAYS:
        assert_identical(getattr(fast_pack, name), getattr(numpy_pack, name))
    rng = np.random.default_rng(0)
    for i in rng.permutation(len(roads)):
        slot = int(rng.integers(4))
        fast_pack.put(slot, *roads[i])
        with monkeypatch.context() as patch:
            patch.setattr(packing, "_place_slot", None)
            numpy_pack.put(slot, *roads[i])
        for name in PACK_ARRAYS:
            assert_identical(getattr(fast_pack, name), getattr(numpy_pack, name))
        fresh = TrackPack(fast_pack._sources)
        for t in range(4):
            for got, want in zip(slot_view(fast_pack, t), slot_view(fresh, t), strict=True):
                assert_identical(got, want)


def test_a_put_too_big_for_its_slot_lays_the_pack_out_again():
    small, big = ring(), generate_track(4)
    pack = TrackPack([(Road.build(small), small.checkpoints)] * 2)
    capacity = pack._capacity.copy()
    pack.put(1, Road.build(big), big.checkpoints)
    assert (pack._capacity > capacity).any()
    fresh = TrackPack(pack._sources)
    for t in range(2):
        for got, want in zip(slot_view(pack, t), slot_view(fresh, t), strict=True):
            assert_identical(got, want)
