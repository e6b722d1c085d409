# pga — two commands: `make chat` and `make test`. Both set everything up first.
# A second run is fast: the venv is rebuilt only when pyproject.toml changes.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.pga-installed
APT_PACKAGES := espeak-ng sox libusb-1.0-0 libportaudio2 libegl1 tmux
export MUJOCO_GL ?= egl
export HF_HUB_OFFLINE := 1
export TRANSFORMERS_OFFLINE := 1

.PHONY: chat test setup system lint typecheck clean

chat: setup
	$(BIN)/pga chat $(ARGS)

test: setup lint typecheck
	$(BIN)/pytest $(PYTEST_ARGS)

setup: system $(STAMP)

# System packages: installed through apt only where missing (dpkg -s is quick).
system:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "pga: installing system packages:$$missing"; \
	  sudo=""; [ "$$(id -u)" = 0 ] || sudo="sudo"; \
	  $$sudo apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq $$missing; \
	fi

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@# (this machine's pip config names local index folders that may not exist; hide that noise)
	$(BIN)/pip install -q --disable-pip-version-check -e '.[dev]' \
	  2> >(grep -v 'is ignored: it is neither a file nor a directory' >&2)
	@touch $(STAMP)

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: setup
	$(BIN)/mypy

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
