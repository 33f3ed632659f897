"""The training side: the generation / episode loop (session), the run directory (rundir),
the history and its figure (history), scoring on unseen tracks (evaluate), and the
headless demo. It drives brains from racer.agents in worlds from racer.world."""

from racer.training.session import COLUMNS, TRAIN_SEED_BASE, Session, track_seed

__all__ = ["COLUMNS", "TRAIN_SEED_BASE", "Session", "track_seed"]
