"""Run directories keep what they hold: one live run per directory (its .lock), --force
starting an empty directory, no run written over without it, SIGTERM stopping like Ctrl+C,
temp files of killed writes deleted, and the system's errors as one line."""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from racer.cli import main
from racer.files import atomic_write, temp_of
from racer.training.history import History, HistoryWriter

TINY_EA = "[evolution]\npopulation = 4\ntracks_per_generation = 1\n\n" \
          "[run]\nmax_ticks = 100\nvalidate_every = 0\n"
TINY_TD3 = "[td3]\nwarmup = 20\nlearning_starts = 20\nbatch_size = 8\n" \
           "min_episode_updates = 0\nactor_hidden = [8]\ncritic_hidden = [8]\n\n" \
           "[run]\nmax_ticks = 40\nvalidate_every = 0\n"
EA_FILES = ["config.toml", "history.csv", "history.png", "model.npz", "state.npz"]
TD3_FILES = ["config.toml", "history.csv", "history.png", "model.pt", "state.npz"]


@pytest.fixture
def tiny(tmp_path) -> dict[str, str]:
    paths = {}
    for name, text in (("ea", TINY_EA), ("td3", TINY_TD3)):
        paths[name] = str(tmp_path / f"{name}.toml")
        Path(paths[name]).write_text(text)
    return paths


