"""The README is a front door and the docs site (mkdocs.yml, docs/) is whole: it builds
strictly, its nav lists every page, the README links every page, the command line
reference covers every command and option, the window page shows the key map, and the
architecture page names every package."""

from __future__ import annotations

import argparse
import fnmatch
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).parent.parent
DOCS = CHECKOUT / "docs"
README = CHECKOUT / "README.md"

needs_mkdocs = pytest.mark.skipif(
    importlib.util.find_spec("material") is None,
    reason="the docs extra (mkdocs, mkdocs-material) is not installed")


def hook():
    spec = importlib.util.spec_from_file_location("docs_hook", DOCS / "hooks" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def nav_pages() -> list[str]:
    yaml = pytest.importorskip("yaml")
    config = yaml.safe_load((CHECKOUT / "mkdocs.yml").read_text(encoding="utf-8"))

    def walk(items):
        for item in items:
            value = next(iter(item.values())) if isinstance(item, dict) else item
            yield from (walk(value) if isinstance(value, list) else [value])

    return list(walk(config["nav"])), config.get("not_in_nav", "").split()


def test_the_readme_is_a_front_door():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert "](docs/window.png)" in text
    assert "make run" in text and "make test" in text
    assert "## Quick start" in text and "## Keys" in text and "## Results" in text


def test_the_readme_links_every_page_of_the_site_and_each_link_resolves():
    text = README.read_text(encoding="utf-8")
    links = set(re.findall(r"\]\(docs/([^)#]+\.md)(?:#[^)]*)?\)", text))
    assert all((DOCS / page).is_file() for page in links), links
    pages, _ = nav_pages()
    assert set(pages) - {"results/index.md"} <= links, set(pages) - links


def test_the_nav_lists_every_page():
    pages, hidden = nav_pages()
    assert all((DOCS / page).is_file() for page in pages)
    for path in DOCS.rglob("*.md"):
        page = path.relative_to(DOCS).as_posix()
        assert page in pages or any(fnmatch.fnmatch(page, p) for p in hidden), (
            f"docs/{page} is in no nav: add it to mkdocs.yml")


@needs_mkdocs
def test_the_site_builds_strictly(tmp_path):
    """A broken link or anchor, or a page in no nav, is a warning, and --strict fails on it."""
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], cwd=CHECKOUT, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stdout + done.stderr
    cli = (tmp_path / "site" / "cli" / "index.html").read_text(encoding="utf-8")
    assert "usage: racer train" in cli
    home = (tmp_path / "site" / "index.html").read_text(encoding="utf-8")
    assert "runs/ea" in home  # the README's quick start, made part of the home page


def test_the_command_line_reference_covers_every_command_and_option():
    from racer.cli import build_parser

    reference = hook().cli_reference()
    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert subs.choices
    for name, sub in subs.choices.items():
        assert f"## racer {name}\n" in reference
        for action in sub._actions:
            for option in action.option_strings:
                assert option in reference, (name, option)
    assert "<!-- cli-reference -->" in (DOCS / "cli.md").read_text(encoding="utf-8")


def test_the_window_page_shows_the_key_map():
    """The page's table is the hook's, the hook's is the README's, and tests/test_app.py
    holds the README's to the key map. The hook runs in a process of its own: it sets
    pyglet's options, which this process's window tests must not inherit."""
    assert "<!-- keys -->" in (DOCS / "window.md").read_text(encoding="utf-8")
    done = subprocess.run([sys.executable, "-c", "import generate; print(generate.keys_table())"],
                          cwd=DOCS / "hooks", capture_output=True, text=True, timeout=120,
                          env={k: v for k, v in os.environ.items() if k != "DISPLAY"})
    if done.returncode and "EGL" in done.stderr + done.stdout:
        pytest.skip("no headless OpenGL here")
    assert done.returncode == 0, done.stderr
    table = done.stdout.strip()
    assert table.startswith("| key | what it does |") and "| `Esc` |" in table
    assert table in README.read_text(encoding="utf-8")


def test_the_architecture_page_names_every_package_and_module_and_the_glossary():
    text = (DOCS / "architecture.md").read_text(encoding="utf-8")
    root = CHECKOUT / "racer"
    for path in sorted(root.iterdir()):
        if path.is_dir() and (path / "__init__.py").is_file():
            assert f"racer/{path.name}/" in text, f"racer/{path.name}/ is not on the page"
        elif path.suffix == ".py" and not path.name.startswith("__"):
            assert path.name in text, f"racer/{path.name} is not on the page"
    glossary = text[text.index("## Glossary"):]
    for word in ("brain", "agent", "driver", "learner", "session", "lineup"):
        assert re.search(rf"^{word}\n:   ", glossary, re.M), f"no glossary entry: {word}"
