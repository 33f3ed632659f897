"""generate_track's fast path: the tracks stay bit for bit what they were, and generated
tracks (built without the Track constructor's checks) still pass those checks and the full
validation."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

import numpy as np

from racer.track import Track, all_loops, generate_track
from racer.track.generate import _tile, build_track
from racer.track.layouts import COLS, ROWS
from racer.track.pieces import piece_table

ARRAYS = ("left", "right", "gates", "checkpoints", "walls", "centerline")
VALUES = ("lap_length", "spawn", "bounds", "seed", "name", "cells")

# sha256 of the tracks as the generator made them before it was sped up: a change here
# changes every seeded track (and every run record made on them).
SEEDS_0_TO_199 = "e14271d3bbbcd0519321b23544eddf924e81811e24383e79490987563a5503ad"
EDITED_40 = "52341885e9e33933baae20f4bd5b2603872c7be963486bcd4a9711c0826c13df"


def digest(tracks: Iterable[Track]) -> str:
    h = hashlib.sha256()
    for track in tracks:
        for attr in ARRAYS:
            a = getattr(track, attr)
            h.update(f"{attr} {a.dtype} {a.shape}".encode())
            h.update(a.tobytes())
        for attr in VALUES:
            h.update(f"{attr} {getattr(track, attr)!r}".encode())
    return h.hexdigest()


def edited_tracks() -> Iterable[Track]:
    """40 tracks as the editor builds them: any loop of 4 cells or more, any ports."""
    rng = np.random.default_rng(2024)
    loops = all_loops(4)
    for _ in range(40):
        cells = loops[int(rng.integers(len(loops)))]
        yield build_track(cells, rng.integers(0, 3, size=len(cells)).tolist(), name="edited")


def test_seeds_0_to_199_give_the_pinned_tracks():
    assert digest(generate_track(seed) for seed in range(200)) == SEEDS_0_TO_199


def test_build_track_gives_the_pinned_tracks():
    assert digest(edited_tracks()) == EDITED_40


def test_generated_tracks_pass_the_constructor_checks_and_validation():
    for seed in range(500):
        fast = generate_track(seed)
        full = Track(fast.left, fast.right, fast.gates, name=fast.name, seed=fast.seed,
                     cells=fast.cells)
        full.validate(f"seed {seed}")
        for attr in ARRAYS:
            a, b = getattr(fast, attr), getattr(full, attr)
            assert a.dtype == np.float64 and a.flags.c_contiguous and not a.flags.writeable
            assert a.shape == b.shape and a.tobytes() == b.tobytes(), (seed, attr)
        for attr in VALUES:
            assert getattr(fast, attr) == getattr(full, attr), (seed, attr)
            assert type(getattr(fast, attr)) is type(getattr(full, attr)), (seed, attr)


def test_a_pieces_last_sample_is_the_next_pieces_first_bit_for_bit():
    # The generator takes each tile's lengths and wall segments up to its last sample from
    # the tile alone: they must be what the next tile's first sample gives.
    step = {"right": (1, 0), "left": (-1, 0), "top": (0, 1), "bottom": (0, -1)}
    facing = {"right": "left", "left": "right", "top": "bottom", "bottom": "top"}
    table = piece_table()
    cells = [(c, r) for c in range(COLS) for r in range(ROWS)]

    def fields(piece, cell):
        length, left, right, mid, left_walls, right_walls = (
            np.frombuffer(b) for b in _tile(piece, cell).most
        )
        return (length, left.reshape(-1, 2), right.reshape(-1, 2), mid.reshape(-1, 2),
                left_walls.reshape(-1, 2, 2), right_walls.reshape(-1, 2, 2))

    checked = 0
    for piece in table.values():
        edge, slot = piece.exit
        for cell in cells:
            there = (cell[0] + step[edge][0], cell[1] + step[edge][1])
            if there not in cells:
                continue
            length, _, _, mid, left_walls, right_walls = fields(piece, cell)
            for nxt in table.values():
                if nxt.entry != (facing[edge], slot):
                    continue
                _, left, right, next_mid, _, _ = fields(nxt, there)
                assert left_walls[-1, 1].tobytes() == left[0].tobytes()
                assert right_walls[-1, 1].tobytes() == right[0].tobytes()
                d = next_mid[0] - mid[-1]
                assert length[-1] == np.hypot(d[0], d[1])
                checked += 1
    assert checked > 10_000
