"""One live run per directory: the run holds DIR/.lock while it lives.

The lock is made with ``os.open(O_CREAT | O_EXCL)``, so of two runs that start together only
one makes it; it holds ``PID HOST`` of the run. A lock whose process is gone (no live
process of that pid on this host) is stale, left by a run that was killed: the next run
takes it over. The run removes its lock when it ends, however it ends.
"""

from __future__ import annotations

import os
import secrets
import socket
import time
from pathlib import Path

from racer.errors import RacerError

LOCK = ".lock"
STARTING_S = 5.0
"""A lock this young without a readable pid may be one whose run is writing it now."""


class RunLock:
    """The lock a live run holds on its directory; release() removes it."""

    def __init__(self, path: Path) -> None:
        self.path: Path | None = path

    def release(self) -> None:
        """Remove the lock (when it is still this process's); again: nothing."""
        if self.path is not None and holder(self.path) == (os.getpid(), host()):
            self.path.unlink(missing_ok=True)
        self.path = None


def take(directory: Path) -> RunLock:
    """Lock ``directory`` (it exists) for this process; RacerError naming the directory
    and the pid when a live run holds it. OSError when the lock cannot be written."""
    path = directory / LOCK
    for _ in range(5):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            _clear_if_stale(path, directory)
            continue
        try:
            with os.fdopen(fd, "w") as file:
                file.write(f"{os.getpid()} {host()}\n")
        except OSError as e:  # a full disk: no lock, and an error that names it
            path.unlink(missing_ok=True)
            raise OSError(e.errno, e.strerror, str(path)) from e
        return RunLock(path)
    raise RacerError(f"{directory}: other runs keep taking its {LOCK}; try again")


def host() -> str:
    return socket.gethostname()


def holder(path: Path) -> tuple[int, str] | None:
    """(pid, host) from a lock file; None when it is missing or holds no such line."""
    return _parse(_read(path))


def _parse(text: str | None) -> tuple[int, str] | None:
    parts = (text or "").split()
    if len(parts) != 2 or not parts[0].isdigit():
        return None
    return int(parts[0]), parts[1]


def alive(pid: int) -> bool:
    """Whether a process of this pid runs on this host (a zombie counts as gone)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    stat = _read(Path(f"/proc/{pid}/stat"))
    return stat is None or stat.rsplit(")", 1)[-1].split()[:1] != ["Z"]


def _clear_if_stale(path: Path, directory: Path) -> None:
    """Remove the lock at path when its run is gone; RacerError when it lives."""
    text = _read(path)
    if text is None:
        return  # its run just ended
    found = _parse(text)
    if found is None:
        if time.time() - _mtime(path) < STARTING_S:
            raise RacerError(f"{directory}: another run is starting in it ({LOCK} is new)")
    elif found[1] != host() or alive(found[0]):
        pid, on = found
        where = "" if on == host() else f" on host {on}"
        raise RacerError(f"{directory}: a live run holds it (pid {pid}{where}); wait for it "
                         f"to end or stop it, or pick another --out")
    _remove_if_unchanged(path, text)


def _remove_if_unchanged(path: Path, seen: str) -> None:
    """Remove the stale lock that read ``seen``. It is moved aside first (one rename wins):
    should it be a lock another run took meanwhile, it goes back."""
    aside = path.with_name(f".{LOCK}.{os.getpid()}.{secrets.token_hex(4)}.stale")
    try:
        os.rename(path, aside)
    except FileNotFoundError:
        return
    if _read(aside) != seen:
        try:
            os.link(aside, path)
        except FileExistsError:
            pass
    aside.unlink(missing_ok=True)


def _read(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except (FileNotFoundError, NotADirectoryError):
        return None


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except FileNotFoundError:
        return 0.0
