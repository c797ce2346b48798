# One entry point per job. Every target installs on first use, so a fresh clone needs nothing else.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
DATA   ?= $(if $(ROADTRACK_DATA),$(ROADTRACK_DATA),../shared/data)
# Benchmarks and tests run single-threaded (conventions.md, "Timing").
THREADS := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1

.PHONY: install demo test lint bench clean

install: $(STAMP)

# Test-only references, installed with --no-deps: trackeval hard-requires opencv-python (it
# clashes with our headless build), pyrvo an unrelated simulator, filterpy matplotlib.
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	$(PY) -m pip install -q --no-deps trackeval==1.3.0 pyrvo==0.4.3 filterpy==2.0.0
	touch $(STAMP)

demo: install
	$(VENV)/bin/harness demo --out results/demo

test: install
	$(THREADS) $(PY) -m pytest -q

lint: install
	$(VENV)/bin/ruff check .

bench: install
	$(THREADS) $(VENV)/bin/harness bench --scorer --data-root $(DATA) --json results/bench/scorer.json

clean:
	rm -rf $(VENV) build dist *.egg-info results/demo results/bench
