"""The presets: the config files racer ships (``racer/configs/*.toml``, package data), by name.

A preset's name is its file's name without ``.toml``: ``racer train --config ea_paper`` is
``racer/configs/ea_paper.toml`` from any working directory, checkout or installed wheel
(``configs/`` at the checkout's top is a link to the same folder). ``racer train
--list-configs`` lists them. The sweep specs racer ran lie beside them in ``sweeps/``.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

from racer.errors import ConfigError

PRESETS = files("racer") / "configs"
"""The folder of the presets, found through importlib.resources (a wheel installs it
unpacked, so it is a folder on disk)."""


def names() -> list[str]:
    """Every preset's name, sorted."""
    return sorted(p.name.removesuffix(".toml") for p in PRESETS.iterdir()
                  if p.name.endswith(".toml") and p.is_file())


def is_name(text: str | os.PathLike[str]) -> bool:
    """Whether ``text`` has the form of a preset's name rather than a path: no folder, no
    ``.toml`` suffix (``ea_paper``, not ``ea_paper.toml`` or ``configs/ea_paper``)."""
    text = os.fspath(text)
    return bool(text) and "/" not in text and os.sep not in text and not text.endswith(".toml")


def resolve(text: str | os.PathLike[str], what: str) -> Path:
    """The file that a --config value (or a sweep's base) names: a file that exists, else
    the preset of that name. A name that is neither raises ConfigError listing the presets
    (``what`` is the setting, e.g. "--config"); a path that does not exist comes back as it
    is, for its reader to say so."""
    path = Path(text)
    if path.is_file() or not is_name(text):
        return path
    if os.fspath(text) in names():
        return Path(os.fspath(PRESETS / f"{os.fspath(text)}.toml"))
    raise ConfigError(f"{what} {os.fspath(text)}: neither a file nor a preset; presets: "
                      + ", ".join(names()) + " (or a path to a TOML file)")


def summary(name: str) -> str:
    """What the preset is, in a few words: the opening of its leading comment, up to the
    first ": ", "; " or ". " outside brackets that ends a clause of at least 16 characters
    ("DDPG: TD3's machinery with one critic, ..." gives more than "DDPG")."""
    lines = (PRESETS / f"{name}.toml").read_text(encoding="utf-8").splitlines()
    comment = []
    for line in lines:
        if not line.startswith("#"):
            break
        comment.append(line.lstrip("#").strip())
    text, depth = " ".join(comment), 0
    for i, char in enumerate(text):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if depth == 0 and char in ":;." and text[i + 1:i + 2] in (" ", "") and i >= 16:
            return text[:i]
    return text
