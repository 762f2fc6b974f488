# lit-switch: every target creates and fills its own virtual environment on first use.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
ARGS    ?=
TASK    ?= task1
AGENTS  ?= [replay,nn,bc,gcbc,fist,switch_cls,switch_vae,switch_oldvae]
SEEDS   ?= 20
TEST_WORKERS ?= auto
export MLFLOW_DISABLE_TELEMETRY := true
export MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR := false
export PYTHONWARNINGS := ignore
# Ray binds the machine's network address even when told 127.0.0.1: what starts a Ray cluster on
# this machine for a test or a benchmark runs in a network namespace with only loopback up (root)
NETNS   := unshare -n sh -c 'ip link set lo up && exec "$$0" "$$@"'

.DEFAULT_GOAL := help
.PHONY: help venv all data stats expert-eval pretrain finetune evaluate paper paper-dev walkthrough test test-slow lint bench ui clean

help: ## list the targets
	@grep -E '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*?## "}; {printf "  make %-12s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first: 2.13.0 is the CPU wheel on these machines; a plain 'torch' would pull CUDA
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP) ## create the virtual environment (done by every target)

all: $(STAMP) ## the main job on the embedded default: data, pretrain, fine-tune on one task1 demo, evaluate 8 agents
	$(BIN)/lit-switch data generate preset=default $(ARGS)
	$(BIN)/lit-switch data stats data/default
	$(BIN)/lit-switch pretrain preset=default $(ARGS)
	$(BIN)/lit-switch models list
	$(BIN)/lit-switch finetune preset=default task='$(TASK)' demos=1 agents='$(AGENTS)' seeds=$(SEEDS) $(ARGS)

data: $(STAMP) ## generate the default dataset (ARGS='preset=smoke' for the small one)
	$(BIN)/lit-switch data generate preset=default $(ARGS)

stats: $(STAMP) ## statistics of the default dataset
	$(BIN)/lit-switch data stats data/default

expert-eval: $(STAMP) ## scripted expert: 7 subtasks and 35 canonical chains, 50 episodes each
	$(BIN)/lit-switch expert eval --episodes 50 --json

pretrain: $(STAMP) ## train and register the five components (default preset)
	$(BIN)/lit-switch pretrain preset=default $(ARGS)

finetune: $(STAMP) ## fine-tune @pretrained on one demo of TASK (default task1), register, evaluate (ARGS='demos=0' ...)
	$(BIN)/lit-switch finetune preset=default task='$(TASK)' demos=1 agents='$(AGENTS)' seeds=$(SEEDS) $(ARGS)

evaluate: $(STAMP) ## evaluate AGENTS on TASK with the registered versions, SEEDS episodes each; JSON last line
	$(BIN)/lit-switch evaluate preset=default task='$(TASK)' agents='$(AGENTS)' seeds=$(SEEDS) $(ARGS) --json

PRESET  ?= default
paper: $(STAMP) ## the paper's Tables 1-5, Figures 4-5 and our extra studies -> docs/results.md (PRESET=paper: Table 7 scale); jobs as Ray tasks on a local Ray or RAY_ADDRESS's cluster; reruns continue
	$(BIN)/lit-switch data generate preset=$(PRESET) $(ARGS)
	$(BIN)/lit-switch paper preset=$(PRESET) paper.pretrain_default=true $(ARGS)

paper-dev: $(STAMP) ## the development protocol's held-out sequences (the draw choices are made on), apart from make paper's final tables
	$(BIN)/lit-switch data generate preset=$(PRESET) $(ARGS)
	$(BIN)/lit-switch paper preset=$(PRESET) paper.pretrain_default=true paper.heldout.protocols=[development] paper.tasks=[] paper.table1.tasks=[] \
	  paper.unseen=[] paper.sensitivity.tasks=[] paper.probe.trials=0 paper.start.sigmas=[] paper.readme=null paper.bases=[] \
	  paper.out=outputs/paper-dev-$(PRESET) $(ARGS)

walkthrough: $(STAMP) ## a newcomer's walk: every README command as printed on a fresh clone, timed (ARGS="--skip 'make all'")
	$(BIN)/python scripts/walkthrough.py $(ARGS)

test: $(STAMP) ## the default test run (slow tests excluded), in one pytest process per core (TEST_WORKERS=0: in this process)
	$(BIN)/pytest -q -n $(TEST_WORKERS) --dist loadfile

test-slow: $(STAMP) ## only the slow tests (DDP, long rollouts, make paper on Ray: in a loopback-only namespace)
	$(NETNS) $(BIN)/pytest -q -m slow

lint: $(STAMP) ## ruff
	$(BIN)/ruff check src tests bench

bench: $(STAMP) ## benchmarks (last line of each: one JSON object)
	$(BIN)/python bench/data_generation.py
	$(BIN)/python bench/training_throughput.py
	$(BIN)/python bench/rollout_throughput.py
	$(BIN)/python bench/denormals.py
	$(NETNS) $(BIN)/python bench/ray_nodes.py

ui: $(STAMP) ## MLflow UI on http://127.0.0.1:5000 over mlruns/
	$(BIN)/lit-switch ui --port $(or $(PORT),5000)

clean: ## remove the venv and caches (keeps data/ and mlruns/)
	rm -rf $(VENV) .pytest_cache .ruff_cache
