VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all test-browser lint bench bench-compare clean

EXTRAS := .[dev,distributed,marl,mapd]

# uv installs the same resolution in about a sixth of pip's time (12 s against 50-90 s on the
# reference machine). The venv is made without pip (ensurepip alone takes 4 s): the system pip
# puts uv into it (pip >= 22.3's --python), and uv adds pip with the project for later use.
# Fallbacks: pip inside the venv fetches uv; where uv cannot be had or cannot resolve, pip
# installs the project.
$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv --without-pip $(VENV)
	( ( python3 -m pip --python $(PY) install -q uv || ( $(PY) -m ensurepip >/dev/null && $(PY) -m pip install -q uv ) ) \
	  && $(VENV)/bin/uv pip install -q --python $(PY) -e '$(EXTRAS)' pip ) \
	  || ( ( $(PY) -m pip --version >/dev/null 2>&1 || $(PY) -m ensurepip >/dev/null ) \
	       && $(PY) -m pip install -q --upgrade pip && $(PY) -m pip install -q -e '$(EXTRAS)' )
	touch $(STAMP)

demo: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(VENV)/bin/agvbench demo

# uv installs no bytecode, so with PYTHONDONTWRITEBYTECODE set (as in the reference sandbox)
# every test process (workers, the kernel warm-up, CLI and sweep subprocesses) compiled the
# same ~2900 library modules from source again: 24 s of CPU on a clean clone. The test run
# writes them once (into .venv and the gitignored __pycache__ folders); the install step
# does not compile all 10,000 files (uv --compile-bytecode: 25 s more, mostly never imported)
test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest

test-all: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -m ''

# the results site in headless Chromium (Debian: apt-get install -y chromium); screenshots of
# the index and one instance page go to results/browser/
test-browser: $(STAMP)
	AGVBENCH_REQUIRE_BROWSER=1 PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -m browser -n 0 -s \
	  tests/bench/test_site_browser.py

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

# CPU time of this process, not wall time: time the other processes take is not counted
BENCH_OPTS := --benchmark-only --benchmark-timer=time.process_time -p no:cacheprovider -o addopts=''

bench: $(STAMP)
	$(PY) -m pytest benchmarks $(BENCH_OPTS) --benchmark-autosave

BENCH_CURRENT ?= results/bench-current.json

# minima normalised by the calibration benchmark of the same session (benchmarks/compare.py)
bench-compare: $(STAMP)
	mkdir -p $(dir $(BENCH_CURRENT))
	$(PY) -m pytest benchmarks $(BENCH_OPTS) --benchmark-json=$(BENCH_CURRENT)
	$(PY) -m benchmarks.compare $(BENCH_CURRENT)

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
