"""Tracks: tile pieces, the 5 x 3 grid's loops, the Track data, its validation, file formats
and generation (px, y up, angles degrees CCW).

``generate_track(seed)`` builds a random closed tile track; ``Track.load`` / ``Track.save``
read and write our JSON; ``Track.from_gates_csv`` reads the original game's gate CSV.
"""

from racer.track.generate import generate_track
from racer.track.layouts import all_loops, canonical_loop
from racer.track.pieces import HALF_WIDTH, ROAD_WIDTH, TILE
from racer.track.track import Track

__all__ = [
    "HALF_WIDTH",
    "ROAD_WIDTH",
    "TILE",
    "Track",
    "all_loops",
    "canonical_loop",
    "generate_track",
]
