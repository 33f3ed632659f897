"""Where numba keeps the code it compiles: a folder racer can write, chosen before numba is
imported (numba reads ``NUMBA_CACHE_DIR`` when it is imported; racer/car/fast.py, the one
module that imports numba first, calls :func:`setup`).

numba caches each ``@njit(cache=True)`` function beside its module, in ``__pycache__/``,
else in its user-wide folder (``$XDG_CACHE_HOME/numba``, ``~/.cache/numba``), else in
``NUMBA_CACHE_DIR`` when that is set (which it tries first). Where it can write none of
them (a system-wide install run by a user whose ``$HOME`` is read-only or missing) every
compiled function raises ``RuntimeError: cannot cache function`` as it is defined. So:

1. ``NUMBA_CACHE_DIR`` set by the user is kept as it is;
2. where numba's own folders can be written (the checkout's or venv's ``__pycache__``, or
   the user-wide folder), nothing changes;
3. else ``NUMBA_CACHE_DIR`` is set to a folder of this user's own under the temporary
   directory, ``racer-numba-UID`` (mode 0700; one that another user made, or that is a
   link, is not used: a cache entry is code that runs);
4. else nothing is cached (:data:`CACHE` is False; the compiled functions are passed
   ``cache=CACHE``): every run compiles again, tens of seconds, and runs the same.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Iterable, MutableMapping
from pathlib import Path

COMPILED_PACKAGES = ("agents", "car", "env", "track")
"""racer's packages with numba-compiled modules (``cache=CACHE``; a test holds the list)."""


def writable(folder: str | os.PathLike[str]) -> bool:
    """Whether numba could cache in folder: made if missing, a file written and removed
    there (numba's own test, ``_CacheLocator.ensure_cache_path``). Write permission alone
    says nothing for root, or on a read-only file system."""
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def numba_user_wide(environ: MutableMapping[str, str]) -> Path:
    """numba's user-wide cache folder on Linux (appdirs' user_cache_dir for "numba")."""
    base = environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return Path(base) / "numba"


def private_temp_folder() -> Path | None:
    """This user's own racer-numba-UID under the temporary directory, made 0700 if missing;
    None where there is no temporary directory, or the folder there is not one this user
    alone owns and writes (another user could have put code in it), or cannot be written."""
    try:
        temp = tempfile.gettempdir()
    except OSError:  # FileNotFoundError: no usable temporary directory at all
        return None
    if os.path.realpath(temp) == os.path.realpath(os.getcwd()):
        return None  # gettempdir's last resort: do not litter the user's working folder
    user = os.getuid() if hasattr(os, "getuid") else os.getlogin()
    folder = Path(temp) / f"racer-numba-{user}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = os.lstat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(info.st_mode) or (info.st_mode & 0o022):
        return None
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        return None
    return folder if writable(folder) else None


def choose(environ: MutableMapping[str, str],
           in_tree: Iterable[str | os.PathLike[str]]) -> tuple[bool, str | None]:
    """(whether to cache, the NUMBA_CACHE_DIR to set or None to leave it) for the folders
    numba would cache racer's modules in (``in_tree``: their ``__pycache__`` folders)."""
    in_tree = tuple(in_tree)
    mine = environ.get("NUMBA_CACHE_DIR")
    if mine:  # the user's choice; numba goes on to its own folders where it cannot write
        return writable(mine) or all(map(writable, in_tree)) \
            or writable(numba_user_wide(environ)), None
    if all(map(writable, in_tree)) or writable(numba_user_wide(environ)):
        return True, None
    folder = private_temp_folder()
    return (True, str(folder)) if folder is not None else (False, None)


def setup() -> bool:
    """Choose (once a process) and set NUMBA_CACHE_DIR before numba is imported; where
    numba was imported already, set its config too. Returns whether to cache."""
    global CACHE
    if CACHE is None:
        here = Path(__file__).parent
        CACHE, folder = choose(os.environ, (here / p / "__pycache__" for p in COMPILED_PACKAGES))
        if folder is not None:
            os.environ["NUMBA_CACHE_DIR"] = folder  # child processes (Ray's workers) too
            config = sys.modules.get("numba.core.config")
            if config is not None:
                config.CACHE_DIR = folder
    return CACHE


CACHE: bool | None = None
"""Whether numba caches racer's compiled functions (set by :func:`setup`)."""
