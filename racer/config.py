"""Every setting as a dataclass, filled from TOML, checked, and written back.

A config file has one table per dataclass: ``[run]``, ``[car]``, ``[evolution]``. Each
field's docstring says what it means; defaults are the paper's. Unknown keys and values
out of range raise ConfigError naming the file, the key and what is allowed.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from racer import presets
from racer.car.params import CarParams
from racer.errors import ConfigError
from racer.files import FLOAT_LIMIT, atomic_write_text, read_text, short_reason
from racer.reward import REWARDS

UPDATES_PER = ("car_step", "tick")
MAX_NETWORKS = 10_000
"""The most networks (cars) in one population: 250 times the paper's 40."""
MAX_CARS = 10_000
"""The most cars one TD3 brain or one multi-car env drives."""
MAX_VALUES = 20_000_000
"""The most parameters in one population, networks times parameters each (160 MB of
float64; the EA holds a few copies while it breeds): the paper's 40 networks of 48 have
1,920, and 40 networks of 500,000 parameters still fit."""
MAX_LAYERS = 10
"""The most layer sizes one network may list, input and output included: 8 hidden layers
(the paper's networks have 2)."""
MAX_ROUNDS = 1000
"""The most tracks one EA generation races (evolution.tracks_per_generation; default 8)."""
MAX_RACING = 100_000
"""The most cars one generation races at once: population times tracks_per_generation,
when its rounds race side by side in one World (the default's 40 x 8 = 320)."""
MAX_SCALE = 1000.0
"""The largest init_scale and mutation_rate: weights of that size already saturate every
sigmoid (the defaults: 0.5 and 0.6)."""
MAX_TD3_WIDTH = 4096
"""The widest hidden layer of a TD3 / DDPG network."""
MAX_TD3_VALUES = 5_000_000
"""The most parameters of one TD3 / DDPG network, the actor or one critic: [2048, 2048]
has 4.2 million, the paper's [32, 32] 1,300. A model.pt holds 12 networks' worth (the
targets and Adam's two moments besides), at most 240 MB of float32."""
TD3_HIDDEN_ALLOWED = (f"a list of 1 to {MAX_LAYERS - 2} layer sizes from 1 to "
                      f"{MAX_TD3_WIDTH}, at most {MAX_TD3_VALUES:,} parameters a network, "
                      "e.g. [32, 32]")
MAX_UNITS = 10_000_000
"""The most generations or episodes one run may ask for."""
MAX_VALIDATION_TRACKS = 1000
"""The most validation tracks (run.validation_tracks; default 20)."""
CONFIG_LIMIT = 2**20
"""The most bytes a config file or sweep spec may hold (the presets: under 1.4 kB)."""


def td3_hidden_ok(hidden: object, inputs: int = 6 + 2, outputs: int = 1) -> bool:
    """Whether ``hidden`` is a TD3 network's hidden layer sizes racer builds: 1 to 8 whole
    numbers from 1 to MAX_TD3_WIDTH, a network of inputs -> hidden -> outputs of at most
    MAX_TD3_VALUES parameters (the critic's 8 inputs and 1 output bound the actor's 6 and 2
    too). Checked before any layer is allocated."""
    if (not isinstance(hidden, list | tuple) or not 1 <= len(hidden) <= MAX_LAYERS - 2
            or not all(type(h) is int and 1 <= h <= MAX_TD3_WIDTH for h in hidden)):
        return False
    sizes = [inputs, *hidden, outputs]
    return sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:], strict=True)) <= MAX_TD3_VALUES


