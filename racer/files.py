"""Files: atomic writes (a temporary file in the same directory, then a rename, so a reader
never sees half a file and a crash leaves the old one whole), and the one reader whose
faults all become a one-line RacerError naming the file."""

from __future__ import annotations

import math
import os
import re
import secrets
import stat
import sys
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
               error: type[Exception] | None = None, limit: int | None = None) -> bytes:
    """The bytes of file ``path``; for every fault ``error`` (RacerError by default) with a
    message naming the file: an empty path, no such file, a directory, a FIFO, a device or
    a socket (not ``what``, e.g. "a track file": only regular files are read, so nothing
    waits for a writer or reads without end), permission denied, larger than ``limit``
    bytes (when given), or the system's reason. The file is looked at (stat) before it is
    opened and again (fstat) after: opened with O_NONBLOCK, a FIFO swapped in between
    does not block either."""
    error = error or RacerError
    name = os.fspath(path)
    if not name:
        raise error(f"'': an empty path; allowed: the path of {what}")
    try:
        _regular(os.stat(path), path, what, error)
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
        with os.fdopen(fd, "rb") as f:
            size = _regular(os.fstat(f.fileno()), path, what, error).st_size
            if limit is not None and size > limit:
                raise error(too_large(path, what, limit))
            if limit is None:
                raw = f.read()
            else:  # read(n) allocates n bytes first: ask for no more than the file holds
                raw = f.read(min(size, limit) + 1)
                if len(raw) > size:  # it grew since fstat
                    raw += f.read(limit + 1 - len(raw))
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except NotADirectoryError:
        raise error(f"{path}: no such file (a part of the path is not a directory)") from None
    except PermissionError:
        raise error(f"{path}: permission denied") from None
    except ValueError:  # os.stat's "embedded null byte"
        raise error(f"{name!r}: a path holding a NUL byte; allowed: the path of {what}"
                    ) from None
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror or short_reason(e)})") from None
    if limit is not None and len(raw) > limit:  # a file that grew meanwhile
        raise error(too_large(path, what, limit))
    return raw


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def _regular(status: os.stat_result, path, what: str, error: type[Exception]
             ) -> os.stat_result:
    """status, when it is a regular file's; else ``error`` saying what the file is."""
    if not stat.S_ISREG(status.st_mode):
        kind = next((k for test, k in _KINDS if test(status.st_mode)), "not a regular file")
        raise error(f"{path}: is {kind}, not {what}; allowed: a regular file")
    return status


def too_large(path: str | os.PathLike[str], what: str, limit: int) -> str:
    """The message for a file over ``limit`` bytes."""
    return f"{path}: too large; allowed: {what} of at most {limit / 2**20:g} MB"


def read_text(path: str | os.PathLike[str], what: str,
              error: type[Exception] | None = None, limit: int | None = None) -> str:
    """The UTF-8 text of file ``path`` (a byte-order mark is dropped), as read_bytes; a file
    that is not UTF-8 raises ``error`` naming the offset of the first bad byte."""
    raw = read_bytes(path, what, error, limit)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise (error or RacerError)(f"{path}: not UTF-8 text (bad byte at offset {e.start})"
                                    ) from None


def short_reason(error: BaseException, limit: int = 120) -> str:
    """A library's error message as one short phrase, for one-line user errors: its first
    line, cut after its first sentence when that is longer than ``limit`` characters, and
    at a word's end when the sentence is too (its type's name when it has no message)."""
    text = str(error).splitlines()[0].strip() if str(error).strip() else ""
    text = text or type(error).__name__
    if len(text) > limit and ". " in text:
        text = text[: text.index(". ")]
    if len(text) > limit:
        text = text[: limit - 4].rsplit(" ", 1)[0] + " ..."
    return text


FLOAT_LIMIT = sys.float_info.max
"""The largest magnitude a number in a file may have: a float64's (about 1.8e308)."""


class JsonError(ValueError):
    """Why a text is not JSON racer reads, as one short phrase."""


def parse_json(text: str):
    """json.loads of ``text``, every fault a JsonError of one phrase: the parser's message
    and place, nesting too deep, or an integer too large for a float. (json reads
    ``1e400`` as inf, which the readers' finiteness checks refuse, but a 400-digit integer
    as a Python int, which float() and numpy refuse with OverflowError; past 4,300 digits
    int() itself refuses it.)"""
    import json

    def whole(literal: str) -> int:
        digits = literal.lstrip("-")
        if len(digits) > 309 or abs(value := int(literal)) > FLOAT_LIMIT:
            shown = literal if len(literal) <= 24 else f"{literal[:12]}... ({len(digits):,} digits)"
            raise JsonError(f"the integer {shown} is too large; allowed: numbers of "
                            f"magnitude at most {FLOAT_LIMIT:.2g}")
        return value

    try:
        return json.loads(text, parse_int=whole)
    except json.JSONDecodeError as e:
        raise JsonError(f"{e.msg} at line {e.lineno} column {e.colno}") from None
    except RecursionError:
        raise JsonError("nested too deeply") from None


