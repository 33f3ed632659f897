"""EA training's speed-ups that are not the networks' kernels (test_mlp.py holds those, bit
for bit against the generic loop): history.png's redraws, fewer on a fast run."""

from racer.config import Config
from racer.training import train
from racer.training.rundir import RunDir


def redraws(tmp_path, monkeypatch, seconds: float) -> list[int]:
    """The history length at each redraw of a 30-generation toy run."""
    monkeypatch.setattr(train, "PLOT_SECONDS", seconds)
    lengths = []
    monkeypatch.setattr(RunDir, "plot", lambda self, history: lengths.append(len(history)))
    config = (Config().with_overrides("run", brain="ea", generations=30, max_ticks=10,
                                      validate_every=0)
              .with_overrides("evolution", population=4, tracks_per_generation=1))
    train.go(train.start(train.settled(config, "test"), tmp_path / f"run{seconds}"))
    return lengths


def test_history_png_is_redrawn_every_25_rows_at_most_every_plot_seconds(tmp_path,
                                                                        monkeypatch):
    assert redraws(tmp_path, monkeypatch, 0.0) == [25, 30]  # and at the end
    assert redraws(tmp_path, monkeypatch, 1e9) == [30]