@dataclass(frozen=True)
class EvolutionConfig:
    """The evolutionary algorithm (agents/evolution.py)."""

    population: int = 40
    """Networks per generation, one car each."""
    parents: int = 3
    """The best cars of a generation (checkpoints, then distance to the next) that breed."""
    mutation_rate: float = 0.6
    """Size of a mutation, as the original game means its "mutation rate": a mutated
    weight moves by U(-rate / 2, rate / 2) (uniform), or by a normal step of the same
    variance, sd = rate / sqrt(12) (gaussian)."""
    mutation_share: float = 1.0
    """Chance that each weight of a child mutates (the original game: every weight)."""
    mutation: str = "uniform"
    """The step's distribution: "uniform" (the original game) or "gaussian"."""
    elitism: bool = True
    """Keep the parents unmutated in the next generation (the paper: false)."""
    tracks_per_generation: int = 8
    """Tracks each generation races, one after the other; a car's fitness is its total
    (the paper: 1). On one track the EA selects drivers that fit that track: after 50
    generations they score 45% of the pursuit driver on unseen tracks; on 8, about 100%."""
    shape: tuple[int, ...] = (6, 4, 4, 2)
    """Layer sizes, input first: 6 inputs (5 rays and speed), 2 outputs (steer, throttle)."""
    hidden: str = "linear"
    """Hidden-layer activation: linear, tanh, relu or sigmoid; outputs are sigmoids."""
    biases: bool = False
    """Give every layer biases (the original game's networks have none)."""
    init_scale: float = 0.5
    """First-generation weights are uniform in [-init_scale, init_scale]."""

    def check(self, source: str) -> None:
        _require(source, "evolution.population", 2 <= self.population <= MAX_NETWORKS,
                 f"a whole number from 2 to {MAX_NETWORKS:,}")
        _require(source, "evolution.parents", 1 <= self.parents <= self.population,
                 f"a whole number from 1 to population ({self.population})")
        _require(source, "evolution.mutation_rate", 0.0 <= self.mutation_rate <= MAX_SCALE,
                 f"a number from 0 to {MAX_SCALE:g}")
        _require(source, "evolution.mutation_share", 0.0 <= self.mutation_share <= 1.0,
                 "a number in [0, 1]")
        _require(source, "evolution.mutation", self.mutation in ("uniform", "gaussian"),
                 "uniform or gaussian")
        _require(source, "evolution.init_scale", 0 < self.init_scale <= MAX_SCALE,
                 f"a number above 0 and at most {MAX_SCALE:g}")
        _require(source, "evolution.tracks_per_generation",
                 1 <= self.tracks_per_generation <= MAX_ROUNDS,
                 f"a whole number from 1 to {MAX_ROUNDS:,}")
        _require(source, "evolution.tracks_per_generation",
                 self.population * self.tracks_per_generation <= MAX_RACING,
                 f"at most {MAX_RACING:,} cars racing at once, population "
                 f"({self.population:,}) times tracks_per_generation")
        _require(source, "evolution.shape", 2 <= len(self.shape) <= MAX_LAYERS
                 and self.shape[0] == 6 and self.shape[-1] == 2
                 and all(s >= 1 for s in self.shape),
                 f"a list of 2 to {MAX_LAYERS} layer sizes from 6 to 2, e.g. [6, 4, 4, 2]")
        weights = sum(a * b + (b if self.biases else 0)
                      for a, b in zip(self.shape[:-1], self.shape[1:], strict=True))
        _require(source, "evolution.shape", self.population * weights <= MAX_VALUES,
                 "layer sizes whose parameters times the population come to at most "
                 f"{MAX_VALUES:,}")
        _require(source, "evolution.hidden", self.hidden in ("linear", "tanh", "relu", "sigmoid"),
                 "linear, tanh, relu or sigmoid")


