# racer's documentation site: `make docs` builds it into site/ (`mkdocs build --strict`, as
# `make test` does in CI); `.venv/bin/mkdocs serve` shows it at http://127.0.0.1:8000.
site_name: racer
site_description: Cars learn to race on random tile tracks, by an evolutionary algorithm or by TD3.
docs_dir: docs
site_dir: site

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle: {icon: material/brightness-7, name: dark mode}
    - scheme: slate
      primary: indigo
      toggle: {icon: material/brightness-4, name: light mode}

# The command line reference, the key table and the list of sweep records are made from
# the code at build time (racer.cli.build_parser, racer.ui's key map, docs/results/).
hooks:
  - docs/hooks/generate.py
# the home page's quick start is the README's (`mkdocs serve` rebuilds when it changes)
watch:
  - README.md

# docs/ also holds the scripts that make its figures and tables: they are not pages.
exclude_docs: |
  *.py
  hooks/
  __pycache__/

# Every link and anchor is checked: a broken one fails `mkdocs build --strict`.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

nav:
  - Home: index.md
  - The window: window.md
  - Command line: cli.md
  - Training and run directories: training.md
  - Reliability: reliability.md
  - The simulation: simulation.md
  - Gymnasium environment: env.md
  - Sweeps on Ray: sweeps.md
  - Results:
      - Racer against the paper: RESULTS.md
      - The sweeps' records: results/index.md
  - Performance: performance.md
  - Architecture and glossary: architecture.md
  - Adding a brain: brains.md
  - Troubleshooting: troubleshooting.md

not_in_nav: |
  results/*/summary.md
