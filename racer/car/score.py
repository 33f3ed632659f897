"""The paper's scoring rules, on arrays over cars: the race order and laps completed.

A car's score is the checkpoints it reached, in order, counted round lap after lap (the
spawn's own checkpoint first, on the first tick); ties break on the distance to the next
checkpoint. The tick counts the score (car/fast.py, car/reference.py); these read it.
"""

from __future__ import annotations

import numpy as np


def laps(score, k: int):
    """Laps completed at a score (an int or an array) on a track of k checkpoints: the first
    checkpoint counted is the spawn's own, so the first lap closes at k + 1."""
    return np.maximum(np.asarray(score) - 1, 0) // k


def rank(score: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """Indices of cars, best first: more checkpoints first; ties go to the car closer to
    its next checkpoint; remaining ties to the lower index."""
    return np.lexsort((np.arange(len(score)), distance, -np.asarray(score)))
