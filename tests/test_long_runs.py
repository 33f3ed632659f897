"""Long runs (issue 27 §5): memory stays flat over EA generations, TD3 episodes and the
window's ticks (growth per unit after a warm-up, by tracemalloc: what Python and numpy
hold, not the allocator's noise), and a run asked to go on for ever is allowed, shows its
progress and ends cleanly on Ctrl+C. docs/memory_check.py measures the long versions
(docs/reliability.md quotes them)."""

from __future__ import annotations

import fcntl
import gc
import os
import signal
import struct
import subprocess
import sys
import termios
import time
import tracemalloc
from pathlib import Path

import pytest

from racer.config import load_config
from racer.track.generate import place_every_tile
from racer.training import train as training

TINY = {"ea": "[evolution]\npopulation = 4\ntracks_per_generation = 1\n\n"
              "[run]\nmax_ticks = 100\nvalidate_every = 0\n",
        "td3": "[td3]\nwarmup = 20\nlearning_starts = 20\nbatch_size = 8\n"
               "min_episode_updates = 0\nactor_hidden = [8]\ncritic_hidden = [8]\n\n"
               "[run]\nmax_ticks = 40\nvalidate_every = 0\n"}


def traced_after_gc() -> int:
    gc.collect()
    return tracemalloc.get_traced_memory()[0]


def growth_per_unit(brain: str, tmp_path: Path, warm_up: int, measured: int) -> float:
    """Bytes held more per generation or episode of a real run (train.start and go, as
    `racer train` runs it: its files written, history.png drawn), between the end of the
    warm-up and ``measured`` units later."""
    (tmp_path / "c.toml").write_text(TINY[brain])
    key = "generations" if brain == "ea" else "episodes"
    config = load_config(tmp_path / "c.toml").with_overrides(
        "run", brain=brain, **{key: warm_up + measured})
    held = {}

    def on_row(row: dict) -> None:
        done = row["index"] + 1
        if done in (warm_up, warm_up + measured):
            held[done] = traced_after_gc()

    place_every_tile()  # the tile cache's warm-up: 142 loops and ways round, about 3 MB
    run = training.start(training.settled(config, "test"), tmp_path / "run")
    run.run_dir.plot(run.session.history)  # matplotlib loaded before the count begins
    tracemalloc.start()  # before the first track: what a cache drops counts as it adds
    try:
        training.go(run, on_row=on_row)
    finally:
        tracemalloc.stop()
    return (held[warm_up + measured] - held[warm_up]) / measured


LEAK = 20_000
"""Bytes a generation or episode may add: what stays of one is its history row and its
races' records (about 1 kB), and the bounded caches (the World's last roads, the pack's
arrays) go up and down by up to 150 kB as their tracks' sizes vary. A
track and its road left behind each time would add about 110 kB (24 kB and 88 kB)."""


def test_ea_generations_hold_no_more_memory_than_their_records(tmp_path):
    assert growth_per_unit("ea", tmp_path, warm_up=10, measured=30) < LEAK


def test_td3_episodes_hold_no_more_memory_than_their_records(tmp_path):
    assert growth_per_unit("td3", tmp_path, warm_up=10, measured=20) < LEAK


@pytest.mark.usefixtures("headless_gl")
def test_the_window_holds_no_more_memory_as_its_ticks_go_on(tmp_path):
    """The real window headless at --speed 64 (43 ticks a frame, the track, the cars and
    every panel drawn), its EA learning. What stays after the warm-up is its generations'
    records and pyglet's vertex buffers growing to their size: 17 to 23 kB a 1000 ticks
    here. A pyglet Label left behind each frame would add about 550 kB (24 kB each, 23
    frames), a Line 120 kB. Over 720,000 ticks (5 simulated hours) the peak RSS grew 0.1%
    (docs/memory_check.py)."""
    from test_window import make_app

    place_every_tile()
    app = make_app(tmp_path, brain="ea", speed=64)
    tracemalloc.start()  # before its first track
    try:
        app.run_frames(ticks=2_000)
        start, ticks = traced_after_gc(), app.race.ticks_run
        app.run_frames(ticks=ticks + 4_000)
        held, ticks = traced_after_gc() - start, app.race.ticks_run - ticks
        app.close()
    finally:
        tracemalloc.stop()
    assert held / ticks * 1000 < 60_000


