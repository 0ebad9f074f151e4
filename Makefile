VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all lint bench bench-compare clean

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev,distributed,marl]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/agvbench demo

test: $(STAMP)
	$(PY) -m pytest

test-all: $(STAMP)
	$(PY) -m pytest -m ''

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) -m pytest bench/timing --benchmark-only --benchmark-autosave -p no:cacheprovider -o addopts=''

BENCH_CURRENT ?= results/bench-current.json

# minima normalised by the calibration benchmark of the same session (bench/timing/compare.py)
bench-compare: $(STAMP)
	mkdir -p $(dir $(BENCH_CURRENT))
	$(PY) -m pytest bench/timing --benchmark-only -p no:cacheprovider -o addopts='' \
		--benchmark-json=$(BENCH_CURRENT)
	$(PY) -m bench.timing.compare $(BENCH_CURRENT)

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
