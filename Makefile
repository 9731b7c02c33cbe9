# m2l_l2m: set-up, training and tests. `make train` and `make test` create the environment themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# CPU machines: install this torch build first (it lies on disk here); a GPU user sets TORCH_SPEC,
# e.g. `make setup TORCH_SPEC="torch==2.13.0 --index-url <your CUDA wheel index>"`, or installs torch
# into .venv before `make setup`.
TORCH_SPEC ?= torch==2.13.0
STAMP := $(VENV)/.installed
# what `make train` needs: the package and its requirements, without the test tools and the demo
# page (a third of the set-up's time)
TRAIN_STAMP := $(VENV)/.installed-train
# one folder per `make train`, fixed when make starts (simple expansion)
RUN_DIR := outputs/make_train/$(shell date +%Y-%m-%d_%H-%M-%S)

.PHONY: help setup train seeds test test-slow test-slow-only lint clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'

$(TRAIN_STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python -c "import torch" 2>/dev/null || $(BIN)/pip install $(TORCH_SPEC)
	$(BIN)/pip install -e .
	@touch $(TRAIN_STAMP)

$(STAMP): $(TRAIN_STAMP)
	$(BIN)/pip install -e ".[dev,demo]"
	@touch $(STAMP)

setup: $(STAMP) ## create .venv and install the package with its dev tools and the demo page (quick when done)

# `make train`: the stages below, two at a time (JOBS), each on one torch thread (TRAIN_THREADS): on
# 2 cores two small recurrent models train side by side nearly as fast as one alone. Each stage
# writes its log to $(RUN_DIR)/logs/<stage>.log. `make train RUN_DIR=outputs/make_train/<date>`
# finishes an interrupted run: finished stages are skipped, a killed training resumes from its last
# checkpoint. TRAIN_ARGS / EVAL_ARGS are added to every m2l-train / m2l-eval (e.g. TRAIN_ARGS=seed=7).
JOBS ?= 2
TRAIN_THREADS ?= 1
TRAIN_ARGS ?=
EVAL_ARGS ?=
# added to one stage's m2l-train only (e.g. M2L_ROOT_ARGS=model.net.attention=true)
M2L_ROOT_ARGS ?=
TOKENIZER_ARGS ?=
L2M_TOKENS_ARGS ?=
export WANDB_MODE ?= offline
DONE = $(RUN_DIR)/.done
TRAIN = $(BIN)/m2l-train $(TRAIN_ARGS)
EVAL = $(BIN)/m2l-eval $(EVAL_ARGS)
# the evaluations nothing else waits for (the two generators' evaluations feed comparison.md)
LAST_EVALS := $(DONE)/m2l-eval $(DONE)/m2l_root-eval $(DONE)/evaluator-eval $(DONE)/tokenizer-eval

# $(call stage,NAME,COMMAND): COMMAND's output into logs/NAME.log, a line when it starts and ends
define stage
@mkdir -p $(RUN_DIR)/logs $(DONE)
@echo "$$(date +%H:%M:%S)  $(1): started (log: $(RUN_DIR)/logs/$(1).log)"
@start=$$(date +%s); if OMP_NUM_THREADS=$(TRAIN_THREADS) $(2) > $(RUN_DIR)/logs/$(1).log 2>&1; then \
	echo "$$(date +%H:%M:%S)  $(1): done in $$(( $$(date +%s) - start )) s"; touch $(DONE)/$(1); \
else \
	tail -n 25 $(RUN_DIR)/logs/$(1).log; \
	echo "$(1) failed: the end of its log is above; make train RUN_DIR=$(RUN_DIR) goes on from there"; exit 1; \
fi
endef

train: $(TRAIN_STAMP) ## both directions on the embedded synthetic corpus, the root-block describer, the protocol's evaluator, the tokenizer and the token model: train, evaluate, compare (outputs/make_train/)
	@mkdir -p $(RUN_DIR)/logs $(DONE); test -f $(DONE)/started || date +%s > $(DONE)/started
	@echo "make train: $(RUN_DIR), $(JOBS) stages at a time"
	@$(MAKE) --no-print-directory -j$(JOBS) RUN_DIR=$(RUN_DIR) $(RUN_DIR)/comparison.md $(LAST_EVALS)
	@cat $(RUN_DIR)/comparison.md
	@echo "make train: $(RUN_DIR) in $$(( ($$(date +%s) - $$(cat $(DONE)/started)) / 60 )) min \
	$$(( ($$(date +%s) - $$(cat $(DONE)/started)) % 60 )) s (from its first start)"

# the longest chain (m2l_root, l2m_tokens) first, so that make starts it first
$(DONE)/m2l_root:
	$(call stage,m2l_root,$(TRAIN) experiment=synthetic_root_m2l $(M2L_ROOT_ARGS) hydra.run.dir=$(RUN_DIR)/m2l_root)
$(DONE)/tokenizer:
	$(call stage,tokenizer,$(TRAIN) experiment=synthetic_tokenizer $(TOKENIZER_ARGS) hydra.run.dir=$(RUN_DIR)/tokenizer)
$(DONE)/l2m_tokens: $(DONE)/m2l_root $(DONE)/tokenizer
	$(call stage,l2m_tokens,$(TRAIN) experiment=synthetic_l2m_tokens model.tokenizer_ckpt=$(RUN_DIR)/tokenizer \
		roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root $(L2M_TOKENS_ARGS) hydra.run.dir=$(RUN_DIR)/l2m_tokens)
$(DONE)/evaluator:
	$(call stage,evaluator,$(TRAIN) experiment=synthetic_evaluator hydra.run.dir=$(RUN_DIR)/evaluator)
$(DONE)/m2l:
	$(call stage,m2l,$(TRAIN) experiment=synthetic_m2l hydra.run.dir=$(RUN_DIR)/m2l)
$(DONE)/l2m: $(DONE)/m2l
	$(call stage,l2m,$(TRAIN) experiment=synthetic_l2m roundtrip.m2l_ckpt=$(RUN_DIR)/m2l hydra.run.dir=$(RUN_DIR)/l2m)
# With two stages at a time, two lanes of nearly equal length: m2l_root -> l2m_tokens -> evaluator ->
# l2m_tokens-eval beside tokenizer -> m2l -> l2m -> the short evaluations -> l2m-eval. Left to itself
# make started the evaluator and the short evaluations first and the mixture model's lane ended last,
# 4 minutes after the other.
ifeq ($(JOBS),2)
$(DONE)/m2l: | $(DONE)/tokenizer
$(DONE)/evaluator: | $(DONE)/l2m_tokens
$(DONE)/m2l-eval $(DONE)/m2l_root-eval $(DONE)/tokenizer-eval: | $(DONE)/l2m $(DONE)/l2m_tokens
endif

$(DONE)/l2m_tokens-eval: $(DONE)/l2m_tokens $(DONE)/evaluator
	$(call stage,l2m_tokens-eval,$(EVAL) ckpt_path=$(RUN_DIR)/l2m_tokens roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root \
		protocol.evaluator=$(RUN_DIR)/evaluator hydra.run.dir=$(RUN_DIR)/l2m_tokens/eval)
$(DONE)/l2m-eval: $(DONE)/l2m $(DONE)/evaluator
	$(call stage,l2m-eval,$(EVAL) ckpt_path=$(RUN_DIR)/l2m roundtrip.m2l_ckpt=$(RUN_DIR)/m2l \
		protocol.evaluator=$(RUN_DIR)/evaluator hydra.run.dir=$(RUN_DIR)/l2m/eval)
$(DONE)/tokenizer-eval: $(DONE)/tokenizer $(DONE)/m2l_root
	$(call stage,tokenizer-eval,$(EVAL) ckpt_path=$(RUN_DIR)/tokenizer roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root \
		hydra.run.dir=$(RUN_DIR)/tokenizer/eval)
$(DONE)/%-eval: $(DONE)/%
	$(call stage,$*-eval,$(EVAL) ckpt_path=$(RUN_DIR)/$* hydra.run.dir=$(RUN_DIR)/$*/eval)

$(RUN_DIR)/comparison.md: $(DONE)/l2m_tokens-eval $(DONE)/l2m-eval
	@$(BIN)/m2l compare $(RUN_DIR)/l2m/eval $(RUN_DIR)/l2m_tokens/eval \
		--names "mixture density (l2m)" "motion tokens (l2m_tokens)" --out $@ > /dev/null

# `make seeds`: `make train` once per seed of SEEDS (the corpus's seed and the training seed) on
# SEEDS_PRESET, a corpus with motions of several steps, the describer with SEEDS_M2L_ROOT_ARGS; then
# one table of every figure's mean, range and per-seed value (`m2l seeds`). `make seeds
# SEEDS_DIR=outputs/seeds/<date>` finishes an interrupted one.
SEEDS ?= 0 1 2
SEEDS_PRESET ?= small_steps
SEEDS_M2L_ROOT_ARGS ?= model.net.attention=true model.net.step_head=true data.step_clauses=true
SEEDS_DIR := outputs/seeds/$(shell date +%Y-%m-%d_%H-%M-%S)

seeds: $(TRAIN_STAMP) ## make train on a corpus of steps for each of three seeds, then the table of each figure's mean and range (outputs/seeds/)
	@for s in $(SEEDS); do \
		$(MAKE) --no-print-directory train RUN_DIR=$(SEEDS_DIR)/seed$$s M2L_ROOT_ARGS="$(SEEDS_M2L_ROOT_ARGS)" \
			TRAIN_ARGS="seed=$$s data.seed=$$s data.preset=$(SEEDS_PRESET) $(TRAIN_ARGS)" || exit 1; \
	done
	$(BIN)/m2l seeds $(foreach s,$(SEEDS),$(SEEDS_DIR)/seed$(s)) --out $(SEEDS_DIR)/seeds.md

test: setup ## the default test suite (no slow tests)
	WANDB_MODE=offline WANDB_SILENT=true $(BIN)/pytest -m "not slow" -q

test-slow: setup ## every test, the slow ones included
	WANDB_MODE=offline WANDB_SILENT=true $(BIN)/pytest -q

test-slow-only: setup ## the slow tests only (CI runs them after `make test`)
	WANDB_MODE=offline WANDB_SILENT=true $(BIN)/pytest -m slow -q

lint: setup ## ruff check and ruff format --check (`$(BIN)/ruff format .` formats)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean: ## remove generated files (keeps .venv)
	rm -rf outputs/* build dist src/*.egg-info .pytest_cache .ruff_cache
	touch outputs/.gitkeep
