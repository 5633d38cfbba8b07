# Two commands do all set-up on a fresh machine: `make repro` and `make test`. Both are idempotent.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# The whole resolved environment, every package pinned (refresh with `make lock`; README: installing without it).
LOCK := requirements.lock
TORCH := torch==2.13.0
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
export DVC_NO_ANALYTICS := 1
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: install lock repro verify test test-fast lint bench clean-venv

install: $(STAMP)

# Open3D needs libusb-1.0 at import time; install the Debian package when the library is missing.
# torch==2.13.0 first: a CPU build lies on disk, and an unpinned torch would pull a multi-GB CUDA build.
# Then the lock's exact versions, then the package itself without resolving anything more (--no-deps).
$(STAMP): pyproject.toml $(LOCK)
	@ldconfig -p | grep -q 'libusb-1.0.so' || { $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq libusb-1.0-0; }
	@[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q $(TORCH)
	$(BIN)/python -m pip install -q -r $(LOCK)
	$(BIN)/python -m pip install -q --no-deps -e .
	@touch $(STAMP)

# Re-resolve pyproject.toml's dependencies (and the dev extra) to their newest releases, torch held at $(TORCH)
# (the CPU build pip finds on this machine), and rewrite the lock; pip-tools runs in the venv, outside the lock.
lock:
	@[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q pip-tools
	CUSTOM_COMPILE_COMMAND='make lock' $(BIN)/pip-compile --quiet --upgrade --extra dev --strip-extras \
		--allow-unsafe --no-emit-index-url --no-emit-find-links -c <(echo '$(TORCH)') -o $(LOCK) pyproject.toml

repro: $(STAMP)
	$(BIN)/dvc repro

# After `make repro`: which committed results files (dvc.lock, tables/, metrics/, reports/) the run reproduced bit
# for bit, and for each other file its first differing line; the timing files (metrics/timings/) are not compared.
verify: $(STAMP)
	$(BIN)/diffslam verify

# Pytest plugins that other packages install (Dash's, Hydra's, AnyIO's) and no test uses: not loading them saves
# about a seventh of the collection's time.
NO_PLUGINS := -p no:dash -p no:hydra_pytest -p no:anyio

# Everything, the end-to-end smoke pipeline and the multi-process tests included (the smoke pipeline is built in
# the background while the other tests run: tests/pipeline/conftest.py; its own time is in the summary).
test: $(STAMP)
	$(BIN)/python -m pytest -q --durations=15 $(NO_PLUGINS)

# The fast loop: all but the tests marked `slow` (end to end, multi-process, model training runs), spread over
# the cores by pytest-xdist (one thread per worker: tests/conftest.py), the property tests on a quarter of their
# examples (the `fast` Hypothesis profile: tests/helpers/properties.py). `make test` runs them all in full.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -n auto --maxprocesses=4 --hypothesis-profile=fast $(NO_PLUGINS)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean-venv:
	rm -rf $(VENV)
