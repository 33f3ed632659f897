"""Atomic writes: a temporary file in the same directory, then a rename, so a reader never
sees half a file and a crash leaves the old one whole."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None],
                 suffix: str = "") -> None:
    """Call write(temp_path), then rename the temp file onto path. The temp file lies in
    path's directory and ends in suffix (numpy and matplotlib go by the ending)."""
    path = Path(path)
    fd, temp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        write(temp)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    def write(temp: str) -> None:
        with open(temp, "w", encoding="utf-8") as f:
            f.write(text)

    atomic_write(path, write)
