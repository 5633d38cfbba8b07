# Two commands do all set-up on a fresh machine: `make repro` and `make test`. Both are idempotent.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
export DVC_NO_ANALYTICS := 1
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: install repro test test-fast lint bench clean-venv

install: $(STAMP)

# Open3D needs libusb-1.0 at import time; install the Debian package when the library is missing.
# torch==2.13.0 first: a CPU build lies on disk, and an unpinned torch would pull a multi-GB CUDA build.
$(STAMP): pyproject.toml
	@ldconfig -p | grep -q 'libusb-1.0.so' || { $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq libusb-1.0-0; }
	@[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev]'
	@touch $(STAMP)

repro: $(STAMP)
	$(BIN)/dvc repro

# Everything, the end-to-end smoke pipeline and the multi-process tests included.
test: $(STAMP)
	$(BIN)/python -m pytest -q

# The fast loop: all but the tests marked `slow` (end to end, multi-process, model training runs).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean-venv:
	rm -rf $(VENV)
