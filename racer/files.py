"""Atomic writes: a temporary file in the same directory, then a rename, so a reader never
sees half a file and a crash leaves the old one whole."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None],
                 suffix: str = ".tmp") -> None:
    """Call write(temp_path), then rename the temp file onto path. The temp file lies in
    path's directory and ends in suffix (numpy and matplotlib go by the ending); the writer
    creates it, so it gets the usual permissions (mkstemp's would be 0600)."""
    path = Path(path)
    temp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}{suffix}")
    try:
        write(str(temp))
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str, sync: bool = False) -> None:
    """Write text (UTF-8) atomically; sync: fsync it before the rename."""
    def write(temp: str) -> None:
        with open(temp, "w", encoding="utf-8") as f:
            f.write(text)
            if sync:
                f.flush()
                os.fsync(f.fileno())

    atomic_write(path, write)
