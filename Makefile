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

# uv (from PyPI, into the venv) installs the same versions as pip in ~4 s instead of ~30 s; pip does it
# alone when uv cannot be had (no network to PyPI, an unsupported platform).
$(STAMP): pyproject.toml | $(BIN)/python
	@if $(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile uv >/dev/null 2>&1 \
	    && $(BIN)/python -m uv pip install --quiet --python $(BIN)/python -e ".[test]"; then :; else \
	  $(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile -e ".[test]"; fi
	@touch $(STAMP)

install: $(STAMP)

demo: install
	$(BIN)/gearplay paper --out results/paper
	@echo "outputs: results/paper/report.html, results/paper/report.md, results/paper/test1/, results/paper/test2/"

# Python's byte-code cache is switched on for the tests even where the environment turns it off
# (PYTHONDONTWRITEBYTECODE=1): otherwise every worker and every subprocess a test starts compiles
# numpy, scipy, matplotlib, numba and gearplay from source again (15 s of pytest's collection alone).
test: install
	env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest -n $(TEST_WORKERS)

bench: install
	$(BIN)/gearplay bench --out benchmarks/results.md

clean:
	rm -rf $(VENV) results build src/*.egg-info
