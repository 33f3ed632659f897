"""Sweeps: the spec (a base config, seeds, a grid of settings), each trial's config, and the
report over trials (summary.csv, summary.md, curves.png). Running the trials is Ray Tune's
job (training/tune.py); nothing here imports Ray.

A spec, TOML::

    [sweep]
    base = "configs/ea.toml"    # every trial starts from it (relative: to the spec, else cwd;
                                # a name such as "ea" with neither: that preset)
    seeds = [0, 1, 2, 3, 4]     # run seeds: one trial per setting and seed
    eval_tracks = 30            # racer eval's tracks, seeds 0..29, never trained on
    retries = 1                 # a failing trial runs again up to this many times
    milestones = [200]          # optional: also the best score by generation / episode 200
    [grid]                      # optional; every combination is a setting
    "evolution.tracks_per_generation" = [1, 8]
    "run.generations" = [50, 200]
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from racer import presets
from racer.config import MAX_UNITS, Config, config_from_dict, read_toml
from racer.errors import ConfigError, RacerError
from racer.files import atomic_write_text
from racer.track import Track
from racer.training.evaluate import MAX_EVAL_TRACKS
from racer.training.history import History, moving_average
from racer.training.train import settled

SWEEP_KEYS = {"base": str, "seeds": list, "eval_tracks": int, "retries": int,
              "milestones": list}
MAX_SETTINGS = 10_000
"""The most settings (combinations of the grid's values) a sweep may have."""
MAX_TRIALS = 10_000
"""The most trials (settings times seeds) a sweep may have."""
MAX_RETRIES = 10
"""The most times a failing trial runs again (sweep.retries; default 1)."""
MAX_MILESTONES = 100
"""The most milestones a sweep may list (each is a column of summary.csv)."""
SUMMARY_COLUMNS = ("setting", "params", "seed", "best", "final_ma10", "eval_mean",
                   "eval_median", "lap_share", "crash_share", "last_mean", "last_crash_share",
                   "best_val", "best_at", "transitions", "wall_s", "cpu_s")
"""eval_*, lap_share, crash_share: the model racer eval uses (the best by validation when
the run validated); last_*: the model of the last generation or episode; best_val and
best_at: the best validation mean and the generation / episode (from 0) it came at. A spec
wall_s and cpu_s: the trial's wall and CPU time (its process's, threads included: on a
busy machine the wall time grows, the CPU time does not). A spec
with milestones adds best_by_<m>, the best score in the first m generations / episodes."""


@dataclass(frozen=True)
class Spec:
    """A checked sweep spec. ``settings``: one dict of grid values ("table.key": value) per
    combination, in the grid's order; ``base``: the base config as TOML gives it."""

    source: str
    base: dict
    seeds: tuple[int, ...]
    eval_tracks: int = 30
    retries: int = 1
    settings: tuple[dict[str, Any], ...] = field(default_factory=lambda: ({},))
    milestones: tuple[int, ...] = ()

    @property
    def columns(self) -> tuple[str, ...]:
        """summary.csv's columns: SUMMARY_COLUMNS and one per milestone."""
        return SUMMARY_COLUMNS + tuple(f"best_by_{m}" for m in self.milestones)

    def config(self, setting: int, seed: int) -> Config:
        """The full config of the trial of ``settings[setting]`` and ``seed``, checked."""
        data = {table: dict(values) for table, values in self.base.items()}
        for name, value in self.settings[setting].items():
            table, key = name.split(".", 1)
            data.setdefault(table, {})[key] = value
        data.setdefault("run", {})["seed"] = seed
        label = ", ".join(f"{k} = {_shown(v)}" for k, v in self.settings[setting].items())
        source = f"{self.source}: [grid] {label}" if label else self.source
        return settled(config_from_dict(data, source), source)

    @property
    def trials(self) -> list[tuple[int, int]]:
        """(setting, seed) of every trial."""
        return [(k, s) for k in range(len(self.settings)) for s in self.seeds]

    def check(self) -> None:
        """Every trial as it will start, before any does (a sweep checks it before Ray): each
        setting's config (a trial's is its setting's with its own run.seed, which load_spec
        checked) and each track a setting names (run.track) loaded. RacerError (a
        ConfigError, a TrackError) naming the file otherwise."""
        tracks: set[str] = set()
        for setting in range(len(self.settings)):
            config = self.config(setting, self.seeds[0])
            if config.run.track and config.run.track not in tracks:
                try:
                    Track.from_file(config.run.track)
                except RacerError as error:
                    raise type(error)(f"{self.source}: run.track: {error}") from None
                tracks.add(config.run.track)


def trial_name(setting: int, seed: int) -> str:
    """The trial's run directory under DIR/runs/."""
    return f"setting{setting}-seed{seed}"


def load_spec(path: str | os.PathLike[str]) -> Spec:
    """Read and check a sweep spec: unknown keys, grid keys that are not settings, empty or
    ill-typed grid values and a base that does not load all raise ConfigError naming the
    file and the key, before any trial starts (every trial's config is built here once)."""
    source = str(path)
    data = read_toml(path, "a sweep spec")
    unknown = sorted(set(data) - {"sweep", "grid"})
    if unknown:
        raise ConfigError(f"{source}: unknown table [{unknown[0]}]; allowed: [sweep], [grid]")
    sweep, grid = data.get("sweep", {}), data.get("grid", {})
    for name, table in (("sweep", sweep), ("grid", grid)):
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: {name} = {_shown(table)}; allowed: a table, "
                              f"[{name}]")
    for key in sorted(sweep):
        if key not in SWEEP_KEYS:
            raise ConfigError(f"{source}: unknown key sweep.{key}; allowed: "
                              + ", ".join(SWEEP_KEYS))
        if not isinstance(sweep[key], SWEEP_KEYS[key]) or isinstance(sweep[key], bool):
            raise ConfigError(f"{source}: sweep.{key} = {sweep[key]!r}; allowed: "
                              f"{SWEEP_KEYS[key].__name__}")
    for key in ("base", "seeds"):
        if key not in sweep:
            raise ConfigError(f"{source}: sweep.{key} is missing")
    seeds = sweep["seeds"]
    if len(seeds) > MAX_TRIALS:
        raise ConfigError(f"{source}: sweep.seeds holds {len(seeds):,} seeds; allowed: at "
                          f"most {MAX_TRIALS:,}")
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**31
                            for s in seeds) or len(set(seeds)) != len(seeds):
        raise ConfigError(f"{source}: sweep.seeds = {_shown(seeds)}; allowed: a list of "
                          "distinct whole numbers in [0, 2**31)")
    milestones = sweep.get("milestones", [])
    if len(milestones) > MAX_MILESTONES or not all(
            isinstance(m, int) and not isinstance(m, bool) and 1 <= m <= MAX_UNITS
            for m in milestones):
        raise ConfigError(f"{source}: sweep.milestones = {_shown(milestones)}; allowed: a "
                          f"list of at most {MAX_MILESTONES} whole numbers from 1 to "
                          f"{MAX_UNITS:,}")
    for key, low, high in (("eval_tracks", 1, MAX_EVAL_TRACKS), ("retries", 0, MAX_RETRIES)):
        if not low <= sweep.get(key, low) <= high:
            raise ConfigError(f"{source}: sweep.{key} = {_shown(sweep[key])}; allowed: a "
                              f"whole number from {low} to {high:,}")
    base = _base(Path(path), sweep["base"], source)
    settings = _settings(grid, source)
    if len(settings) * len(seeds) > MAX_TRIALS:
        raise ConfigError(f"{source}: {len(settings):,} settings times {len(seeds):,} seeds "
                          f"make {len(settings) * len(seeds):,} trials; allowed: at most "
                          f"{MAX_TRIALS:,}")
    spec = Spec(source, base, tuple(seeds), sweep.get("eval_tracks", 30),
                sweep.get("retries", 1), settings, tuple(milestones))
    for setting in range(len(settings)):
        spec.config(setting, seeds[0])
    return spec