def read_npz(path: str | os.PathLike[str], what: str,
             error: type[Exception] | None = None, limit: int | None = None) -> dict:
    """The arrays of a numpy .npz file, loaded without pickle, as read_bytes; ``limit``: the
    most bytes the file and its arrays unpacked may hold. A file that is not an .npz raises
    ``error`` saying it is not ``what`` and why. Each array's header is read before the
    array: one that holds Python objects, or claims more data than its entry in the file
    holds (or than ``limit``), is refused before anything is allocated."""
    import io
    import zipfile
    import zlib

    import numpy as np

    error = error or RacerError
    raw = read_bytes(path, what, error, limit)
    try:
        if not raw.startswith(b"PK"):
            raise _NotNpz(_not_a_zip(raw))
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            _check_entries(archive, len(raw), limit)
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except _NotNpz as e:
        raise error(f"{path}: not {what} ({e})") from None
    except MemoryError:
        raise error(f"{path}: not {what} (its arrays do not fit in memory)") from None
    except (OSError, ValueError, EOFError, KeyError, RuntimeError, NotImplementedError,
            zipfile.BadZipFile, zlib.error) as e:
        raise error(f"{path}: not {what} ({short_reason(e)})") from None


class _NotNpz(Exception):
    """Why a file is not an .npz racer reads."""


NO_PICKLES = "racer never loads pickles"
DEFLATE_RATIO = 1100
"""Deflate unpacks at most about 1032 bytes from one: an entry claiming more is damaged."""


def _not_a_zip(raw: bytes) -> str:
    if not raw:
        return "an empty file, 0 bytes"
    if raw.startswith(b"\x93NUMPY"):
        return "a single .npy array, not an .npz archive of them"
    if raw.startswith(b"\x80"):
        return f"a Python pickle; {NO_PICKLES}"
    return "not an .npz archive (a zip of .npy arrays)"


def zip_sizes(archive, size: int, limit: int | None) -> str | None:
    """Why a zip archive of ``size`` bytes would unpack to too much, read from its directory
    alone (nothing is unpacked): an entry claiming more bytes than deflate can make of its
    compressed ones (a zip bomb, or damage), or entries over ``limit`` bytes in all; else
    None."""
    total = 0
    for info in archive.infolist():
        if info.compress_size > size or info.file_size > DEFLATE_RATIO * info.compress_size + 64:
            return f"entry {info.filename!r} claims {info.file_size:,} bytes: damaged"
        total += info.file_size
        if limit is not None and total > limit:
            return (f"its entries unpack to over {limit / 2**20:g} MB; allowed: at most "
                    f"{limit / 2**20:g} MB")
    return None


def _check_entries(archive, size: int, limit: int | None) -> None:
    """Refuse (_NotNpz) an archive whose entries claim more bytes than they can hold, more
    than ``limit`` in all, or arrays of Python objects."""
    problem = zip_sizes(archive, size, limit)
    if problem is not None:
        raise _NotNpz(problem)
    for info in archive.infolist():
        name = info.filename.removesuffix(".npy")
        with archive.open(info) as entry:
            header = _npy_header(entry)
        if header is None:
            continue  # not an array: numpy returns its bytes
        shape, dtype = header
        if dtype.hasobject:
            raise _NotNpz(f"array {name!r} holds Python objects; {NO_PICKLES}")
        if math.prod(shape) * dtype.itemsize > info.file_size:
            raise _NotNpz(f"array {name!r} claims shape {shape} but its entry holds "
                          f"{info.file_size:,} bytes: truncated or damaged")


def _npy_header(entry):
    """(shape, dtype) of an .npy stream, or None when it is not one."""
    from numpy.lib import format as npy

    try:
        version = npy.read_magic(entry)
    except ValueError:
        return None
    readers = {(1, 0): npy.read_array_header_1_0, (2, 0): npy.read_array_header_2_0}
    if version not in readers:
        raise _NotNpz(f".npy format version {version}; allowed: 1.0 or 2.0")
    shape, _, dtype = readers[version](entry)
    return shape, dtype
