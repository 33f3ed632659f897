"""Files: atomic writes (a temporary file in the same directory, then a rename, so a reader
never sees half a file and a crash leaves the old one whole), and the one reader whose
faults all become a one-line RacerError naming the file."""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from racer.errors import RacerError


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
    except OSError as e:  # the file meant, not the temp file, names the fault
        temp.unlink(missing_ok=True)
        raise OSError(e.errno, e.strerror or short_reason(e), str(path)) from e
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


TEMP_NAME = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)\.[0-9a-f]{8}(\.[^.]+)?")
"""The name of atomic_write's temp files: .NAME.PID.HEX8SUFFIX (a killed write leaves one)."""


def temp_of(name: str) -> tuple[str, int] | None:
    """(the file it was for, the writer's pid) when ``name`` is an atomic_write temp file."""
    match = TEMP_NAME.fullmatch(name)
    return (match["name"], int(match["pid"])) if match else None


@contextmanager
def naming(path: str | os.PathLike[str]) -> Iterator[None]:
    """An OSError raised in the block that names no file (a full disk on write, say) names
    path."""
    try:
        yield
    except OSError as e:
        if e.filename is not None:
            raise
        raise OSError(e.errno, e.strerror or short_reason(e), str(path)) from e


def os_reason(error: OSError) -> str:
    """An OSError as one line: the file it names and the system's reason."""
    reason = error.strerror or short_reason(error)
    return f"{error.filename}: {reason}" if error.filename is not None else reason


def atomic_write_text(path: str | os.PathLike[str], text: str, sync: bool = False) -> None:
    """Write text (UTF-8) atomically; sync: fsync it before the rename."""
    def write(temp: str) -> None:
        with open(temp, "w", encoding="utf-8") as f:
            f.write(text)
            if sync:
                f.flush()
                os.fsync(f.fileno())

    atomic_write(path, write)


def read_bytes(path: str | os.PathLike[str], what: str,
               error: type[Exception] | None = None) -> bytes:
    """The bytes of file ``path``; for every fault ``error`` (RacerError by default) with a
    message naming the file: no such file, a directory (not ``what``, e.g. "a track file"),
    permission denied, or the system's reason."""
    error = error or RacerError
    try:
        with open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not {what}") from None
    except PermissionError:
        raise error(f"{path}: permission denied") from None
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror or short_reason(e)})") from None


def read_text(path: str | os.PathLike[str], what: str,
              error: type[Exception] | None = None) -> str:
    """The UTF-8 text of file ``path`` (a byte-order mark is dropped), as read_bytes; a file
    that is not UTF-8 raises ``error`` naming the offset of the first bad byte."""
    raw = read_bytes(path, what, error)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise (error or RacerError)(f"{path}: not UTF-8 text (bad byte at offset {e.start})"
                                    ) from None


def short_reason(error: BaseException, limit: int = 120) -> str:
    """A library's error message cut to its first line and ``limit`` characters (its type's
    name when it has none), for one-line user errors."""
    text = str(error).splitlines()[0].strip() if str(error).strip() else ""
    text = text or type(error).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def read_npz(path: str | os.PathLike[str], what: str,
             error: type[Exception] | None = None) -> dict:
    """The arrays of a numpy .npz file, loaded without pickle, as read_bytes; a file that is
    not an .npz raises ``error`` saying it is not ``what``."""
    import io
    import zipfile

    import numpy as np

    raw = read_bytes(path, what, error)
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as e:
        raise (error or RacerError)(f"{path}: not {what} ({short_reason(e)})") from None
