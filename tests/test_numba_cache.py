"""An install racer cannot write to: the compiled code's cache goes where it can be written
(the user's NUMBA_CACHE_DIR, numba's own folders, a private temporary folder) or nowhere,
and every command runs (issue 27 §3)."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from racer import numba_cache
from racer.car import fast

RACER = Path(numba_cache.__file__).parent
NOBODY = 65534


def test_every_package_with_cached_compiled_code_is_checked():
    cached = {p.relative_to(RACER).parts[0] for p in RACER.rglob("*/*.py")
              if re.search(r"njit\(cache=(fast\.)?CACHE\b", p.read_text())}
    assert cached == set(numba_cache.COMPILED_PACKAGES)


def unwritable(tmp_path: Path) -> Path:
    """A folder that cannot be made, even by root: its parent is a file."""
    (tmp_path / "file").write_text("")
    return tmp_path / "file" / "folder"


def test_a_users_own_numba_cache_dir_is_kept(tmp_path):
    environ = {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    assert numba_cache.choose(environ, [unwritable(tmp_path)]) == (True, None)
    assert environ == {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}


def test_numbas_own_folders_are_used_where_they_can_be_written(tmp_path):
    assert numba_cache.choose({}, [tmp_path / "__pycache__"]) == (True, None)
    environ = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    assert numba_cache.choose(environ, [unwritable(tmp_path)]) == (True, None)


@pytest.fixture
def nowhere_of_numbas(tmp_path, monkeypatch):
    """Neither the package's __pycache__ nor numba's user-wide folder can be written; the
    temporary directory is tmp_path/temp."""
    (tmp_path / "temp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "temp"))
    environ = {"XDG_CACHE_HOME": str(unwritable(tmp_path))}
    return environ, [unwritable(tmp_path)]


def test_else_a_folder_of_the_users_own_in_the_temporary_directory(tmp_path,
                                                                   nowhere_of_numbas):
    cache, folder = numba_cache.choose(*nowhere_of_numbas)
    assert cache and folder == str(tmp_path / "temp" / f"racer-numba-{os.getuid()}")
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700
    assert numba_cache.choose(*nowhere_of_numbas) == (True, folder)  # the same, next time


@pytest.mark.parametrize("planted", ["a link", "world-writable", "another user's"])
def test_a_temporary_folder_someone_else_could_write_is_not_used(tmp_path, planted,
                                                                 nowhere_of_numbas):
    folder = tmp_path / "temp" / f"racer-numba-{os.getuid()}"
    if planted == "a link":
        (tmp_path / "elsewhere").mkdir()
        folder.symlink_to(tmp_path / "elsewhere")
    else:
        folder.mkdir()
        folder.chmod(0o777)
        if planted == "another user's":
            if os.geteuid() != 0:
                pytest.skip("only root can give a folder away")
            folder.chmod(0o700)
            os.chown(folder, NOBODY, NOBODY)
    assert numba_cache.choose(*nowhere_of_numbas) == (False, None)  # compiled, not cached


def run_as_nobody(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}",
                           "--clear-groups", *command], capture_output=True, text=True,
                          **kwargs)


@pytest.fixture
def shared_tmp():
    """A folder another user can reach (pytest's tmp_path lies in root's 0700 folders)."""
    root = Path(tempfile.mkdtemp(prefix="racer-read-only-"))
    root.chmod(0o755)
    yield root
    shutil.rmtree(root)  # root removes what nobody made, read-only folders too


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0 or not shutil.which(
    "setpriv"), reason="needs root and setpriv to run as another user")
def test_a_read_only_install_runs_for_a_user_without_a_writable_home(shared_tmp):
    """`racer bench sim` as nobody, racer imported from a read-only copy of the package,
    HOME missing: numba raised "cannot cache function" there before racer chose a cache
    folder. The folder is seeded with the checkout's cache (numba keys an entry by the
    source's content, so the copy's entries are the same), else it would compile for tens
    of seconds."""
    if run_as_nobody([sys.executable, "-c", "import numba"], cwd="/").returncode != 0:
        pytest.skip("nobody cannot run this Python")
    install, temp = shared_tmp / "install", shared_tmp / "temp"
    shutil.copytree(RACER, install / "racer", ignore=shutil.ignore_patterns("__pycache__"))
    for path in [install, *install.rglob("*")]:
        path.chmod(path.stat().st_mode & ~0o222)
    temp.mkdir()
    temp.chmod(0o777)  # the temporary directory, where nobody may make its cache folder
    folder = temp / f"racer-numba-{NOBODY}"
    folder.mkdir(mode=0o700)
    for package in numba_cache.COMPILED_PACKAGES:  # numba's folder for each module
        copy = install / "racer" / package
        cached = folder / f"{package}_{hashlib.sha1(str(copy).encode()).hexdigest()}"
        cached.mkdir()
        for entry in (RACER / package / "__pycache__").glob("*.nb[ic]"):
            shutil.copy(entry, cached / entry.name)
    for path in [folder, *folder.rglob("*")]:
        os.chown(path, NOBODY, NOBODY)
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": "/nonexistent",
           "TMPDIR": str(temp), "PYTHONPATH": str(install)}
    where = run_as_nobody([sys.executable, "-c", "import os, racer.car.fast as f; print("
                           "f.__file__, os.environ['NUMBA_CACHE_DIR'], f.CACHE)"],
                          cwd="/", env=env, timeout=300)
    assert where.stdout.split() == [str(install / "racer/car/fast.py"), str(folder), "True"]
    done = run_as_nobody([sys.executable, "-m", "racer", "bench", "sim", "--seconds", "0.2"],
                         cwd="/", env=env, timeout=600)
    assert done.returncode == 0 and "cannot cache" not in done.stderr, done.stderr
    assert "car_steps_per_s" in done.stdout
