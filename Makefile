# One entry point per job. `make test` installs on first use, so a fresh clone needs nothing else.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
DATA   ?= $(if $(ROADTRACK_DATA),$(ROADTRACK_DATA),../shared/data)

.PHONY: install test lint bench clean

install: $(STAMP)

# trackeval and its test peers are installed with --no-deps: trackeval hard-requires
# opencv-python, which clashes with the headless build we depend on.
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	$(PY) -m pip install -q --no-deps trackeval==1.3.0
	touch $(STAMP)

test: install
	$(PY) -m pytest -q

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: install
	$(VENV)/bin/harness bench score --data-root $(DATA)

clean:
	rm -rf $(VENV) build dist *.egg-info
