"""Every command the README shows runs: the shell lines of its code blocks (the quick start,
which the docs' home page shows too), each through the venv's `racer` in a fresh folder,
exit status 0. `make run` and `make test` are the README's own two commands and are not
run here.

Two kinds of command cannot run as shown, and the README says what to add to them, which is
exactly what this test adds: a window (`racer play`, `racer race`) where there is no screen,
and training at full length. The README shows both forms, the full one in its code block
and the additions in the text beside it; the test holds the text to these additions."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).parent.parent
README = CHECKOUT / "README.md"
HOME_PAGE = CHECKOUT / "docs" / "index.md"

PLAY_HEADLESS = "--headless --ticks 200 --speed max"
"""What the README says to add to `racer play` without a screen."""
HURRY = {"ea": "--generations 5", "td3": "--episodes 5", "ddpg": "--episodes 5"}
"""The sizes the README offers "in a hurry", by brain: what the test trains with."""


def code_blocks(text: str) -> list[str]:
    """The bodies of the ```sh (or bash, console, shell) blocks, in order."""
    return re.findall(r"^```(?:sh|bash|shell|console)\n(.*?)^```", text, re.S | re.M)


def commands(text: str) -> list[list[str]]:
    """Each line of the shell blocks as argv, comments dropped; `make` lines left out."""
    lines = [shlex.split(line, comments=True) for block in code_blocks(text)
             for line in block.splitlines()]
    return [argv for argv in lines if argv and argv[0] != "make"]


def quickstart(text: str) -> str:
    start, end = text.index("<!-- quickstart -->"), text.index("<!-- /quickstart -->")
    return text[start:end]


def runnable(argv: list[str]) -> list[str]:
    """The command as the test runs it: headless where it would open a window, at the
    README's hurry size where it trains."""
    command, args = argv[1] if len(argv) > 1 else "play", list(argv[2:])
    if command == "play" and "--headless" not in args:
        args += PLAY_HEADLESS.split()
    elif command == "race" and "--headless" not in args:
        args = [a for a in args if a != "--human"] + ["--headless"]
    elif command == "train":
        brain = args[args.index("--brain") + 1] if "--brain" in args else "ea"
        for flag in ("--generations", "--episodes"):
            if flag in args:
                i = args.index(flag)
                del args[i:i + 2]
        args += HURRY[brain].split()
    return [command, *args]


def racer_executable() -> str:
    here = Path(sys.executable).parent / "racer"
    found = str(here) if here.exists() else shutil.which("racer")
    assert found, "no racer command next to this Python or on PATH"
    return found


def test_the_readme_shows_racer_commands_and_the_home_page_shows_the_same_quick_start():
    shown = commands(README.read_text(encoding="utf-8"))
    assert shown and all(argv[0] == "racer" for argv in shown), (
        "a command that is not racer's: teach this test to run it", shown)
    assert "<!-- quickstart -->" in HOME_PAGE.read_text(encoding="utf-8")  # made from the README's
    assert not commands(HOME_PAGE.read_text(encoding="utf-8")), (
        "docs/index.md shows commands of its own beside the README's quick start: run them here")


def test_the_readme_says_what_this_test_adds():
    text = " ".join(quickstart(README.read_text(encoding="utf-8")).split())
    assert f"`{PLAY_HEADLESS}` to `racer play`" in text
    assert "`--headless` to `racer race`, without `--human`" in text
    for size in sorted(set(HURRY.values())):
        assert f"`{size}`" in text


def test_every_command_of_the_readme_runs(tmp_path, headless_gl):
    """In the README's order (train before eval and race), with small sizes: about 20 to 40
    s in all, most of it starting Python, numba's cached code and torch."""
    racer = racer_executable()
    env = {**os.environ, "RACER_HOME": str(tmp_path / "home")}
    env.pop("DISPLAY", None)
    done = set()
    for argv in commands(README.read_text(encoding="utf-8")):
        args = runnable(argv)
        if tuple(args) in done:
            continue
        done.add(tuple(args))
        result = subprocess.run([racer, *args], cwd=tmp_path, env=env, capture_output=True,
                                text=True, timeout=300)
        assert result.returncode == 0, (shlex.join(argv), shlex.join(args),
                                        result.stdout[-2000:], result.stderr[-2000:])


@pytest.mark.parametrize(("shown", "run"), [
    ("racer play --brain ea", f"play --brain ea {PLAY_HEADLESS}"),
    ("racer play --headless --ticks 40", "play --headless --ticks 40"),
    ("racer race runs/a --pursuit --human", "race runs/a --pursuit --headless"),
    ("racer train --brain ea --generations 50 --out r", "train --brain ea --out r --generations 5"),
    ("racer train --brain td3 --out r", "train --brain td3 --out r --episodes 5"),
    ("racer eval runs/a", "eval runs/a"),
])
def test_what_the_test_runs_for_a_command_shown(shown, run):
    assert runnable(shlex.split(shown)) == run.split()