def racer(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "racer.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


def train_ea(config: str, out: Path, generations: int = 2, *more: str) -> int:
    return main(["train", "--config", config, "--generations", str(generations), "--seed",
                 "1", "--out", str(out), "--quiet", *more])


def one_line(stderr: str) -> str:
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    return stderr


def files(path: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(path.iterdir())}


def dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def scores(path: Path) -> list[list]:
    history = History.read_csv(path / "history.csv")
    keep = [c for c in history.columns if c != "wall_s"]
    return [[r[c] for c in keep] for r in history.rows]


# ------------------------------------------------------------------------ the lock


@pytest.fixture
def holder(tmp_path):
    """Start a process that takes the lock of a directory (racer's own code) and sleeps."""
    children = []

    def hold(path: Path) -> subprocess.Popen:
        code = ("import sys, time; from pathlib import Path; "
                "from racer.training.lock import take; take(Path(sys.argv[1])); "
                "print('locked', flush=True); time.sleep(120)")
        child = subprocess.Popen([sys.executable, "-c", code, str(path)],
                                 stdout=subprocess.PIPE, text=True)
        children.append(child)
        assert child.stdout.readline().strip() == "locked"
        return child

    yield hold
    for child in children:
        child.kill()
        child.wait()


def test_a_live_run_holds_its_directory_against_out_force_and_resume(tmp_path, tiny, holder,
                                                                     capsys):
    out = tmp_path / "run"
    assert train_ea(tiny["ea"], out) == 0
    before = files(out)
    child = holder(out)
    attempts = [["--config", tiny["ea"], "--out", str(out)],
                ["--config", tiny["ea"], "--out", str(out), "--force"],
                ["--resume", str(out), "--generations", "5"]]
    for args in attempts:
        capsys.readouterr()
        assert main(["train", "--quiet", *args]) == 2
        message = one_line(capsys.readouterr().err)
        assert str(out) in message and f"pid {child.pid}" in message
    assert {k: v for k, v in files(out).items() if k != ".lock"} == before
    child.kill()
    child.wait()  # now the lock is stale: the next run takes it over
    assert main(["train", "--resume", str(out), "--generations", "3", "--quiet"]) == 0
    assert len(History.read_csv(out / "history.csv")) == 3 and not (out / ".lock").exists()


def test_a_second_racer_train_process_is_refused_in_one_line(tmp_path, tiny, holder):
    out = tmp_path / "run"
    out.mkdir()
    child = holder(out)
    done = racer("train", "--config", tiny["ea"], "--out", str(out), "--force")
    assert done.returncode == 2
    assert f"{out}: a live run holds it (pid {child.pid})" in one_line(done.stderr)
    assert sorted(p.name for p in out.iterdir()) == [".lock"]


def test_a_stale_lock_is_taken_over_and_released_at_the_end(tmp_path, tiny):
    out = tmp_path / "run"
    out.mkdir()
    (out / ".lock").write_text(f"{dead_pid()} {socket.gethostname()}\n")
    assert train_ea(tiny["ea"], out) == 0
    assert sorted(p.name for p in out.iterdir()) == EA_FILES  # no lock left behind
    (out / ".lock").write_text(f"{dead_pid()} {socket.gethostname()}\n")
    assert main(["train", "--resume", str(out), "--generations", "3", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == EA_FILES


def test_a_lock_held_on_another_host_is_respected(tmp_path, tiny, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / ".lock").write_text("4242 some-other-host\n")
    assert train_ea(tiny["ea"], out) == 2
    assert "pid 4242 on host some-other-host" in one_line(capsys.readouterr().err)


def test_a_run_that_fails_releases_its_lock(tmp_path, tiny, capsys):
    out = tmp_path / "run"
    assert train_ea(tiny["ea"], out) == 0
    (out / "state.npz").write_bytes(b"not a zip")
    assert main(["train", "--resume", str(out), "--quiet"]) == 2
    assert "state.npz" in one_line(capsys.readouterr().err)
    assert not (out / ".lock").exists()


# ------------------------------------------------------------------------ --force and not


def test_force_starts_an_empty_directory_over_another_brains_run(tmp_path, tiny, capsys):
    out = tmp_path / "run"
    assert main(["train", "--config", tiny["ea"], "--generations", "2", "--out", str(out),
                 "--quiet"]) == 0
    for name in ("best.npz", "memory.npz", f".model.npz.{dead_pid()}.0123abcd.npz"):
        (out / name).write_bytes(b"an old run's")
    assert main(["train", "--brain", "td3", "--config", tiny["td3"], "--episodes", "1",
                 "--out", str(out), "--force", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == TD3_FILES
    capsys.readouterr()
    assert main(["eval", str(out), "--tracks", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == str(out / "model.pt")


def test_force_never_deletes_files_that_no_run_writes(tmp_path, tiny, capsys):
    out = tmp_path / "run"
    assert train_ea(tiny["ea"], out) == 0
    (out / "notes.txt").write_text("mine")
    (out / "plots").mkdir()
    before = sorted(p.name for p in out.iterdir())
    assert train_ea(tiny["ea"], out, 2, "--force") == 2
    message = one_line(capsys.readouterr().err)
    assert str(out) in message and "notes.txt" in message and "plots" in message
    assert sorted(p.name for p in out.iterdir()) == before


@pytest.mark.parametrize("present,needle", [
    (["state.npz", "model.npz"], "holds a run already; --resume it"),
    (["config.toml"], "holds a run already; --resume it"),
    (["notes.txt"], "not empty, and not a run's files (notes.txt)"),
])
def test_without_force_a_directory_with_anything_in_it_is_refused(tmp_path, tiny, present,
                                                                  needle):
    out = tmp_path / "run"
    out.mkdir()
    for name in present:
        (out / name).write_bytes(b"kept")
    done = racer("train", "--config", tiny["ea"], "--generations", "1", "--out", str(out))
    assert done.returncode == 2
    message = one_line(done.stderr)
    assert str(out) in message and needle in message and "--force" in message
    assert files(out) == {name: b"kept" for name in sorted(present)}


# ------------------------------------------------------------------------ SIGTERM, temp files


def test_sigterm_stops_a_td3_run_after_its_episode_like_ctrl_c(tmp_path, tiny):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "racer.cli", "train", "--brain", "td3", "--config",
         tiny["td3"], "--episodes", "100000", "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    history = out / "history.csv"
    while time.time() < deadline and not (
            history.exists() and len(history.read_text().splitlines()) >= 3):
        time.sleep(0.1)
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert "SIGTERM: stopping after this episode" in stderr and "generation" not in stderr
    rows = len(History.read_csv(history))
    with np.load(out / "state.npz") as state:
        assert int(state["index"]) == rows
    assert f"{rows} episodes" in stdout
    assert sorted(p.name for p in out.iterdir()) == TD3_FILES  # the plot; no lock


def wait_for_rows(history: Path, rows: int, drain=None) -> None:
    deadline = time.time() + 120
    while time.time() < deadline and not (
            history.exists() and len(history.read_text().splitlines()) > rows):
        if drain is not None:
            drain()
        time.sleep(0.1)


def test_sighup_stops_a_run_after_its_generation_like_sigterm(tmp_path, tiny):
    """kill -HUP, the output going to a pipe (or a log file): the run saves, draws and
    unlocks, and says why it stopped."""
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "racer.cli", "train", "--config", tiny["ea"], "--generations",
         "100000", "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_rows(out / "history.csv", 2)
    process.send_signal(signal.SIGHUP)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert "SIGHUP: stopping after this generation" in stderr and "Traceback" not in stderr
    rows = len(History.read_csv(out / "history.csv"))
    assert f"{rows} generations" in stdout
    assert sorted(p.name for p in out.iterdir()) == EA_FILES  # the plot; no lock


def test_a_closed_terminal_stops_a_run_with_everything_saved(tmp_path, tiny):
    """racer train in a terminal (a pty, its controlling terminal) that is closed: the
    kernel hangs it up and sends SIGHUP; every write to it fails from then on, the progress
    bar's and the last line's too, and the run still ends as after Ctrl+C, exit 0."""
    import fcntl
    import termios

    out = tmp_path / "run"
    terminal, side = os.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "racer.cli", "train", "--config", tiny["ea"], "--generations",
         "100000", "--out", str(out)], stdin=side, stdout=side, stderr=side,
        start_new_session=True, preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
    os.close(side)
    os.set_blocking(terminal, False)

    def drain() -> None:  # read what the bar writes, as a terminal does
        try:
            os.read(terminal, 1 << 16)
        except OSError:
            pass

    wait_for_rows(out / "history.csv", 2, drain)
    os.close(terminal)  # the window closed, the ssh session gone
    assert process.wait(timeout=120) == 0
    assert sorted(p.name for p in out.iterdir()) == EA_FILES
    with np.load(out / "state.npz") as state:
        assert int(state["index"]) == len(History.read_csv(out / "history.csv"))


def test_a_hang_up_stops_a_sweep_as_ctrl_c_does():
    """racer sweep leaves Ctrl+C to Ray Tune (SIGINT: stop the trials, keep the finished,
    report, exit 0); within it a SIGHUP raises that SIGINT, whichever handler holds it
    then (Tune's, or Python's KeyboardInterrupt before and after Tune's run). Measured on a
    real sweep of 4 trials: exit 0 in 7.5 s, the report written, no Ray process left
    (before: killed at once, exit -1, Ray's processes outliving it)."""
    from racer.cli.common import hang_up_as_ctrl_c

    asked, before = [], signal.getsignal(signal.SIGHUP)
    tune = signal.signal(signal.SIGINT, lambda signum, frame: asked.append(signum))
    try:
        with hang_up_as_ctrl_c():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.1)  # the handlers run between two bytecodes
        assert asked == [signal.SIGINT]
    finally:
        signal.signal(signal.SIGINT, tune)
    # Python's own Ctrl+C (a pytest-xdist worker ignores SIGINT: set it as a command has it)
    python = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt), hang_up_as_ctrl_c():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(1)
    finally:
        signal.signal(signal.SIGINT, python)
    assert signal.getsignal(signal.SIGHUP) == before


def test_temp_files_of_killed_writes_are_deleted_on_the_next_start(tmp_path, tiny):
    out = tmp_path / "run"
    assert train_ea(tiny["ea"], out) == 0
    names = []

    def record(temp: str) -> None:  # the name atomic_write gives its temp files
        names.append(Path(temp).name)
        Path(temp).write_text("x")

    atomic_write(out / "model.npz", record, suffix=".npz")
    assert temp_of(names[0]) == ("model.npz", os.getpid())
    killed = dead_pid()
    dead = [names[0].replace(str(os.getpid()), str(killed)),
            f".state.npz.{killed}.89abcdef.npz", f".config.toml.{killed}.0000ffff.tmp"]
    live = f".history.png.{os.getpid()}.12345678.png"  # a live process writes it
    for name in [*dead, live]:
        (out / name).write_text("half")
    assert main(["train", "--resume", str(out), "--generations", "3", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([live, *EA_FILES])


# ------------------------------------------------------------------------ the system's errors


def test_bad_out_paths_are_one_line_naming_the_path_and_the_reason(tmp_path, tiny):
    (tmp_path / "file").write_text("a regular file")
    cases = [(["--out", str(tmp_path / "file" / "run")], str(tmp_path / "file" / "run"),
              errno.ENOTDIR),
             (["--out", str(tmp_path / ("x" * 300))], "x" * 300, errno.ENAMETOOLONG),
             (["--out", ""], "--out ''", None),
             (["--resume", ""], "--resume ''", None)]
    for args, path, code in cases:
        done = racer("train", "--config", tiny["ea"], *args) if "--out" in args else \
            racer("train", *args)
        assert done.returncode == 2, done.stderr
        message = one_line(done.stderr)
        reason = "an empty path" if code is None else os.strerror(code)
        assert path in message and reason in message, message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ea.toml", "file", "td3.toml"]


def test_a_full_disk_is_one_line_and_the_run_resumes_as_if_unbroken(tmp_path, tiny, capsys,
                                                                    monkeypatch):
    whole, out = tmp_path / "whole", tmp_path / "run"
    assert train_ea(tiny["ea"], whole, 3) == 0
    real_savez, calls = np.savez, []

    def savez(*args, **kwargs):  # start: state; generation 0: model, state; 1: model fails
        calls.append(args[0])
        if len(calls) == 4:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_savez(*args, **kwargs)

    monkeypatch.setattr(np, "savez", savez)
    capsys.readouterr()
    assert train_ea(tiny["ea"], out, 3) == 2
    message = one_line(capsys.readouterr().err)
    assert f"{out / 'model.npz'}: {os.strerror(errno.ENOSPC)}" in message
    assert "racer train --resume" in message and not (out / ".lock").exists()
    assert not [p for p in out.iterdir() if temp_of(p.name)]
    monkeypatch.setattr(np, "savez", real_savez)
    assert main(["train", "--resume", str(out), "--quiet"]) == 0
    assert scores(out) == scores(whole)


def test_a_read_only_file_system_leaves_the_run_as_it_was(tmp_path, tiny, capsys,
                                                          monkeypatch):
    out = tmp_path / "run"
    assert train_ea(tiny["ea"], out) == 0
    before = files(out)
    real_open = os.open

    def read_only(path, flags, *args, **kwargs):
        if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), path)
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", read_only)
    capsys.readouterr()
    assert main(["train", "--resume", str(out), "--generations", "4", "--quiet"]) == 2
    message = one_line(capsys.readouterr().err)
    assert f"{out / '.lock'}: {os.strerror(errno.EROFS)}" in message
    monkeypatch.setattr(os, "open", real_open)
    assert files(out) == before
    assert main(["train", "--resume", str(out), "--generations", "3", "--quiet"]) == 0


def test_a_history_write_on_a_full_device_names_the_file():
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    with pytest.raises(OSError) as caught:
        HistoryWriter("/dev/full", ("index", "max", "mean"), overwrite=True)
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == "/dev/full"
