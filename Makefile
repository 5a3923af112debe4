# indoorgnss — build, run and test.
#   make demo   set everything up, then run the built-in demo (synthesize, acquire, print the table)
#   make test   set everything up, then run every test (Rust and Python)
#   make bench  set everything up, then run the benchmarks in benchmarks/

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip

.PHONY: setup demo test test-rust test-python lint bench peers clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# Installs the package in editable mode; maturin rebuilds the Rust extension (incrementally) every time.
setup: $(VENV)/bin/python
	$(PIP) install --quiet --progress-bar off -e '.[test]'

demo: setup
	$(VENV)/bin/indoorgnss demo

test-rust:
	cargo test --release -p indoorgnss-core

test-python: setup
	$(PY) -m pytest

test: test-rust test-python

# RTKLIB (Debian package rtklib) is the peer of the positioning benchmark and GNSS-SDR (Debian package
# gnss-sdr, which pulls in GNU Radio: a few hundred MB without recommends) that of the receiver comparison;
# both are optional and skipped with a message where they cannot be installed.
peers:
	command -v rnx2rtkp >/dev/null 2>&1 || (command -v apt-get >/dev/null 2>&1 && \
		(apt-get install -y -qq rtklib >/dev/null 2>&1 || (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq rtklib >/dev/null 2>&1))) || \
		echo "rtklib not installed: the positioning benchmark runs without its RTKLIB row"
	command -v gnss-sdr >/dev/null 2>&1 || (command -v apt-get >/dev/null 2>&1 && \
		(apt-get install -y -qq --no-install-recommends gnss-sdr >/dev/null 2>&1 || (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq --no-install-recommends gnss-sdr >/dev/null 2>&1))) || \
		echo "gnss-sdr not installed: the GNSS-SDR comparison benchmark runs without its GNSS-SDR rows"

bench: setup peers
	$(PY) benchmarks/run_all.py

clean:
	rm -rf target $(VENV) python/indoorgnss/*.so

# Style: ruff (lint and format check) for Python, rustfmt and clippy (warnings are errors) for Rust.
lint: setup
	$(VENV)/bin/ruff check python tests benchmarks
	$(VENV)/bin/ruff format --check python tests benchmarks
	cargo fmt --all --check
	cargo clippy --release --workspace --all-targets -- -D warnings
