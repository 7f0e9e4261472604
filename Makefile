# gearplay: the README's two commands.
#   make demo  - create .venv, install, run the paper reproduction (results/paper)
#   make test  - create/update .venv, install, run the default test set (two pytest workers: most of
#                the time is numba compiling loops, which the workers share through numba's disk cache)
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.gearplay-installed
TEST_WORKERS ?= 2

.PHONY: demo test install bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile -e ".[test]"
	@touch $(STAMP)

install: $(STAMP)

demo: install
	$(BIN)/gearplay paper --out results/paper
	@echo "outputs: results/paper/report.html, results/paper/report.md, results/paper/test1/, results/paper/test2/"

test: install
	$(BIN)/python -m pytest -n $(TEST_WORKERS)

bench: install
	$(BIN)/gearplay bench --out benchmarks/results.md

clean:
	rm -rf $(VENV) results build src/*.egg-info
