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
# one folder per `make train`, fixed when make starts (simple expansion)
RUN_DIR := outputs/make_train/$(shell date +%Y-%m-%d_%H-%M-%S)

.PHONY: help setup train test test-slow lint clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python -c "import torch" 2>/dev/null || $(BIN)/pip install $(TORCH_SPEC)
	$(BIN)/pip install -e ".[dev,demo]"
	@touch $(STAMP)

setup: $(STAMP) ## create .venv and install the package with its dev tools (quick when done)

train: setup ## both directions on the embedded synthetic corpus, the root-block describer, the protocol's evaluator, the tokenizer and the token model: train, evaluate, compare (outputs/make_train/)
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_m2l hydra.run.dir=$(RUN_DIR)/m2l
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/m2l hydra.run.dir=$(RUN_DIR)/m2l/eval
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_root_m2l hydra.run.dir=$(RUN_DIR)/m2l_root
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/m2l_root hydra.run.dir=$(RUN_DIR)/m2l_root/eval
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_evaluator hydra.run.dir=$(RUN_DIR)/evaluator
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/evaluator hydra.run.dir=$(RUN_DIR)/evaluator/eval
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_l2m roundtrip.m2l_ckpt=$(RUN_DIR)/m2l hydra.run.dir=$(RUN_DIR)/l2m
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/l2m roundtrip.m2l_ckpt=$(RUN_DIR)/m2l protocol.evaluator=$(RUN_DIR)/evaluator hydra.run.dir=$(RUN_DIR)/l2m/eval
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_tokenizer hydra.run.dir=$(RUN_DIR)/tokenizer
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/tokenizer roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root hydra.run.dir=$(RUN_DIR)/tokenizer/eval
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/m2l-train experiment=synthetic_l2m_tokens model.tokenizer_ckpt=$(RUN_DIR)/tokenizer roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root hydra.run.dir=$(RUN_DIR)/l2m_tokens
	$(BIN)/m2l-eval ckpt_path=$(RUN_DIR)/l2m_tokens roundtrip.m2l_ckpt=$(RUN_DIR)/m2l_root protocol.evaluator=$(RUN_DIR)/evaluator hydra.run.dir=$(RUN_DIR)/l2m_tokens/eval
	$(BIN)/m2l compare $(RUN_DIR)/l2m/eval $(RUN_DIR)/l2m_tokens/eval --names "mixture density (l2m)" "motion tokens (l2m_tokens)" --out $(RUN_DIR)/comparison.md

test: setup ## the default test suite (no slow tests)
	WANDB_MODE=offline WANDB_SILENT=true $(BIN)/pytest -m "not slow" -q

test-slow: setup ## every test, the slow ones included
	WANDB_MODE=offline WANDB_SILENT=true $(BIN)/pytest -q

lint: setup ## ruff check and ruff format --check (`$(BIN)/ruff format .` formats)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean: ## remove generated files (keeps .venv)
	rm -rf outputs/* build dist src/*.egg-info .pytest_cache .ruff_cache
	touch outputs/.gitkeep
