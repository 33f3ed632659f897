# The README's two commands: `make run` and `make test`. Both create .venv on first use.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench wheel-check clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	# torch 2.13.0 first: it is the CPU build on this machine's disk; any other spec
	# could pull a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev,sweep]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/racer $(ARGS)

test: $(STAMP)
	$(BIN)/ruff check racer tests
	$(BIN)/pytest

bench: $(STAMP)
	$(BIN)/racer bench sim

# the wheel in a fresh venv, run from outside the checkout (CI runs it after make test)
wheel-check:
	bash .ci/wheel_check

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
