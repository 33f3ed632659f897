"""The package as it installs: the wheel carries the presets and the sprites, the sprites
load through importlib.resources, `racer --version` and `python -m racer` work. The wheel
installed into a fresh venv and run from outside the checkout: .ci/wheel_check."""

from __future__ import annotations

import importlib.resources
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import racer

CHECKOUT = Path(__file__).parent.parent


def test_version_prints_racer_and_its_version():
    done = subprocess.run([sys.executable, "-m", "racer", "--version"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and done.stdout == f"racer {racer.__version__}\n"
    assert racer.__version__ == "0.1.0"


def test_python_m_racer_is_the_command_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "racer", "--help"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.startswith("usage: racer")
    assert "train" in done.stdout and "--version" in done.stdout


def test_the_sprites_load_through_importlib_resources(tmp_path, monkeypatch):
    pyglet = pytest.importorskip("pyglet")
    from racer.ui.world import render

    monkeypatch.chdir(tmp_path)  # nothing is looked up from the working directory
    assert render.ASSETS == importlib.resources.files("racer") / "assets"
    for name, size in (("car.png", (64, 36)), ("icon.png", (64, 64))):
        assert (render.ASSETS / name).is_file()
        image = render.load_image(name)
        assert isinstance(image, pyglet.image.AbstractImage)
        assert (image.width, image.height) == size


def test_the_wheel_carries_the_presets_the_sweeps_and_the_sprites(tmp_path):
    """pip wheel --no-deps --no-build-isolation of a copy of the sources (no stale build/
    of the checkout gets in): seconds, no network."""
    pytest.importorskip("setuptools")
    src = tmp_path / "src"
    shutil.copytree(CHECKOUT / "racer", src / "racer",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(CHECKOUT / name, src / name)
    env = {**os.environ, "PIP_NO_INDEX": "1"}
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                           "--no-build-isolation", "-w", str(tmp_path / "dist"), str(src)],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    wheel, = (tmp_path / "dist").glob("racer-0.1.0-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        metadata = archive.read("racer-0.1.0.dist-info/METADATA").decode()
    shipped = {f"racer/configs/{p.name}" for p in (CHECKOUT / "racer/configs").glob("*.toml")}
    shipped |= {f"racer/configs/sweeps/{p.name}"
                for p in (CHECKOUT / "racer/configs/sweeps").glob("*.toml")}
    assert {"racer/assets/car.png", "racer/assets/icon.png", "racer/configs/ea_paper.toml",
            "racer/configs/sweeps/td3_5cars.toml", "racer/__main__.py",
            "racer/presets.py"} <= names
    assert shipped <= names
    assert not any("__pycache__" in n or n.startswith(("tests/", "configs/", "assets/"))
                   for n in names)
    assert "License-Expression: MIT" in metadata and "Version: 0.1.0" in metadata
