# plasticrl: `make run` installs and runs a small default job; `make test` installs and runs the tests.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
CLI    := $(VENV)/bin/plasticrl
STAMP  := $(VENV)/.installed

.PHONY: install run test test-slow bench reproduce reproduce-quick report clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# A small default: the paper's protocol on mountain car at a reduced budget (seconds, after the first compile).
run: install
	$(CLI) task=mountain_car evolution.trials=2 evolution.generations=20 evaluation.trials=4 evaluation.episodes=200

test: install
	$(PY) -m pytest -q

test-slow: install
	$(PY) -m pytest -q -m slow

bench: install
	$(PY) benchmarks/run.py

# The paper's tables and figures, with our numbers beside the paper's: outputs/reproduce/<budget>/report.md.
# Rerunning either continues where it stopped.
reproduce-quick: install
	$(CLI) +experiment=reproduce_quick

reproduce: install
	$(CLI) +experiment=reproduce

# Redraw a report from existing parquet files, no simulation: make report DIR=outputs/reproduce/quick
DIR ?= outputs/reproduce/quick
report: install
	$(PY) -m plasticrl.report $(DIR)

clean:  # the environment and the compiled kernels; results in outputs/ are kept
	rm -rf $(VENV) multirun "$${XDG_CACHE_HOME:-$$HOME/.cache}/plasticrl"
