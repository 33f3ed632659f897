"""``racer sweep``: a sweep's trials run on Ray Tune, on a local Ray cluster of this
machine's cores or, with an address, on an existing cluster, unchanged.

A trial is one training run (training/train.py, the very run ``racer train`` makes) in
DIR/runs/setting<k>-seed<s>, then ``racer eval`` of its model on the held-out tracks. Ray
keeps the experiment's state in DIR/ray: a failing trial is retried (sweep.retries), the
others go on; Ctrl+C stops with every finished trial kept, and ``--resume`` continues
without redoing them. Ray is imported only here, only when a sweep runs.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

from racer.agents import registry
from racer.errors import RacerError
from racer.files import atomic_write_text, read_text
from racer.training import train
from racer.training.evaluate import evaluate, evaluation_tracks
from racer.training.history import History
from racer.training.rundir import TRACK
from racer.training.sweep import Spec, trial_name, trial_row, write_report

TRIALS = "trials"
"""DIR/trials: <trial>.json, the row of each finished trial (the summary's source),
<trial>.running while one runs, <trial>.failed counting its failed attempts."""
EXPERIMENT = "sweep"
"""Ray's name for the experiment, a folder of DIR/ray."""
SPEC_COPY = "spec.toml"
"""The spec as the sweep started, kept in DIR so that --resume can hold it to the same."""


def run_trial(params: dict, spec: Spec, out: str) -> dict:
    """One trial: train (resuming the trial's own run when an interrupted one is there),
    evaluate, and return its summary row (Ray records it as the trial's result)."""
    setting, seed = int(params["setting"]), int(params["seed"])
    name = trial_name(setting, seed)
    records = Path(out) / TRIALS
    records.mkdir(exist_ok=True)
    (records / f"{name}.running").touch()
    started, cpu = time.perf_counter(), time.process_time()
    try:
        config = spec.config(setting, seed)
        path = Path(out) / "runs" / name
        run = _resumed(path, config)
        if run is None:
            if path.exists():
                shutil.rmtree(path)  # a failed or foreign attempt: start clean
            run = train.start(config, path)
        train.go(run)
        tracks = evaluation_tracks(spec.eval_tracks)
        result = evaluate(registry.load_brain(path), tracks)
        final = registry.model_path(path, final=True)
        last = (None if final == registry.model_path(path)
                else evaluate(registry.load_brain(path, final=True), tracks))
        row = trial_row(spec, setting, seed, run.session.history, result,
                        time.perf_counter() - started, last, time.process_time() - cpu)
    except BaseException:
        failed = records / f"{name}.failed"
        count = int(failed.read_text() or 0) if failed.is_file() else 0
        atomic_write_text(failed, str(count + 1))
        raise
    finally:
        (records / f"{name}.running").unlink(missing_ok=True)
    atomic_write_text(records / f"{name}.json", json.dumps(row))
    return row


def _resumed(path: Path, config) -> train.Run | None:
    """The trial's run in path, when a run of this very config can resume there."""
    if not (path / "state.npz").is_file():
        return None
    try:
        run = train.resume(path)
    except RacerError:
        return None
    if config.run.track:  # the run keeps its own copy of the track, under that name
        config = config.with_overrides("run", track=TRACK)
    if run.run_dir.config != config:
        run.run_dir.close()
        return None
    return run


def run_sweep(spec: Spec, spec_text: str, out: Path, *, address: str | None = None,
              workers: int | None = None, resume: bool = False, progress: bool = True) -> dict:
    """Run (or resume) the sweep into ``out``; write the report; return the summary:
    trials, failed, settings (see sweep.settings_summary), out."""
    out = out.resolve()
    _check_out(out, spec_text, resume)
    # Ray's own tables and its TensorBoard / CSV loggers: our bar and report say it all.
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    os.environ.setdefault("TUNE_DISABLE_AUTO_CALLBACK_LOGGERS", "1")
    import ray
    from ray import tune

    # No address: a new Ray instance of this machine's cores ("local"), never a cluster
    # that happens to run here (ray.init's own default would join one).
    address = address or os.environ.get("RAY_ADDRESS") or "local"
    local = address == "local"
    if workers is None and local:  # a cluster: as many as it has cores for
        workers = (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                   else os.cpu_count() or 1)
    ray.init(address=address, num_cpus=workers if local else None, include_dashboard=False,
             log_to_driver=False, logging_level="ERROR",
             runtime_env={"env_vars": {"RAY_CHDIR_TO_TRIAL_DIR": "0"}})
    try:
        trainable = tune.with_resources(
            tune.with_parameters(run_trial, spec=spec, out=str(out)), {"cpu": 1})
        storage = out / "ray"
        if resume:
            tuner = tune.Tuner.restore(str(storage / EXPERIMENT), trainable,
                                       resume_unfinished=True, restart_errored=True)
        else:
            tuner = tune.Tuner(
                trainable,
                param_space={"setting": tune.grid_search(list(range(len(spec.settings)))),
                             "seed": tune.grid_search(list(spec.seeds))},
                tune_config=tune.TuneConfig(max_concurrent_trials=workers),
                run_config=tune.RunConfig(
                    name=EXPERIMENT, storage_path=str(storage), verbose=0,
                    failure_config=tune.FailureConfig(max_failures=spec.retries)))
        with Progress(out, len(spec.trials), progress):
            grid = tuner.fit()
    finally:
        ray.shutdown()
    return report(spec, out, grid)


def _check_out(out: Path, spec_text: str, resume: bool) -> None:
    copy = out / SPEC_COPY
    if resume:
        if not copy.is_file():
            raise RacerError(f"{out}: no sweep to resume (no {SPEC_COPY})")
        if read_text(copy, "a sweep spec") != spec_text:
            raise RacerError(f"{out}: the sweep there ran another spec ({copy}); resume it "
                             "with that one")
        for stale in (out / TRIALS).glob("*.running"):  # trials a Ctrl+C or a kill cut short
            stale.unlink()
        return
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise RacerError(f"{out}: holds files already; --resume the sweep there or pick "
                         "another --out")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(copy, spec_text)


def report(spec: Spec, out: Path, grid) -> dict:
    """summary.csv, summary.md and curves.png from the finished trials' records; the trials
    that failed for good (Ray's ResultGrid says which) are named with their error."""
    rows, _, _ = _trial_records(out)
    histories: dict[int, list[History]] = {}
    for row in rows:
        path = out / "runs" / trial_name(row["setting"], row["seed"]) / "history.csv"
        histories.setdefault(row["setting"], []).append(History.read_csv(path))
    failed = [r for r in grid if r.error is not None]
    for result in failed:
        name = trial_name(result.config["setting"], result.config["seed"])
        lines = str(result.error).strip().splitlines() or [repr(result.error)]
        print(f"racer: trial {name} failed: {lines[-1][:300]}", file=sys.stderr)
    unit = registry.of_config(spec.config(0, spec.seeds[0])).unit
    settings = write_report(spec, out, rows, histories, unit)
    return {"trials": len(spec.trials), "finished": len(rows), "failed": len(failed),
            "settings": settings, "out": str(out)}


class Progress:
    """A tqdm bar on stderr, fed by the trials' own records in DIR/trials (so it counts the
    same on a resumed sweep and on a cluster): trials done of all, running, failed, the best
    eval mean so far, and tqdm's ETA. Polls once a second in a thread of its own."""

    def __init__(self, out: Path, total: int, show: bool) -> None:
        import threading

        self.out, self.total, self.show = out, total, show
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)

    def __enter__(self) -> Progress:
        if self.show:
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _poll(self) -> None:
        from tqdm import tqdm

        with tqdm(total=self.total, unit=" trials", dynamic_ncols=True, file=sys.stderr) as bar:
            while True:
                stopping = self._stop.wait(1.0)
                rows, running, failed = _trial_records(self.out)
                best = max((r["eval_mean"] for r in rows), default=None)
                bar.set_postfix_str(f"running {running}, failed {failed}, best eval mean "
                                    + ("-" if best is None else f"{best:.1f}"))
                bar.update(len(rows) - bar.n)
                if stopping:
                    return


def _trial_records(out: Path) -> tuple[list[dict], int, int]:
    """The finished trials' rows, how many trials run now, how many attempts failed."""
    folder = out / TRIALS
    if not folder.is_dir():
        return [], 0, 0
    rows = [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]
    done = {p.stem for p in folder.glob("*.json")}
    running = sum(1 for p in folder.glob("*.running") if p.stem not in done)
    failed = sum(int(p.read_text() or 1) for p in folder.glob("*.failed"))
    return rows, running, failed