@dataclass(frozen=True)
class TD3Config:
    """TD3 (Fujimoto et al. 2018) and, with one critic, no smoothing and no delay, DDPG."""

    cars: int = 1
    """Cars per episode; they act through the one actor and share one memory."""
    actor_hidden: tuple[int, ...] = (32, 32)
    """Hidden layers of the actor 6-32-32-2 (tanh outputs: steer, 2 * throttle - 1)."""
    critic_hidden: tuple[int, ...] = (32, 32)
    """Hidden layers of each critic (6 + 2)-32-32-1."""
    actor_lr: float = 3e-4
    """Adam learning rate of the actor."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critics."""
    gamma: float = 0.99
    """Discount per tick."""
    batch_size: int = 256
    """Transitions per gradient update."""
    memory: int = 1_000_000
    """Replay capacity (transitions)."""
    prioritized: bool = False
    """Prioritized replay on a sum tree instead of uniform."""
    per_alpha: float = 0.6
    """Prioritized replay: priority = (|TD error| + per_epsilon) ** per_alpha."""
    per_beta: float = 0.4
    """Prioritized replay: importance-weight exponent at the start, annealed to 1."""
    per_beta_steps: int = 200_000
    """Gradient updates over which beta anneals to 1."""
    per_epsilon: float = 1e-6
    """Prioritized replay: added to every |TD error|."""
    twin_critics: bool = True
    """Two critics and the minimum of their targets (TD3); false: one (DDPG)."""
    policy_delay: int = 2
    """Actor and target updates once every this many critic updates (DDPG: 1)."""
    target_noise: float = 0.2
    """Target policy smoothing: sd of the noise on the target action (DDPG: 0)."""
    target_noise_clip: float = 0.5
    """Target policy smoothing: the noise is clipped to +-this."""
    target_update: str = "soft"
    """How targets follow: "soft" (polyak, tau) or "hard" (a copy at each delayed update)."""
    tau: float = 0.005
    """Soft target update: target <- tau * online + (1 - tau) * target."""
    noise: str = "ou"
    """Exploration noise on the actor's actions: "ou" (Ornstein-Uhlenbeck) or "gaussian"."""
    ou_theta: float = 0.15
    """Ornstein-Uhlenbeck mean reversion."""
    ou_sigma: float = 0.2
    """Ornstein-Uhlenbeck (or Gaussian) noise scale."""
    ou_dt: float = 1.0
    """Ornstein-Uhlenbeck time step, in ticks. 1: the noise forgets itself in about 7 ticks;
    0.01 (a common choice) keeps one bias for a whole episode, and a car that steers 0.36
    off for 30 s learns far less (measured: 74% against 23% of the pursuit driver's mean
    on unseen tracks after 200 episodes, with learning rates 3e-4)."""
    warmup: int = 2000
    """Transitions of uniformly random actions before the actor drives."""
    learning_starts: int = 1000
    """Transitions stored before the first gradient update."""
    updates: float = 1.0
    """Gradient updates per ``updates_per``: the update-to-data ratio."""
    updates_per: str = "car_step"
    """What ``updates`` counts per: "car_step", every car's transition (the paper's app
    updates inside its loop over the cars: 5 cars, 5 updates a tick), or "tick", one tick
    of the world whatever its number of cars (racer before 2026-12; older files'
    ``updates_per_tick = x`` reads as updates = x, updates_per = "tick")."""
    tanh_penalty: float = 0.01
    """Added to the actor's loss times the mean square of its pre-tanh outputs: keeps the
    actor off tanh's flat tails, where its gradient vanishes and it stays stuck (0: none,
    the paper)."""
    min_episode_updates: int = 1000
    """At least this many gradient updates per episode: an episode cut short by a crash
    makes up the rest at its end, so that a learner whose car crashes at once still learns
    (0: none, the paper)."""
    reward: str = "progress"
    """Reward that drives learning: paper, progress or checkpoints (racer/reward.py)."""
    crash_penalty: float = 5.0
    """Subtracted on a crash by the progress and checkpoints rewards."""
    save_memory: bool = False
    """Also keep the replay memory in the checkpoint (state.npz), for an exact resume."""

    def check(self, source: str) -> None:
        def whole(key: str, low: int) -> None:
            _require(source, f"td3.{key}", getattr(self, key) >= low, f"a whole number >= {low}")

        for key, low in (("cars", 1), ("batch_size", 1), ("policy_delay", 1),
                         ("per_beta_steps", 1), ("warmup", 0), ("learning_starts", 1),
                         ("min_episode_updates", 0)):
            whole(key, low)
        _require(source, "td3.memory", self.batch_size <= self.memory <= 10_000_000,
                 "a whole number from batch_size to 10,000,000")
        _require(source, "td3.cars", self.cars <= MAX_CARS,
                 f"a whole number from 1 to {MAX_CARS:,}")
        _require(source, "td3.updates", self.updates <= 1000, "a number from 0 to 1000")
        _require(source, "td3.min_episode_updates", self.min_episode_updates <= 1_000_000,
                 "a whole number from 0 to 1,000,000")
        for key in ("actor_lr", "critic_lr", "tau", "per_alpha", "per_epsilon", "ou_dt"):
            _require(source, f"td3.{key}", getattr(self, key) > 0, "a number > 0")
        for key in ("ou_theta", "ou_sigma", "target_noise", "target_noise_clip",
                    "updates", "crash_penalty", "tanh_penalty"):
            _require(source, f"td3.{key}", getattr(self, key) >= 0, "a number >= 0")
        _require(source, "td3.gamma", 0 <= self.gamma < 1, "a number in [0, 1)")
        _require(source, "td3.tau", self.tau <= 1, "a number in (0, 1]")
        _require(source, "td3.per_beta", 0 <= self.per_beta <= 1, "a number in [0, 1]")
        _require(source, "td3.target_update", self.target_update in ("soft", "hard"),
                 "soft or hard")
        _require(source, "td3.noise", self.noise in ("ou", "gaussian"), "ou or gaussian")
        _require(source, "td3.updates_per", self.updates_per in UPDATES_PER,
                 " or ".join(UPDATES_PER))
        _require(source, "td3.reward", self.reward in REWARDS, ", ".join(REWARDS))
        for key in ("actor_hidden", "critic_hidden"):
            _require(source, f"td3.{key}", td3_hidden_ok(getattr(self, key)),
                     TD3_HIDDEN_ALLOWED)

    def as_ddpg(self) -> TD3Config:
        """DDPG: the same machinery with one critic, no target smoothing and no delay."""
        return replace(self, twin_critics=False, policy_delay=1, target_noise=0.0)


