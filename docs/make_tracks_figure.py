"""Draw six generated tracks to docs/tracks.png: `.venv/bin/python docs/make_tracks_figure.py`."""

import math
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from racer.track import generate_track  # noqa: E402

OUT = Path(__file__).with_name("tracks.png")
GRASS, ROAD, LINE, CHECKPOINT, SPAWN = "#5d9c4a", "#8d8d8d", "white", "#ffd84a", "#d62728"


def area(points: np.ndarray) -> float:
    """Signed area (px^2) of a closed polygon (P, 2)."""
    x, y = points.T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def main() -> None:
    fig, axes = plt.subplots(2, 3, figsize=(12, 5.4))
    for seed, ax in enumerate(axes.flat):
        track = generate_track(seed)
        outer, inner = sorted((track.left, track.right), key=lambda w: -abs(area(w)))
        ax.fill(*outer.T, color=ROAD, zorder=1)
        ax.fill(*inner.T, color=GRASS, zorder=2)
        for wall in (outer, inner):
            ax.plot(*np.vstack([wall, wall[:1]]).T, color=LINE, lw=1.2, zorder=3)
        ax.scatter(*track.checkpoints.T, s=5, color=CHECKPOINT, zorder=4)
        x, y, angle = track.spawn
        tip = (x + 260 * math.cos(math.radians(angle)), y + 260 * math.sin(math.radians(angle)))
        ax.annotate("", xy=tip, xytext=(x, y), zorder=5,
                    arrowprops={"arrowstyle": "-|>", "color": SPAWN, "lw": 2})
        ax.set_title(f"seed {seed}: {len(track.cells)} tiles, {len(track.checkpoints)} "
                     f"checkpoints, {track.lap_length / 1000:.1f} k px", fontsize=9)
        ax.set(xlim=(0, 3840), ylim=(0, 2304), aspect="equal", facecolor=GRASS,
               xticks=[], yticks=[])
    fig.tight_layout()
    fig.savefig(OUT, dpi=80)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
