"""``racer sweep``: a sweep's trials run on Ray Tune, on a local Ray cluster of this
machine's cores or, with an address, on an existing cluster, unchanged.

A trial is one training run (training/train.py, the very run ``racer train`` makes) in
DIR/runs/setting<k>-seed<s>, then ``racer eval`` of its model on the held-out tracks. Ray
keeps the experiment's state in DIR/ray: a failing trial is retried (sweep.retries), the
others go on; Ctrl+C stops with every finished trial kept, and ``--resume`` continues
without redoing them (nor starting Ray when every trial has finished). The report comes
from the trials' own records in DIR/trials, not from Ray's (which a full disk leaves
unreadable). Before Ray starts, the whole spec is checked (Spec.check), and an address to
answer as a Ray cluster does: ray.init itself waits without end for one that does not. Ray
is imported only here, only when a sweep runs.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import sys
import time
from pathlib import Path

from racer.agents import registry
from racer.errors import RacerError
from racer.files import atomic_write_text, os_reason, read_text, short_reason
from racer.training import train
from racer.training.evaluate import evaluate, evaluation_tracks
from racer.training.history import History
from racer.training.rundir import TRACK
from racer.training.sweep import Spec, trial_name, trial_row, write_report

TRIALS = "trials"
"""DIR/trials: <trial>.json, the row of each finished trial (the summary's source),
<trial>.running while one runs, <trial>.failed its failed attempts and the last one's error
as JSON ({"attempts": 2, "error": "..."}; a bare count before racer wrote the error)."""
PROBE_SECONDS = 5.0
"""How long the check of an --address waits to connect, and then for the cluster's answer."""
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
    except BaseException as error:
        _record_failure(records / f"{name}.failed", error)
        raise
    finally:
        (records / f"{name}.running").unlink(missing_ok=True)
    atomic_write_text(records / f"{name}.json", json.dumps(row))
    return row


def _record_failure(path: Path, error: BaseException) -> None:
    """Count a failed attempt in path, with its error as one line; on a full disk (which may
    be the error) nothing is written, and the trial's own error goes on to Ray."""
    attempts = _failure(path)[0] + 1
    try:
        atomic_write_text(path, json.dumps({"attempts": attempts, "error": _one_line(error)}))
    except OSError:
        pass


def _one_line(error: BaseException) -> str:
    """An error of a trial as the CLI would print it: a user's or the system's as its
    message, any other with its type's name."""
    if isinstance(error, OSError):
        return os_reason(error)
    if isinstance(error, RacerError) and str(error):
        return str(error).splitlines()[0]
    return f"{type(error).__name__}: {short_reason(error, 200)}"


def _failure(path: Path) -> tuple[int, str | None]:
    """(failed attempts, the last one's error) of a trial's .failed record; (0, None) when
    there is none or it cannot be read."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return 0, None
    if isinstance(data, int) and not isinstance(data, bool):  # a count, as racer wrote before
        return max(data, 0), None
    if isinstance(data, dict) and type(data.get("attempts")) is int:
        error = data.get("error")
        return max(data["attempts"], 0), error if isinstance(error, str) else None
    return 0, None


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
    trials, finished, failed, settings (see sweep.settings_summary), out. The spec and the
    address are checked first: RacerError, and nothing made, for either."""
    spec.check()
    address = cluster_address(address)
    out = out.resolve()
    _check_out(out, spec_text, resume)
    if resume and _left(spec, out) == 0:  # every trial has finished: nothing for Ray to do
        return report(spec, out)
    # Ray's own tables and its TensorBoard / CSV loggers: our bar and report say it all.
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    os.environ.setdefault("TUNE_DISABLE_AUTO_CALLBACK_LOGGERS", "1")
    import ray
    from ray import tune

    local = address == "local"
    if workers is None and local:  # a cluster: as many as it has cores for
        workers = (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                   else os.cpu_count() or 1)
    try:
        ray.init(address=address, num_cpus=workers if local else None,
                 include_dashboard=False, log_to_driver=False, logging_level="ERROR",
                 runtime_env={"env_vars": {"RAY_CHDIR_TO_TRIAL_DIR": "0"}})
    except ConnectionError as error:  # "auto" with no cluster on this machine, say
        raise RacerError(f"--address {address}: {short_reason(error)}") from None
    # Tune logs each failed attempt's traceback (and "Trials did not complete"): the report
    # names each failed trial in one line instead.
    tune_log = logging.getLogger("ray.tune")
    level = tune_log.level
    tune_log.setLevel(logging.CRITICAL)
    try:
        trainable = tune.with_resources(
            tune.with_parameters(run_trial, spec=spec, out=str(out)), {"cpu": 1})
        storage = out / "ray"
        if resume:
            try:
                tuner = tune.Tuner.restore(str(storage / EXPERIMENT), trainable,
                                           resume_unfinished=True, restart_errored=True)
            except Exception as error:  # Ray's own state there is gone or damaged
                raise RacerError(f"{storage / EXPERIMENT}: Ray cannot resume the sweep from "
                                 f"it ({type(error).__name__}: {short_reason(error)})"
                                 ) from None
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
        tune_log.setLevel(level)
        ray.shutdown()
    return report(spec, out, grid)


ADDRESS_ALLOWED = ("local, auto, HOST:PORT (a Ray cluster's head, e.g. 10.0.0.5:6379) or "
                   "ray://HOST:PORT")
HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
"""HTTP/2's client preface and an empty SETTINGS frame: a gRPC server (Ray's GCS, Ray
Client's server) answers with a SETTINGS frame of its own."""


def cluster_address(address: str | None) -> str:
    """The Ray address a sweep runs on: ``address`` (--address), else RAY_ADDRESS, else
    "local" (a new Ray instance of this machine's cores, never a cluster that happens to run
    here, which ray.init's own default would join). "auto" (the cluster started on this
    machine), HOST:PORT (a cluster's head, as ``ray start --head`` prints it) or
    ray://HOST:PORT (Ray Client) must answer as Ray does, within PROBE_SECONDS to connect
    and as long again to answer, since ray.init waits without end for one that does not:
    RacerError, one line, for an address that is malformed or where nothing answers."""
    name = "--address"
    if address is None and os.environ.get("RAY_ADDRESS"):
        address, name = os.environ["RAY_ADDRESS"], "RAY_ADDRESS"
    if address is None or address == "local":
        return "local"
    host, port = _host_port(address, name)
    if host is not None:
        _answers(host, port, f"{name} {address}")
    return address


def _host_port(address: str, name: str) -> tuple[str | None, int]:
    """(host, port) of a HOST:PORT or ray://HOST:PORT address (a bracketed IPv6 host too);
    for "auto", of the cluster this machine runs when Ray knows one, else (None, 0) (and
    ray.init says there is none). RacerError for anything else."""
    if address == "auto":
        return _auto_address(name)
    rest = address.removeprefix("ray://")
    host, colon, port = rest.rpartition(":")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if (not colon or not host or not port.isdigit() or not 1 <= int(port) <= 65535
            or len(host) > 253 or any(c.isspace() or c in "/?#@[]" for c in host)):
        raise RacerError(f"{name} {address!r}: not a Ray address; allowed: {ADDRESS_ALLOWED}")
    return host, int(port)


def _auto_address(name: str) -> tuple[str | None, int]:
    """The head of the cluster started on this machine, from the file Ray keeps of it, as
    ray.init finds it for "auto"; RacerError when there is none; (None, 0) when this Ray
    cannot say (its private helper moved: ray.init finds it then)."""
    try:
        from ray._private.services import canonicalize_bootstrap_address

        found = canonicalize_bootstrap_address("auto")
    except ConnectionError:
        raise RacerError(f"{name} auto: no Ray cluster runs on this machine; start one "
                         "(ray start --head), or leave --address out for a local cluster of "
                         "this machine's cores") from None
    except Exception:  # a Ray whose private helper moved or changed
        return None, 0
    host, _, port = str(found or "").rpartition(":")
    return (host, int(port)) if host and port.isdigit() else (None, 0)


def _answers(host: str, port: int, what: str) -> None:
    """RacerError unless a gRPC server (a Ray cluster's head) accepts a connection at
    host:port and answers HTTP/2's preface, each within PROBE_SECONDS."""
    import socket

    advice = ("start one there (ray start --head), or leave --address out for a local "
              "cluster of this machine's cores")
    head = b""
    try:
        with socket.create_connection((host, port), timeout=PROBE_SECONDS) as connection:
            connection.settimeout(PROBE_SECONDS)
            connection.sendall(HTTP2_PREFACE)
            while len(head) < 9:
                chunk = connection.recv(9 - len(head))
                if not chunk:
                    break
                head += chunk
    except TimeoutError:
        raise RacerError(f"{what}: no Ray cluster answers there (nothing within "
                         f"{PROBE_SECONDS:g} s); {advice}") from None
    except OSError as error:
        raise RacerError(f"{what}: no Ray cluster answers there "
                         f"({error.strerror or short_reason(error)}); {advice}") from None
    if len(head) < 9 or head[3] != 4:  # not an HTTP/2 frame of type SETTINGS
        raise RacerError(f"{what}: something answers there, but not a Ray cluster (it speaks "
                         f"no gRPC); {advice}")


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


def report(spec: Spec, out: Path, grid=None) -> dict:
    """summary.csv, summary.md and curves.png from the finished trials' records; each trial
    that failed (its record in DIR/trials says so, or Ray's ResultGrid ``grid``) is named on
    stderr with its error, one line each."""
    rows, _, _ = _trial_records(out)
    histories: dict[int, list[History]] = {}
    for row in rows:
        path = out / "runs" / trial_name(row["setting"], row["seed"]) / "history.csv"
        histories.setdefault(row["setting"], []).append(History.read_csv(path))
    failures = _failures(spec, out, grid, {(r["setting"], r["seed"]) for r in rows})
    for name, (attempts, error) in sorted(failures.items()):
        tries = f" ({attempts} attempts)" if attempts > 1 else ""
        print(f"racer: trial {name} failed{tries}: {error}", file=sys.stderr)
    unit = registry.of_config(spec.config(0, spec.seeds[0])).unit
    settings = write_report(spec, out, rows, histories, unit)
    return {"trials": len(spec.trials), "finished": len(rows), "failed": len(failures),
            "settings": settings, "out": str(out)}


def _failures(spec: Spec, out: Path, grid, finished: set) -> dict[str, tuple[int, str]]:
    """The trials that failed and did not finish: name -> (attempts, the last error). The
    error is the trial's own record's; Ray's, read back from its files, only where there is
    none (a full disk: then reading Ray's may fail too, an EOFError)."""
    errored = {}
    for result in grid or ():
        try:
            error, config = result.error, result.config
        except Exception as reading:  # whatever Ray's reader raises
            error = (f"Ray could not read its error back ({type(reading).__name__}: "
                     f"{short_reason(reading)}; a full disk?)")
            config = getattr(result, "config", None)
        if error is not None and isinstance(config, dict):
            errored[(int(config["setting"]), int(config["seed"]))] = error
    failures = {}
    for trial in spec.trials:
        if trial in finished:
            continue
        name = trial_name(*trial)
        attempts, error = _failure(out / TRIALS / f"{name}.failed")
        if error is None and trial in errored:
            lines = str(errored[trial]).strip().splitlines() or [repr(errored[trial])]
            error = lines[-1][:300]
        if attempts or trial in errored:
            failures[name] = (max(attempts, 1),
                              error or "its error was not recorded (a full disk?)")
    return failures


def _left(spec: Spec, out: Path) -> int:
    """How many of the spec's trials have no record of a finished run in out."""
    done = {p.stem for p in (out / TRIALS).glob("*.json")}
    return sum(1 for trial in spec.trials if trial_name(*trial) not in done)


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
    failed = sum(_failure(p)[0] for p in folder.glob("*.failed"))
    return rows, running, failed