@dataclass(frozen=True)
class RunConfig:
    """One training run: which brain, how long, from which seed."""

    brain: str = ""
    """The brain that learns: a name from agents/registry.py (ea, td3, ddpg); empty: the
    registry's first, ea. Files written before the name settled call this key ``agent``;
    it still reads."""
    seed: int = 0
    """Seeds every track, network and mutation of the run: the same seed, the same run."""
    generations: int = 1000
    """EA: generations to run."""
    episodes: int = 200
    """TD3 / DDPG: episodes to run."""
    max_ticks: int = 1200
    """Ticks per generation or episode (40 a second: 1200 = 30 s)."""
    validate_every: int = 10
    """Every this many generations or episodes, score the current model (one car, 30 s a
    track) on the validation tracks; the best so far is kept as best.npz / best.pt. 0: never."""
    validation_tracks: int = 20
    """Validation tracks: seeds 2**29 .. 2**29 + n - 1, neither trained on nor racer eval's."""
    track: str = ""
    """A track file (JSON or gates CSV) to train on every time; empty: a fresh seeded track
    for every generation or episode."""


@dataclass(frozen=True)
class RaceConfig:
    """A race of what you trained in the window (its card in the picker; racer race takes
    the same as options)."""

    time_limit_s: float = 135.0
    """Seconds the race may last at most (45 a lap of the 3: racer/race/race.py)."""
    grace_s: float = 10.0
    """Seconds the race goes on after the winner finishes (racer race --grace)."""

    def check(self, source: str) -> None:
        _require(source, "race.time_limit_s", 1 <= self.time_limit_s <= 3600,
                 "seconds from 1 to 3600")
        _require(source, "race.grace_s", 0 <= self.grace_s <= 3600, "seconds from 0 to 3600")


@dataclass(frozen=True)
class Config:
    """Everything a run needs; ``configs/*.toml`` fill it. The defaults are the paper's
    numbers, but for two additions to the EA that make it generalize (see
    EvolutionConfig.tracks_per_generation); configs/ea_paper.toml is the paper exactly."""

    run: RunConfig = field(default_factory=RunConfig)
    car: CarParams = field(default_factory=CarParams)
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    td3: TD3Config = field(default_factory=TD3Config)
    race: RaceConfig = field(default_factory=RaceConfig)

    def check(self, source: str = "config") -> Config:
        r = self.run
        _require(source, "run.seed", 0 <= r.seed < 2**31, "a whole number in [0, 2**31)")
        for key in ("generations", "episodes"):
            _require(source, f"run.{key}", 1 <= getattr(r, key) <= MAX_UNITS,
                     f"a whole number from 1 to {MAX_UNITS:,}")
        _require(source, "run.max_ticks", 1 <= r.max_ticks <= 1_000_000,
                 "a whole number from 1 to 1,000,000")
        _require(source, "run.validate_every", r.validate_every >= 0, "a whole number >= 0")
        _require(source, "run.validation_tracks",
                 1 <= r.validation_tracks <= MAX_VALIDATION_TRACKS,
                 f"a whole number from 1 to {MAX_VALIDATION_TRACKS:,}")
        self.evolution.check(source)
        self.td3.check(source)
        self.race.check(source)
        return self

    def with_overrides(self, section: str, **values: Any) -> Config:
        """A copy with some fields of one section replaced (None values are skipped)."""
        values = {k: v for k, v in values.items() if v is not None}
        if not values:
            return self
        return replace(self, **{section: replace(getattr(self, section), **values)})


def load_config(path: str | os.PathLike[str] | None) -> Config:
    """The defaults, overlaid with the TOML file at path (when given), checked. A name that
    is no file, such as ``ea_paper``, is the preset of that name (racer/presets.py)."""
    if path is None:
        return Config().check()
    path = presets.resolve(path, "--config")
    source = str(path)
    return config_from_dict(read_toml(path, "a TOML file"), source)


def read_toml(path: str | os.PathLike[str], what: str) -> dict:
    """The tables of the TOML file ``path`` (a regular file of at most CONFIG_LIMIT bytes);
    ConfigError naming the file for any fault: unreadable, not TOML, nested too deeply, or
    an integer of over 4,300 digits (tomllib's int() refuses it with a bare ValueError)."""
    text = read_text(path, what, ConfigError, CONFIG_LIMIT)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{path}: not valid TOML ({error})") from None
    except RecursionError:
        raise ConfigError(f"{path}: not valid TOML (nested too deeply)") from None
    except ValueError as error:  # tomllib's int() of a number over 4,300 digits
        why = "an integer of over 4,300 digits" if "digits" in str(error) else short_reason(error)
        raise ConfigError(f"{path}: not valid TOML ({why})") from None


