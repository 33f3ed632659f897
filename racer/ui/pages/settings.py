"""The settings a user may change in the picker before a run, as the original game let
them: population, mutation rate, tracks per generation, the time limit (and TD3's cars).

Pure Python (no pyglet): a table of ``Setting`` rows, each one field of racer/config.py,
and ``Settings``, the values a user has chosen over a base Config. A value steps along its
row's ladder of round values, and only to a value that ``Config.check`` accepts, so a
picked run never fails validation; ``overrides`` gives the changed values only, in the
``{table: {key: value}}`` form of ``Config.with_overrides``.
"""

from __future__ import annotations

from dataclasses import dataclass

from racer.agents.registry import BrainKind
from racer.config import Config
from racer.errors import ConfigError
from racer.world import TICKS_PER_SECOND

Value = int | float


@dataclass(frozen=True)
class Setting:
    """One editable field of the config: ``section.key`` (e.g. evolution.population)."""

    label: str
    """The row's name in the picker."""
    section: str
    """The config table: run, evolution or td3."""
    key: str
    """The field of that table."""
    ladder: tuple[Value, ...]
    """The values Left / Right step through, ascending, in the config's units. A value
    off the ladder (from a config file) steps to its nearest neighbour on it."""
    help: str
    """One line on what it does."""
    per: float = 1.0
    """Config units per shown unit: run.max_ticks is shown in seconds (40 ticks each)."""
    unit: str = ""
    """The shown unit, after the number."""
    digits: int = 0
    """Decimals shown."""

    def show(self, value: Value) -> str:
        number = f"{value / self.per:.{self.digits}f}"
        return f"{number} {self.unit}".strip()


def _seconds(*seconds: int) -> tuple[int, ...]:
    return tuple(s * TICKS_PER_SECOND for s in seconds)


SETTINGS: tuple[Setting, ...] = (
    Setting("population", "evolution", "population",
            (2, 3, 4, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200, 300, 500, 1000),
            "networks per generation, one car each", unit="cars"),
    Setting("mutation rate", "evolution", "mutation_rate",
            tuple(round(0.05 * i, 2) for i in range(21)) + (1.25, 1.5, 2.0),
            "a mutated weight moves by up to half of it", digits=2),
    Setting("tracks per generation", "evolution", "tracks_per_generation",
            tuple(range(1, 11)) + (12, 15, 20),
            "tracks each generation races; fitness is the total"),
    Setting("cars", "td3", "cars", (1, 2, 3, 4, 5, 8, 10, 16, 20, 32, 50),
            "cars per episode, one actor and one memory", unit="cars"),
    Setting("time limit", "run", "max_ticks",
            _seconds(5, 10, 15, 20, 25, 30, 40, 45, 60, 90, 120, 180, 300),
            "seconds per generation or episode", per=TICKS_PER_SECOND, unit="s"),
    Setting("time limit", "race", "time_limit_s", (30, 45, 60, 90, 120, 135, 180, 300, 600),
            "seconds the race may last at most", unit="s"),
    Setting("grace after the winner", "race", "grace_s", (0, 5, 10, 15, 20, 30, 60, 120),
            "seconds the others have to finish once the winner has", unit="s"),
)
"""Every setting the picker offers, in its order. The original game's "new track every
round" has no field in Config (run.track names a file), so it is not here."""


def settings_for(kind: BrainKind) -> list[Setting]:
    """The rows that apply to a brain kind: its own table's (the one
    its ``cars`` names: evolution for ea, td3 for td3 and ddpg) and the run's; a race's,
    the race table's; none for a brain that watches a saved model."""
    if kind.watches:
        return []
    if kind.races:  # a race of what you trained: its own table's rows only
        return [s for s in SETTINGS if s.section == "race"]
    own = kind.cars[0] if kind.cars else None
    return [s for s in SETTINGS if s.section in ("run", own)]


class Settings:
    """The values chosen in the picker over ``base``, a checked Config."""

    def __init__(self, base: Config) -> None:
        self.base = base
        self.values: dict[tuple[str, str], Value] = {}
        """Changed values only: (section, key) -> value."""

    def value(self, setting: Setting) -> Value:
        return self.values.get((setting.section, setting.key),
                               getattr(getattr(self.base, setting.section), setting.key))

    def changed(self, setting: Setting) -> bool:
        return (setting.section, setting.key) in self.values

    def step(self, setting: Setting, direction: int) -> str:
        """Move one rung up (direction > 0) or down the ladder; "" when it moved, else
        why not (the end of the ladder, or what Config.check refused)."""
        now = self.value(setting)
        if direction > 0:
            rungs = [v for v in setting.ladder if v > now + 1e-9]
            new = rungs[0] if rungs else None
        else:
            rungs = [v for v in setting.ladder if v < now - 1e-9]
            new = rungs[-1] if rungs else None
        if new is None:
            return f"{setting.label}: {setting.show(now)} is the " + \
                ("most" if direction > 0 else "least") + " the picker offers"
        return self.set(setting, new)

    def set(self, setting: Setting, value: Value) -> str:
        """Set a value if the config it makes passes Config.check; "" or the reason not."""
        default = getattr(getattr(self.base, setting.section), setting.key)
        value = type(default)(value)
        values = {**self.values, (setting.section, setting.key): value}
        try:
            _apply(self.base, values).check("the picker")
        except ConfigError as error:
            reason = str(error).removeprefix("the picker: ")
            return f"{setting.label} {setting.show(value)} is not allowed: {reason}"
        if value == default:
            values.pop((setting.section, setting.key))
        self.values = values
        return ""

    def reset(self, setting: Setting) -> None:
        """Back to the base config's value."""
        self.values.pop((setting.section, setting.key), None)

    def overrides(self, kind: BrainKind) -> dict[str, dict[str, object]]:
        """The changed values that apply to brain ``kind``: {section: {key: value}}."""
        out: dict[str, dict[str, object]] = {}
        for setting in settings_for(kind):
            if self.changed(setting):
                out.setdefault(setting.section, {})[setting.key] = self.value(setting)
        return out

    def config(self, kind: BrainKind) -> Config:
        """The base config with ``kind``'s overrides."""
        return apply_overrides(self.base, self.overrides(kind))


def apply_overrides(config: Config, overrides: dict[str, dict[str, object]]) -> Config:
    """``config`` with a Pick's overrides: {section: {key: value}}."""
    for section, values in overrides.items():
        config = config.with_overrides(section, **values)
    return config


def _apply(config: Config, values: dict[tuple[str, str], Value]) -> Config:
    grouped: dict[str, dict[str, object]] = {}
    for (section, key), value in values.items():
        grouped.setdefault(section, {})[key] = value
    return apply_overrides(config, grouped)
