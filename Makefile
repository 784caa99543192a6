# Two commands a new machine needs, each doing its own setup:
#   make optimize   BKA on the paper scenario (the main job), results in results/paper
#   make test       ruff and the test suite
#   make bench      the benchmarks, tables under benchmarks/results/
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: optimize test bench clean

$(VENV)/.core: pyproject.toml
	python3 -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install -e .
	touch $@

# The RL extra needs torch; its CPU build goes in first, or pip takes a CUDA build of GBs.
$(VENV)/.full: $(VENV)/.core
	$(PIP) install torch==2.13.0
	$(PIP) install -e ".[dev,rl]"
	touch $@

optimize: $(VENV)/.core
	$(VENV)/bin/aubo-kite optimize --out results/paper

test: $(VENV)/.full
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

$(VENV)/.bench: $(VENV)/.core
	$(PIP) install -e ".[bench]"
	touch $@

bench: $(VENV)/.bench
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) results
