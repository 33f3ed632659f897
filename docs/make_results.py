"""docs/RESULTS.md's table, made from the sweeps' summary files in docs/results/ (no number
in it is typed by hand). The sweeps themselves, one command per row:

    racer sweep configs/sweeps/ROW.toml --out runs/sweeps/ROW
    python docs/make_results.py --collect runs/sweeps      # copies each summary here
    python docs/make_results.py                             # writes docs/RESULTS.md's table

The table, the times and the pursuit driver's score go between the markers ``<!-- table
-->``, ``<!-- times -->`` and ``<!-- pursuit -->`` (each closed by ``<!-- /... -->``) of
docs/RESULTS.md; the prose around them is the report's own.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path

import numpy as np

DOCS = Path(__file__).parent
RESULTS = DOCS / "results"

ROWS = (
    # sweep, grid value, experiment, paper's best, paper's wall time
    ("ea_paper", "run.generations=200", "EA, paper setup, 200 gen.", "", ""),
    ("ea_paper", "run.generations=1000", "EA, paper setup, 1000 gen.", "126 (best run)",
     "9 h 18 min"),
    ("ea_default", "run.generations=50", "EA, default, 50 gen.", "", ""),
    ("ea_default_long", "run.generations=200", "EA, default, 200 gen.", "", ""),
    ("ea_default_long", "run.generations=1000", "EA, default, 1000 gen.", "", ""),
    ("td3_paper", "run.episodes=1000", "TD3, paper setup, 1 car, 1000 ep.", "88", "4 h 12 min"),
    ("td3_before", "run.episodes=300 td3.tanh_penalty=0.0 td3.min_episode_updates=0 "
     "run.validation_tracks=10", "TD3, racer's default before issue 11, 1 car, 300 ep.", "", ""),
    ("td3_default_torch", "run.episodes=200", "TD3, default of 44a45b6 (torch learner, "
     "validation on 20 tracks), 1 car, 200 ep.", "", ""),
    ("td3_default_numpy200", "run.episodes=200", "TD3, the same on the numpy learner, 1 car, "
     "200 ep.", "", ""),
    ("td3_default", "run.episodes=300", "TD3, default (validation on 40 tracks), 1 car, "
     "300 ep.", "", ""),
    ("ddpg_default_torch", "run.episodes=200", "DDPG, default of 44a45b6 (torch learner), 1 "
     "car, 200 ep.", "", ""),
    ("ddpg_default", "run.episodes=300", "DDPG, default, 1 car, 300 ep.", "", ""),
    ("td3_5cars_per_tick", "run.episodes=350", "TD3, paper setup, 5 cars, an update a tick, "
     "350 ep.", "81", "13 h 22 min"),
    ("td3_5cars", "run.episodes=350", "TD3, paper setup, 5 cars, an update per car and tick, "
     "350 ep.", "76 by ep. 200, 81", "13 h 22 min"),
)
"""The report's rows: which sweep and setting, and the paper's figures beside ours."""

EARLIER = {
    "td3_default_torch": "`racer sweep configs/sweeps/td3_default.toml` at 44a45b6",
    "td3_default_numpy200": "the same at fa4d366",
    "ddpg_default_torch": "`racer sweep configs/sweeps/ddpg_default.toml` at 44a45b6",
}
"""Rows of an earlier racer, kept to show what changed: the command and commit they ran
(their sweeps lie in runs/sweeps/old/; ``--collect runs/sweeps/old`` copies them)."""


def command(sweep: str) -> str:
    return EARLIER.get(sweep, f"`racer sweep configs/sweeps/{sweep}.toml`")


def redraw(sweep: Path) -> None:
    """The sweep's summary files again, from its trials' records and runs, with this code
    (a report drawn by an older racer gets today's figure)."""
    from racer.agents import registry
    from racer.training.history import History
    from racer.training.sweep import trial_name, write_report

    spec = _spec(sweep)
    rows = [json.loads(p.read_text()) for p in sorted((sweep / "trials").glob("*.json"))]
    histories: dict[int, list] = {}
    for row in rows:
        name = trial_name(row["setting"], row["seed"])
        histories.setdefault(row["setting"], []).append(
            History.read_csv(sweep / "runs" / name / "history.csv"))
    unit = registry.of_config(spec.config(0, spec.seeds[0])).unit
    write_report(spec, sweep, rows, histories, unit)


def _spec(sweep: Path):
    """The spec a sweep ran (its copy in the sweep's folder names its base relative to
    configs/sweeps/, where it came from)."""
    import os

    from racer.training.sweep import load_spec

    return load_spec(os.path.relpath(DOCS.parent / "configs" / "sweeps" / f"{sweep.name}.toml"))


def collect(sweeps: Path) -> None:
    """Redraw each sweep's report, then copy its small files (not its runs) into
    docs/results/ROW/."""
    for sweep in sorted(p for p in sweeps.iterdir() if (p / "summary.csv").is_file()):
        if any((sweep / "trials").glob("*.json")) and sweep.name not in EARLIER:
            redraw(sweep)  # an earlier racer's sweep keeps the report it drew
        target = RESULTS / sweep.name
        target.mkdir(parents=True, exist_ok=True)
        for name in ("summary.csv", "summary.md", "curves.png"):
            if (sweep / name).is_file():
                shutil.copyfile(sweep / name, target / name)
        finished = [p.stat().st_mtime for p in (sweep / "trials").glob("*.json")]
        timing = {"started": (sweep / "spec.toml").stat().st_mtime,
                  "finished": max(finished, default=None)}
        (target / "timing.json").write_text(json.dumps(timing) + "\n")
        print(f"collected {sweep.name}")
    if (sweeps / "sb3_baselines.csv").is_file():
        shutil.copyfile(sweeps / "sb3_baselines.csv", RESULTS / "sb3_baselines.csv")


def milestones(trials: list[dict]) -> str:
    """"; by 200: mean (range)" for each best_by_<m> column the trials have."""
    keys = [k for k in trials[0] if k.startswith("best_by_") and trials[0][k]]
    return "".join(f"; by {k[8:]}: {spread([float(t[k]) for t in trials])}" for k in keys)


def kept_best(trials: list[dict]) -> bool:
    """Whether the trials validated and kept a best model (sweeps from before validation
    have no last_mean: their eval_mean is the last model's)."""
    return all(t.get("last_mean") for t in trials)


def read(row: str) -> list[dict]:
    path = RESULTS / row / "summary.csv"
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def spread(values: list[float], digits: int = 1) -> str:
    """mean (min to max) of values."""
    a = np.array(values, dtype=float)
    return f"{a.mean():.{digits}f} ({a.min():.{digits}f} to {a.max():.{digits}f})"


def interval(values: list[float]) -> str:
    a = np.array(values, dtype=float)
    means = np.random.default_rng(0).choice(a, (10_000, len(a))).mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return f"{low:.1f} to {high:.1f}"


def run_time(trials: list[dict]) -> str:
    """The mean wall time of a run, and its CPU time where the sweep recorded it."""
    wall = minutes(np.mean([float(t["wall_s"]) for t in trials]))
    if not all(t.get("cpu_s") and t["cpu_s"] != "nan" for t in trials):
        return wall
    return f"{wall} (CPU {minutes(np.mean([float(t['cpu_s']) for t in trials]))})"


def minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def table() -> str:
    lines = ["| experiment | command | seeds | paper: best | ours: best | final 10-pt avg | "
             "unseen, best model: mean (range) | 95% interval | unseen, last model: mean "
             "(range) | laps, crashes | wall: paper | ours, a run | transitions |",
             "|" + "---|" * 13]
    for sweep, params, name, paper_best, paper_wall in ROWS:
        trials = [t for t in read(sweep) if t["params"] == params]
        if not trials:
            lines.append(f"| {name} | {command(sweep)} | none finished | "
                         f"{paper_best} | | | | | | | {paper_wall} | | |")
            continue

        def column(key: str) -> list[float]:
            return [float(t[key]) for t in trials]  # noqa: B023 - used at once

        transitions = column("transitions")
        if kept_best(trials):
            best, ci, last = (spread(column("eval_mean")), interval(column("eval_mean")),
                              spread(column("last_mean")))
        else:  # a sweep made before validation scored the last model only
            best, ci, last = "not kept (run before validation)", "", spread(column("eval_mean"))
        lines.append(
            f"| {name} | {command(sweep)} | {len(trials)} | "
            f"{paper_best} | {spread(column('best'))}{milestones(trials)} | "
            f"{np.mean(column('final_ma10')):.1f} | "
            f"{best} | {ci} | {last} | "
            f"{np.mean(column('lap_share')):.0%}, {np.mean(column('crash_share')):.0%} | "
            f"{paper_wall} | {run_time(trials)} | "
            + (f"{np.mean(transitions):,.0f}" if max(transitions) > 0 else "") + " |")
    baselines = RESULTS / "sb3_baselines.csv"
    if baselines.is_file():
        with open(baselines, newline="") as f:
            runs = list(csv.DictReader(f))
        for algo in dict.fromkeys(r["algo"] for r in runs):
            mine = [r for r in runs if r["algo"] == algo]
            values = [float(r["eval_mean"]) for r in mine]
            lines.append(
                f"| stable-baselines3 {algo.upper()}, {int(mine[0]['steps']):,} steps | "
                f"`python docs/sb3_baselines.py` | {len(mine)} | | | | {spread(values)} | "
                f"{interval(values)} | | {np.mean([float(r['lap_share']) for r in mine]):.0%}, "
                f"{np.mean([float(r['crash_share']) for r in mine]):.0%} | | "
                f"{minutes(np.mean([float(r['train_wall_s']) for r in mine]))} | "
                f"{int(mine[0]['steps']):,} |")
    return "\n".join(lines)


HEADLINE = ("run.generations=50", "run.generations=1000", "run.episodes=300",
            "run.episodes=1000", "run.episodes=350")
"""The README's rows: the headline setting of each experiment."""


def readme_table(pursuit: float) -> str:
    """The README's short table: the headline rows, as shares of the pursuit driver."""
    lines = ["| setup | seeds | model | unseen tracks: mean (lowest to highest seed) | "
             "share of pursuit | laps | a run |", "|---|---|---|---|---|---|---|"]
    for sweep, params, name, _, _ in ROWS:
        trials = [t for t in read(sweep) if t["params"] == params]
        if params not in HEADLINE or not trials or sweep in EARLIER:
            continue
        values = np.array([float(t["eval_mean"]) for t in trials])
        model = "best by validation" if kept_best(trials) else "last (run before validation)"
        lines.append(f"| {name} (`configs/sweeps/{sweep}.toml`) | {len(trials)} | {model} | "
                     f"{spread(list(values))} | {values.min() / pursuit:.2f} to "
                     f"{values.max() / pursuit:.2f} | "
                     f"{np.mean([float(t['lap_share']) for t in trials]):.0%} | "
                     f"{run_time(trials)} |")
    return "\n".join(lines)


def times() -> str:
    """Per row: its trials' time in all, and what that comes to on this machine's two
    cores; CPU time where the sweep recorded it (wall time grows on a busy machine, CPU
    time hardly does), else wall time."""
    lines = []
    for sweep in sorted(dict.fromkeys(row[0] for row in ROWS)):
        trials = read(sweep)
        if not trials:
            continue
        cpu = all(t.get("cpu_s") and t["cpu_s"] != "nan" for t in trials)
        seconds = sum(float(t["cpu_s" if cpu else "wall_s"]) for t in trials)
        kind = "CPU time" if cpu else "wall time on one core each"
        lines.append(f"- `{sweep}`: {len(trials)} trials, {minutes(seconds)} of {kind} in all, "
                     f"about {minutes(seconds / 2)} on this machine's two cores")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--collect", type=Path, metavar="SWEEPS",
                        help="copy the summaries of the sweeps in this folder first")
    args = parser.parse_args()
    if args.collect:
        collect(args.collect)
    report = DOCS / "RESULTS.md"
    text = report.read_text()
    for marker, content in (("table", table()), ("times", times())):
        start, end = text.index(f"<!-- {marker} -->"), text.index(f"<!-- /{marker} -->")
        text = text[:start] + f"<!-- {marker} -->\n" + content + "\n" + text[end:]
    pursuit = json.loads((RESULTS / "pursuit.json").read_text())["mean"]
    start, end = text.index("<!-- pursuit -->"), text.index("<!-- /pursuit -->")
    text = text[:start] + f"<!-- pursuit -->**{pursuit}**" + text[end:]
    report.write_text(text)
    readme = DOCS.parent / "README.md"
    text = readme.read_text()
    start, end = text.index("<!-- results -->"), text.index("<!-- /results -->")
    readme.write_text(text[:start] + "<!-- results -->\n" + readme_table(pursuit) + "\n"
                      + text[end:])
    print(json.dumps({"wrote": str(report)}))


if __name__ == "__main__":
    main()
