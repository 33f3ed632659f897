"""What the window is started with: racer play's and racer race's options."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from racer.config import Config
from racer.track import Track


@dataclass
class AppOptions:
    brain: str | None = None
    """A brain of the registry to start at once; None: the picker."""
    load: str | None = None
    """The model of "watch": a run directory, model.npz or an original-game save."""
    final: bool = False
    """Watch a run directory's latest model, not its best by validation."""
    config: Config = field(default_factory=Config)
    """The settings every brain is built from (racer play --config), its seed run.seed."""
    speed: float | str = 1
    track: Track | None = None
    """Race this track every generation instead of seeded ones."""
    runs: Path = Path("runs")
    width: int = 1280
    height: int = 720
    antialias: str = "auto"
    """Multisampling (racer play --antialias): auto (on unless the GL renderer is a
    software one), on, off (racer/ui/display.py)."""
    race: RaceSetup | None = None
    """A race's line-up (racer race); None: the picker's race (the saved runs chosen on
    its card, else the newest)."""


@dataclass(frozen=True)
class RaceSetup:
    models: tuple[str, ...] = ()
    """The saved models that race (run directories, model files)."""
    pursuit: bool = True
    human: bool = True
    laps: int = 3
    grace_s: float = 10.0
    """Seconds the race goes on after the winner finishes (racer race --grace)."""
    time_limit_s: float | None = None
    """Seconds the race may last (racer race --time-limit); None: 45 a lap."""