def _base(spec: Path, base: str, source: str) -> dict:
    """The base config's TOML tables; a relative path is taken from the spec's folder, else
    from the working directory; a name that is neither (``td3_5cars``) is that preset."""
    candidates = [Path(base)] if Path(base).is_absolute() else [spec.parent / base, Path(base)]
    # a FIFO or a device there is the base too, for read_toml to refuse
    path = next((p for p in candidates if p.exists() and not p.is_dir()), None)
    path = path or presets.resolve(base, f"{source}: sweep.base =")
    data = read_toml(path, "a config file")
    config_from_dict(data, str(path))  # its own faults name its own file
    return data


def _shown(value: object) -> str:
    """A spec's value for a one-line message: its repr, cut at 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:56] + " ..."


def _settings(grid: dict, source: str) -> tuple[dict[str, Any], ...]:
    tables = {name: {f for f in getattr(Config(), name).__dataclass_fields__}
              for name in Config.__dataclass_fields__}
    for name, values in grid.items():
        table, _, key = name.partition(".")
        if table not in tables or key not in tables[table]:
            raise ConfigError(f"{source}: grid key {name!r} is not a setting; allowed: "
                              "table.key of a config, e.g. evolution.population")
        if name == "run.seed":
            raise ConfigError(f"{source}: grid key 'run.seed': the seeds are sweep.seeds")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{source}: grid.{name} = {values!r}; allowed: a non-empty list")
    names = list(grid)
    count = math.prod(len(grid[n]) for n in names)  # before product() builds them
    if count > MAX_SETTINGS:
        raise ConfigError(f"{source}: [grid] makes {count:,} settings; allowed: at most "
                          f"{MAX_SETTINGS:,}")
    return tuple(dict(zip(names, combo, strict=True))
                 for combo in itertools.product(*(grid[n] for n in names)))


# ---------------------------------------------------------------------------- the report


def trial_row(spec: Spec, setting: int, seed: int, history: History, result: dict,
              wall_s: float, last: dict | None = None, cpu_s: float = float("nan")) -> dict:
    """summary.csv's row of one finished trial: from its history, the eval results of its
    model and of its last model (``last``; the same model when None) and its wall time
    (training and evaluation)."""
    maxima = history.column("max")
    rows = history.rows
    last = last or result
    validation = history.column("val_mean") if "val_mean" in history.columns else np.array([])
    validated = ~np.isnan(validation)
    best_at = (int(history.column("index")[np.flatnonzero(validated)[
        np.argmax(validation[validated])]]) if validated.any() else "")
    return {
        "setting": setting, "params": _label(spec.settings[setting]), "seed": seed,
        "best": round(float(maxima.max()), 3),
        "final_ma10": round(float(moving_average(maxima)[-1]), 3),
        "eval_mean": result["mean"], "eval_median": result["median"],
        "lap_share": result["lap_share"], "crash_share": result["crash_share"],
        "last_mean": last["mean"], "last_crash_share": last["crash_share"],
        "best_val": round(float(validation[validated].max()), 3) if validated.any() else "",
        "best_at": best_at,
        "transitions": int(rows[-1].get("transitions", 0)),
        "wall_s": round(wall_s, 1), "cpu_s": round(cpu_s, 1),
        **{f"best_by_{m}": round(float(maxima[:m].max()), 3) for m in spec.milestones},
    }


def _label(params: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in params.items()) or "base"


def bootstrap_ci(values: np.ndarray, n: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """95% bootstrap interval of the mean of values (percentiles 2.5 and 97.5 of the means
    of n resamples with replacement, from default_rng(seed))."""
    values = np.asarray(values, dtype=np.float64)
    means = np.random.default_rng(seed).choice(values, (n, len(values))).mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def settings_summary(spec: Spec, rows: list[dict]) -> list[dict]:
    """Per setting with finished trials: params, n, eval mean over seeds, min, max, ci95."""
    out = []
    for setting, params in enumerate(spec.settings):
        values = np.array([r["eval_mean"] for r in rows if r["setting"] == setting])
        if not len(values):
            continue
        low, high = bootstrap_ci(values)
        out.append({"params": params, "n": len(values), "eval_mean": float(values.mean()),
                    "eval_min": float(values.min()), "eval_max": float(values.max()),
                    "ci95": [round(low, 2), round(high, 2)]})
    return out


def write_report(spec: Spec, out: Path, rows: list[dict], histories: dict[int, list[History]],
                 unit: str) -> list[dict]:
    """summary.csv, summary.md and curves.png in ``out``; returns settings_summary."""
    rows = sorted(rows, key=lambda r: (r["setting"], r["seed"]))
    text = io.StringIO()
    writer = csv.DictWriter(text, spec.columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "summary.csv", text.getvalue())
    settings = settings_summary(spec, rows)
    atomic_write_text(out / "summary.md", _markdown(spec, rows, settings))
    if histories:
        _curves(spec, histories, out / "curves.png", unit)
    return settings


def _markdown(spec: Spec, rows: list[dict], settings: list[dict]) -> str:
    lines = [f"# Sweep {spec.source}", "",
             f"{len(rows)} finished trials; each model then drove one car for 30 s on each of "
             f"{spec.eval_tracks} unseen tracks (seeds 0..{spec.eval_tracks - 1}).", "",
             "| setting | seeds | eval mean | min | max | 95% interval | best in training |",
             "|---|---|---|---|---|---|---|"]
    for summary in settings:
        setting = spec.settings.index(summary["params"])
        best = np.mean([r["best"] for r in rows if r["setting"] == setting])
        low, high = summary["ci95"]
        lines.append(f"| {_label(summary['params'])} | {summary['n']} | "
                     f"{summary['eval_mean']:.1f} | {summary['eval_min']:.1f} | "
                     f"{summary['eval_max']:.1f} | {low:.1f} to {high:.1f} | {best:.1f} |")
    return "\n".join(lines) + "\n"


def _curves(spec: Spec, histories: dict[int, list[History]], path: Path, unit: str) -> None:
    """Per setting: the mean over seeds of the 10-point moving average of max per unit,
    with a band from the lowest to the highest seed's (the paper's figures average too)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    from racer.files import atomic_write

    figure, axes = plt.subplots(figsize=(8, 4.5), dpi=110)
    for setting, runs in sorted(histories.items()):
        length = min(len(h) for h in runs)
        curves = np.array([moving_average(h.column("max")[:length]) for h in runs])
        x = np.arange(1, length + 1)
        line, = axes.plot(x, curves.mean(axis=0), lw=1.6,
                          label=f"{_label(spec.settings[setting])} ({len(runs)} seeds)")
        axes.fill_between(x, curves.min(axis=0), curves.max(axis=0), alpha=0.2,
                          color=line.get_color(), lw=0)
    axes.set_xlabel(unit)
    axes.set_ylabel("max checkpoints, 10-pt average\n(mean over seeds; band: lowest to highest)")
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    atomic_write(path, lambda temp: figure.savefig(temp), suffix=".png")
    plt.close(figure)
