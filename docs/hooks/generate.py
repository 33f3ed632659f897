"""MkDocs hook: the parts of the site that are made from the code, at build time, so they
cannot drift from it. A page asks for one by a marker on a line of its own:

- ``<!-- cli-reference -->``: every sub-command of ``racer.cli.build_parser()``, its usage
  and a table of its arguments, as ``racer COMMAND --help`` prints them;
- ``<!-- keys -->``: the window's key table, ``keys_markdown()`` of racer's key map (the
  README holds the same table, and tests/test_app.py keeps it equal);
- ``<!-- quickstart -->``: the README's quick start, between its ``quickstart`` markers
  (tests/test_readme_commands.py runs every command in it);
- ``<!-- sweep-records -->``: the sweeps' records in docs/results/, one row a folder;

and ``{{ENV_ID}}`` / ``{{PROGRESS_ENV_ID}}`` anywhere become racer's gymnasium ids.
"""

from __future__ import annotations

import argparse
import functools
import html
import importlib
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent
README = DOCS.parent / "README.md"
WIDTH = 88
"""Columns of the usage lines (argparse would take the terminal's)."""


def on_page_markdown(markdown: str, page, config, files) -> str:
    for marker, make in (("cli-reference", cli_reference), ("keys", keys_table),
                         ("quickstart", quickstart), ("sweep-records", sweep_records)):
        tag = f"<!-- {marker} -->"
        if tag in markdown:
            markdown = markdown.replace(tag, make())
    if "{{" in markdown:
        import racer

        markdown = (markdown.replace("{{ENV_ID}}", racer.ENV_ID)
                    .replace("{{PROGRESS_ENV_ID}}", racer.PROGRESS_ENV_ID))
    return markdown


def cli_reference() -> str:
    from racer.cli import build_parser

    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    summary = {a.dest: a.help for a in subs._choices_actions}
    out = ["Every command below also takes `-h` / `--help`, which prints what this page "
           "shows.", "", fenced(narrow(parser).format_usage()), ""]
    for name, sub in subs.choices.items():
        sub = narrow(sub)
        line = summary.get(name) or ""
        out += [f"## racer {name}", "", escape(line[:1].upper() + line[1:]) + ".", ""]
        if sub.description:
            out += [escape(sub.description), ""]
        out += [fenced(sub.format_usage()), "", "| argument | what it is |", "|---|---|"]
        formatter = sub._get_formatter()
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            names = formatter._format_action_invocation(action)
            text = formatter._expand_help(action) if action.help else ""
            choices = [str(c) for c in action.choices or ()]
            if action.metavar and choices and not all(c in text for c in choices):
                text += f" (one of: {', '.join(choices)})"  # hidden behind the metavar
            if action.required and action.option_strings:
                text += " (required)"
            out.append(f"| `{names}` | {escape(text)} |")  # a | in a code span is safe
        out.append("")
    return "\n".join(out)


def narrow(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.formatter_class = functools.partial(argparse.HelpFormatter, width=WIDTH)
    return parser


def fenced(text: str) -> str:
    return "```text\n" + text.rstrip() + "\n```"


def escape(text: str) -> str:
    """Help text as literal markdown: no emphasis, no HTML, no table breaks."""
    text = html.escape(" ".join(text.split()), quote=False)
    return re.sub(r"([*_|\[\]`])", r"\\\1", text)


def keys_table() -> str:
    import pyglet

    # The key names only: no window, no GL context (pyglet would open a shadow window).
    pyglet.options["headless"] = True
    pyglet.options["shadow_window"] = False
    for module in ("racer.ui.keys", "racer.ui.keymap", "racer.ui.app"):
        try:
            return importlib.import_module(module).keys_markdown()
        except (ImportError, AttributeError):
            continue
    raise RuntimeError("no keys_markdown() in racer.ui.keys, racer.ui.keymap or racer.ui.app")


def quickstart() -> str:
    text = README.read_text(encoding="utf-8")
    start, end = "<!-- quickstart -->", "<!-- /quickstart -->"
    return text[text.index(start) + len(start):text.index(end)].strip()


def sweep_records() -> str:
    results = DOCS / "results"
    configs = DOCS.parent / "racer" / "configs" / "sweeps"
    rows = ["| sweep (its report) | spec | trials | curves | timing |", "|---|---|---|---|---|"]
    for folder in sorted(p for p in results.iterdir() if p.is_dir()):
        name = folder.name
        spec = (f"`configs/sweeps/{name}.toml`" if (configs / f"{name}.toml").is_file()
                else "an earlier racer's (its row in the results)")
        cells = [f"[{name}]({name}/summary.md)" if (folder / "summary.md").is_file() else name,
                 spec]
        cells += [f"[{file}]({name}/{file})" if (folder / file).is_file() else ""
                  for file in ("summary.csv", "curves.png", "timing.json")]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)
