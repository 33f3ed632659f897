"""generate.py's _lap_arrays: compiled (numba) and run as plain Python it gives the same
arrays bit for bit, and those the numpy code it replaced computed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from racer.car.fast import AVAILABLE
from racer.track import generate
from racer.track.generate import _lap_arrays, generate_track

FIELDS = (1, 2, 2, 2, 4, 4)  # floats a sample: length, left, right, centre line, 2 segments


def joined(tiles) -> np.ndarray:
    """The buffer _geometry hands _lap_arrays for these tiles."""
    strips = [tile.strips[0] for tile in tiles]
    strips[0] = tiles[0].strips[1]
    strips.append(tiles[0].strips[2])
    return np.frombuffer(b"".join(strips))


def tiles_of(seeds) -> list:
    """The tiles generate_track joins for each seed, in order."""
    seen = []
    geometry = generate._geometry

    def spy(tiles):
        seen.append(tuple(tiles))
        return geometry(tiles)

    generate._geometry = spy
    try:
        for seed in seeds:
            generate_track(seed)
    finally:
        generate._geometry = geometry
    return seen


def numpy_geometry(buf: np.ndarray) -> tuple:
    """What generate.py's numpy code made of the same samples before _lap_arrays: left,
    right, centerline, gates, checkpoints, walls, lap_length, spawn, bounds."""
    parts: list[list[np.ndarray]] = [[] for _ in FIELDS]
    e = 0
    while e < len(buf):
        n = int(buf[e])
        e += 1
        for f, size in enumerate(FIELDS):
            parts[f].append(buf[e : e + size * n])
            e += size * n
    seg, left, right, mid, lw, rw = (np.concatenate(p) for p in parts)
    p = len(seg)
    walls_lr = np.stack([left.reshape(p, 2), right.reshape(p, 2)])
    cum = np.concatenate([[0.0], seg]).cumsum()
    lap = float(cum[-1])
    k = min(max(round(lap / generate.CHECKPOINT_SPACING), generate.MIN_CHECKPOINTS),
            generate.MAX_CHECKPOINTS)
    target = lap * np.arange(k, dtype=np.float64) / k
    i = cum[1:].searchsorted(target, side="right")
    frac = ((target - cum[i]) / seg[i])[:, None]
    a = walls_lr.take(i, axis=1)
    g = a + frac * (walls_lr.take(i + 1, axis=1, mode="wrap") - a)
    checkpoints = (g[0] + g[1]) / 2.0
    x0, y0, x1, y1 = checkpoints[:2].ravel().tolist()
    points = walls_lr.reshape(-1, 2)
    lo, hi = points.min(axis=0), points.max(axis=0)
    return (walls_lr[0], walls_lr[1], mid.reshape(p, 2), g.transpose(1, 0, 2).copy(),
            checkpoints, np.concatenate([lw, rw]).reshape(2 * p, 2, 2), float(seg.sum()),
            (x0, y0, math.degrees(math.atan2(y1 - y0, x1 - x0))),
            (*lo.tolist(), *hi.tolist()))


def same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


@pytest.mark.skipif(not AVAILABLE, reason="numba is off: only the plain Python run")
def test_the_compiled_kernel_and_its_plain_python_run_agree_bit_for_bit():
    for tiles in tiles_of(range(300)):
        buf = joined(tiles)
        assert same(_lap_arrays(buf), _lap_arrays.py_func(buf))


def test_the_geometry_is_what_the_numpy_code_made():
    for tiles in tiles_of(range(200, 1200)):
        ours = generate._geometry(tiles)
        assert same(ours, numpy_geometry(joined(tiles)))
        for a in ours[:6]:
            assert a.dtype == np.float64 and a.flags.c_contiguous and not a.flags.writeable


def test_the_gates_interpolate_and_the_box_holds_the_walls():
    track = generate_track(7)
    assert track.gates.shape == (len(track.checkpoints), 2, 2)
    assert generate.MIN_CHECKPOINTS <= len(track.checkpoints) <= generate.MAX_CHECKPOINTS
    assert np.array_equal(track.checkpoints, (track.gates[:, 0] + track.gates[:, 1]) / 2.0)
    xmin, ymin, xmax, ymax = track.bounds
    points = np.concatenate([track.left, track.right])
    assert (xmin, ymin, xmax, ymax) == (*points.min(axis=0).tolist(),
                                        *points.max(axis=0).tolist())
