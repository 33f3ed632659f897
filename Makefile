# The README's two commands: `make run` and `make test`. Both create .venv on first use.
# `make docs` builds the documentation site (mkdocs.yml, docs/) into site/.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test docs bench wheel-check clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	# torch 2.13.0 first: it is the CPU build on this machine's disk; any other spec
	# could pull a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev,sweep,docs]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/racer $(ARGS)

test: $(STAMP)
	$(BIN)/ruff check racer tests docs/hooks
	$(BIN)/pytest -n auto --dist loadfile
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

# the site, strictly: a broken link, anchor or page left out of the nav fails the build
# (NO_MKDOCS_2_WARNING quiets Material's banner about its end of life, not our warnings)
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

bench: $(STAMP)
	$(BIN)/racer bench sim

# the wheel in a fresh venv, run from outside the checkout (CI runs it after make test)
wheel-check:
	bash .ci/wheel_check

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis site