def config_from_dict(data: dict, source: str = "config") -> Config:
    """Build a Config from nested dicts as TOML gives them; errors name source and key."""
    sections = {f.name: f for f in fields(Config)}
    unknown = sorted(set(data) - set(sections))
    if unknown:
        raise ConfigError(f"{source}: unknown table [{unknown[0]}]; allowed: "
                          + ", ".join(f"[{s}]" for s in sections))
    built = {}
    for name, f in sections.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: {name} must be a table [{name}]")
        if name == "run":
            table = _renamed(table, source, old="agent", new="brain")
        if f.default_factory is TD3Config and "updates_per_tick" in table:
            table = _per_tick(table, source)
        built[name] = _section(f.default_factory, table, source, name)
    return Config(**built).check(source)


def _renamed(table: dict, source: str, old: str, new: str) -> dict:
    """The [run] table with a key's old name read as its new one (files of older runs)."""
    if old not in table:
        return table
    if new in table:
        raise ConfigError(f"{source}: run.{old} and run.{new} are one setting; keep run.{new}")
    return {(new if k == old else k): v for k, v in table.items()}


def _per_tick(table: dict, source: str) -> dict:
    """[td3] of an older file: updates_per_tick = x is updates = x per tick."""
    if "updates" in table or "updates_per" in table:
        raise ConfigError(f"{source}: td3.updates_per_tick is td3.updates with "
                          'td3.updates_per = "tick"; keep those two')
    rest = {k: v for k, v in table.items() if k != "updates_per_tick"}
    return {**rest, "updates": table["updates_per_tick"], "updates_per": "tick"}


def _section(cls: type, table: dict, source: str, name: str) -> Any:
    allowed = {f.name: f for f in fields(cls)}
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ConfigError(f"{source}: unknown key {name}.{unknown[0]}; allowed: "
                          + ", ".join(sorted(allowed)))
    values = {}
    for key, value in table.items():
        default = allowed[key].default
        if default is MISSING:
            default = allowed[key].default_factory()  # type: ignore[misc]
        values[key] = _coerce(value, default, source, f"{name}.{key}")
    try:
        return cls(**values)
    except ConfigError as error:  # CarParams checks itself; say which file
        raise ConfigError(f"{source}: {error}") from None


def _coerce(value: Any, default: Any, source: str, key: str) -> Any:
    """value, of the default's type (ints widen to floats), or ConfigError."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
        kind = "true or false"
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
        kind = "a whole number"
    elif isinstance(default, float):
        # a whole number past float's range (TOML reads 1 and 400 zeros as an int) is no
        # number a setting takes: float() of it would raise OverflowError
        ok = (isinstance(value, float) and math.isfinite(value)) or (
            isinstance(value, int) and not isinstance(value, bool) and abs(value) <= FLOAT_LIMIT)
        kind = "a finite number"
        value = float(value) if ok else value
    elif isinstance(default, str):
        ok = isinstance(value, str)
        kind = "a string"
    elif isinstance(default, tuple):
        ok = isinstance(value, list) and all(
            isinstance(v, int) and not isinstance(v, bool) for v in value)
        kind = "a list of whole numbers"
        value = tuple(value) if ok else value
    else:  # pragma: no cover - every field has one of the types above
        ok, kind = True, ""
    if not ok:
        shown = repr(value)  # at most 4,300 digits: tomllib reads no longer int
        if len(shown) > 60:
            shown = (f"{shown[:12]}... ({len(shown):,} digits)" if isinstance(value, int)
                     else f"{shown[:48]} ...")
        raise ConfigError(f"{source}: {key} = {shown}; allowed: {kind}")
    return value


def _require(source: str, key: str, ok: bool, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{source}: {key} is out of range; allowed: {allowed}")


def config_to_toml(config: Config) -> str:
    """The whole config as TOML text that load_config reads back to an equal Config."""
    lines = ["# racer run configuration: every setting, as this run used it", ""]
    for section in fields(config):
        lines.append(f"[{section.name}]")
        value = getattr(config, section.name)
        assert is_dataclass(value)
        for f in fields(value):
            lines.append(f"{f.name} = {_toml_value(getattr(value, f.name))}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")  # pragma: no cover


def write_config(config: Config, path: str | os.PathLike[str]) -> None:
    """Write config.toml atomically."""
    atomic_write_text(Path(path), config_to_toml(config))
