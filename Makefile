# plasticrl: `make run` installs and runs a small default job; `make test` installs and runs the tests.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
CLI    := $(VENV)/bin/plasticrl
STAMP  := $(VENV)/.installed

.PHONY: install lint run test test-slow rules bench-quick bench reproduce reproduce-quick study continuous report clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# A small default: the paper's protocol on mountain car at a reduced budget (seconds, after the first compile).
run: install
	$(CLI) task=mountain_car evolution.trials=2 evolution.generations=20 evaluation.trials=4 evaluation.episodes=200

# The linter (ruff's pyflakes rules) first: it finds an undefined name on a path no test takes, in a second.
lint: install
	$(VENV)/bin/ruff check plasticrl tests benchmarks examples

# The tests run on every core (pytest-xdist), one test file per worker so that a file's tests share their compiled kernels.
test: install lint
	$(PY) -m pytest -q -n auto --dist loadfile

test-slow: install
	$(PY) -m pytest -q -n auto --dist loadfile -m slow

bench: install
	$(PY) benchmarks/run.py

# A smoke run of the bench's cheap sections with short timings (.ci/run runs it after the tests, so the bench
# cannot rot); the lanes, paths, sync and abcd sections compile kernels of their own and run in make bench only.
bench-quick: install
	$(PY) benchmarks/run.py --quick --sections trial population memo sarsa evolution gym --json outputs/bench/bench_quick.json

# The paper's tables and figures, with our numbers beside the paper's: outputs/reproduce/<budget>/report.md.
# Rerunning either continues where it stopped.
reproduce-quick: install
	$(CLI) +experiment=reproduce_quick

reproduce: install
	$(CLI) +experiment=reproduce

# The study: readings x tasks x seeds at the paper's scale, one folder per cell, resumable (outputs/study/study.md).
# Narrow it with Hydra's sweep syntax: make study ARGS="task=acrobot +reading=default,sync seed=0,1,2"
ARGS ?=
study: install
	$(CLI) +experiment=study $(ARGS)

# Continuous control (issue 35; docs/continuous.md): the shared Eq. 3 rule, per-synapse ABCD and a static network on
# Pendulum-v1 and MuJoCo's HalfCheetah-v5 (the mujoco extra, in .[dev]), 3 seeds, each tested on the training body and
# a changed one; resumable. Then the cells, U-tests and the lifetime figure in outputs/continuous/.
continuous: install
	PATH="$(abspath $(VENV))/bin:$$PATH" bash docs/results/continuous/commands.sh
	$(PY) -m plasticrl.report continuous outputs/continuous

# Redraw every generated table of the docs from the committed summaries in docs/results/ (no simulation);
# with DIR=<run or sweep folder>, also that folder's report.md, tables and figures from its parquet files.
DIR ?=
report: install
	$(PY) -m plasticrl.report docs
	@if [ -n "$(DIR)" ]; then $(PY) -m plasticrl.report $(DIR); fi

# Published rules (plasticrl/zoo, also ./rules): every evolved run under DIR as zoo:<task>/<reading>/s<seed>.
# make rules DIR=outputs/reproduce/paper regenerates them from a rerun of the reproduction.
rules: install
	$(PY) -m plasticrl.zoo publish $(DIR)
	$(PY) -m plasticrl.zoo list

clean:  # the environment and the compiled kernels; results in outputs/ are kept
	rm -rf $(VENV) multirun "$${XDG_CACHE_HOME:-$$HOME/.cache}/plasticrl"
