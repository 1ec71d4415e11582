# ablate_rl — every target installs what it needs into .venv first, from requirements.lock only.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
# the console scripts: $(BIN)/ablate-rl-study is $(PY) -m ablate_rl.launch.study
BIN    := $(VENV)/bin
PIP    := $(PY) -m pip
UV     := $(VENV)/bin/uv
QUIET  := 2>&1 | grep -v "is ignored: it is neither" || true
# Where the torch CPU wheel of the lock (torch==2.13.0+cpu) lies; a folder or a find-links URL
# (default: a local wheel folder where there is one, else PyTorch's CPU index).
# The extras the lock holds: all but wandb (about 25 packages of its own; `pip install wandb` to use it).
LOCK_EXTRAS := dev bench video tensorboard tune gymnasium
FIND_LINKS ?= $(if $(wildcard /opt/wheels/torch-*.whl),/opt/wheels,https://download.pytorch.org/whl/cpu/torch/)
UV_VERSION := $(shell sed -n 's/^uv==//p' requirements.lock)
S      ?= td3_init
SMOKE  ?= 0
LAUNCHER ?= local

.PHONY: install lock lint test test-slow test-all test-latest reproduce demo figures archive sweep bench bench-steady same-results learning clean-runs

install: $(VENV)/.installed

$(UV):
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q uv==$(UV_VERSION) $(QUIET)

# Exactly the lock (uv pip sync removes anything else), then this package itself, editable.
# --compile-bytecode: uv writes no .pyc by default, and where PYTHONDONTWRITEBYTECODE is set
# (CI) every process would compile torch from source (the cost: CONTRIBUTING.md).
$(VENV)/.installed: requirements.lock pyproject.toml setup.py | $(UV)
	$(UV) pip sync -q --compile-bytecode --python $(PY) --find-links $(FIND_LINKS) requirements.lock
	$(UV) pip install -q --python $(PY) --no-deps -e .
	$(BIN)/ablate-rl-versions --check
	touch $@

lock: | $(UV)            ## regenerate requirements.lock from pyproject.toml's ranges + constraints.txt (CONTRIBUTING.md)
	$(UV) pip compile -q pyproject.toml $(addprefix --extra ,$(LOCK_EXTRAS)) -c constraints.txt --find-links $(FIND_LINKS) \
	  --python-version 3.11 --python-platform x86_64-manylinux_2_28 -o requirements.lock

test-latest: | $(UV)     ## canary, not in CI: the newest releases pyproject.toml allows, in a throwaway venv
	bash .ci/test-latest.sh $(UV) $(FIND_LINKS) "$(addprefix --extra ,$(LOCK_EXTRAS))"

lint: install            ## ruff (lint + format check), mypy and the import contracts (import-linter), configured in pyproject.toml
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports  # no import circles; the layers ([tool.importlinter] in pyproject.toml)

test: install            ## the default suite: everything but the slow real runs and SLURM (durations: CONTRIBUTING.md)
	$(PY) -m pytest -q -m "not slow and not slurm"

test-slow: install       ## the rest: real multi-process runs, kills, full disks, tuning; SLURM (skips unless a cluster is up: .ci/slurm/start.sh)
	$(PY) -m pytest -q -m "slow or slurm"

test-all: install        ## both, in one pytest run (what .ci/run checks, in two steps)
	$(PY) -m pytest -q

demo: install            ## a small real study: PPO on cartpole_balance, 2 adaptive arms x 3 seeds
	$(PY) -m ablate_rl sweep=demo -m hydra/launcher=local   # exits non-zero if a run failed
	$(PY) -m ablate_rl.analysis report runs --study demo --out figures/demo   # ... or nothing is usable
	@echo "logs: runs/demo/<job>/{eval.csv,train.csv,status.json}; figures: figures/demo/report.md"

RUNS ?= runs
# The committed reproduction: `make figures RUNS=results/reduced` rebuilds docs/figures/reproduction/.
FIGURES ?= $(if $(filter runs,$(RUNS)),figures,$(if $(filter results/reduced results/reduced/,$(RUNS)),docs/figures/reproduction,figures/$(RUNS)))
figures: install $(FIGURES)/data/initdist_td3.csv $(FIGURES)/data/initdist_sac.csv $(FIGURES)/data/initdist_trpo.csv
	$(PY) -m ablate_rl.analysis report $(RUNS) --out $(FIGURES)   ## every figure, table and claim verdict from whatever runs exist (RUNS=runs_reduced: the reduced budget)

$(FIGURES)/data/initdist_%.csv: | install   ## the paper's initial action distributions (no training needed): study <algo>_init's init arms, and lecun
	$(BIN)/ablate-rl-initdist --algo $* --study $*_init --out $@

sweep: install           ## make sweep S=<study> [SMOKE=1] [BUDGET=reduced] [LAUNCHER=local|slurm] [DRY_RUN=1]
	$(PY) -m ablate_rl sweep=$(S) -m hydra/launcher=$(LAUNCHER) $(if $(filter 1,$(SMOKE)),debug=smoke,) \
	  $(if $(BUDGET),budget=$(BUDGET),) $(if $(filter 1,$(DRY_RUN)),--dry-run,)

# The reproduction (docs/reproduction.md): at budget=reduced on local workers, every study whose file
# gives its place (sweep_info.reproduce; `ablate-rl-study --list --reproduce` prints them in
# order), the 1M-step on-policy ones first; after each study its finished runs go into the results store
# (results/reduced/, committed), and a run the store holds is not trained again; then the figures and the
# claims table from the store. Resumable: rerun it (on any machine with a checkout).
reproduce: install       ## make reproduce [REPRODUCE="<studies>"]: a failed study is reported, the rest still run
	@studies="$(or $(REPRODUCE),$$($(BIN)/ablate-rl-study --list --reproduce))" || exit 1; \
	failed=""; for s in $$studies; do \
	  $(MAKE) --no-print-directory sweep S=$$s BUDGET=reduced || failed="$$failed $$s"; \
	  $(MAKE) --no-print-directory archive RUNS=runs_reduced/$$s || failed="$$failed archive:$$s"; done; \
	$(MAKE) --no-print-directory figures RUNS=results/reduced || failed="$$failed figures"; \
	if [ -n "$$failed" ]; then echo "error: failed:$$failed (relaunch to retry)"; exit 1; fi

RESULTS ?= results
archive: install         ## make archive RUNS=<runs folder> [RESULTS=results]: its finished runs' logs, no weights, into the results store RESULTS/<budget>/<study>/ (docs/run_contract.md)
	$(BIN)/ablate-rl-archive $(RUNS) $(RESULTS)

bench: install
	$(PY) benchmarks/bench_speed.py

bench-steady: install    ## TD3/SAC updates in a trained state (30k steps), ours vs SB3, denormals flushed or not (docs/performance_method.md)
	$(PY) benchmarks/steady_state.py --algos td3 sac --sb3 --keep runs/steady_state

same-results: install   ## a speed change must not change results: PPO/TRPO/TD3/SAC/CGP vs REV (default HEAD)
	$(PY) benchmarks/same_results.py --rev $(or $(REV),HEAD)

learning: install        ## the learning benchmark (CPU-hours; resumable; [WORKERS=n]): each budget's runs archived into results/paper/learning/, docs/learning.md drawn from there
	$(PY) benchmarks/learning.py --algos ppo trpo --envs all --steps 1000000 --eval-every 50000 $(if $(WORKERS),--workers $(WORKERS),)
	$(PY) benchmarks/learning.py --algos td3 sac cgp --steps 50000 --eval-every 5000 $(if $(WORKERS),--workers $(WORKERS),)
	$(PY) benchmarks/learning.py --algos td3 --steps 100000 --eval-every 5000 $(if $(WORKERS),--workers $(WORKERS),)

clean-runs:
	rm -rf runs_smoke