def test_a_redrawn_history_figure_is_freed_at_once(tmp_path):
    """A figure is a web of reference cycles holding its Agg buffer in C memory, which
    tracemalloc does not see: left to Python's collector it stayed, 1.5 MB a redraw (the
    heap grew by 25 MB over EA generations 100 to 400 of the default preset)."""
    from matplotlib.figure import Figure

    from racer.training.history import History, plot_history

    history = History(("index", "max", "mean", "wall_s"))
    for i in range(300):
        history.append({"index": i, "max": i % 40, "mean": i % 40 / 2, "wall_s": 0.3})
    gc.collect()
    gc.disable()  # no collection but the one plot_history makes
    try:
        for _ in range(3):
            plot_history(history, tmp_path / "history.png", title="ea")
            assert not [o for o in gc.get_objects() if type(o) is Figure]
    finally:
        gc.enable()


# ------------------------------------------------------------- asking for a very long run


def in_a_terminal(command: list[str]) -> tuple[subprocess.Popen, int]:
    """command on a pseudo-terminal of 100 x 24 (a bar needs its width), and the
    terminal's end to read from."""
    ours, theirs = os.openpty()
    fcntl.ioctl(theirs, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    process = subprocess.Popen(command, stdin=theirs, stdout=theirs, stderr=theirs)
    os.close(theirs)
    os.set_blocking(ours, False)
    return process, ours


def read_until(process: subprocess.Popen, terminal: int, wanted: bytes | None,
               seconds: float) -> bytes:
    """What the terminal shows until ``wanted`` appears (or the process ends, or the time
    is up)."""
    shown, deadline = b"", time.time() + seconds
    while time.time() < deadline and process.poll() is None and (
            wanted is None or wanted not in shown):
        try:
            shown += os.read(terminal, 1 << 16)
        except (BlockingIOError, OSError):
            time.sleep(0.05)
    return shown


def rest_of(terminal: int) -> bytes:
    """What is left to read on a terminal whose process has ended."""
    shown = b""
    while True:
        try:
            chunk = os.read(terminal, 1 << 16)
        except (BlockingIOError, OSError):  # all read (EIO: the other end is closed)
            return shown
        if not chunk:
            return shown
        shown += chunk


def interrupted(process: subprocess.Popen, terminal: int) -> str:
    process.send_signal(signal.SIGINT)
    code = process.wait(timeout=60)
    shown = rest_of(terminal).decode(errors="replace")
    os.close(terminal)
    assert code == 130, shown
    assert "Traceback" not in shown and shown.count("racer:") == 1, shown
    return shown


def test_a_race_of_100000_laps_shows_its_progress_and_stops_on_ctrl_c():
    process, terminal = in_a_terminal(
        [sys.executable, "-m", "racer", "race", "--pursuit", "--laps", "100000", "--headless"])
    shown = read_until(process, terminal, b"ticks/s", 240)
    assert b"racing:" in shown and b"/180000000" in shown  # 45 s a lap, 40 ticks a second
    assert "racer: interrupted" in interrupted(process, terminal)


@pytest.mark.usefixtures("headless_gl")
def test_a_headless_play_of_10_to_the_12_ticks_starts_and_stops_on_ctrl_c():
    """Nothing is sized by --ticks: it starts as a short one does."""
    code = ("import sys; from racer.cli import main; print('started', flush=True); "
            "sys.exit(main(sys.argv[1:]))")
    process, terminal = in_a_terminal(
        [sys.executable, "-c", code, "play", "--headless", "--ticks", str(10**12)])
    read_until(process, terminal, b"started", 120)
    time.sleep(3)  # in main: importing, opening the window or racing
    assert process.poll() is None
    assert "racer: interrupted" in interrupted(process, terminal)
