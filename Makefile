# Snapwright: `make demo` and `make test` set everything up on a fresh machine and are quick when done.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: setup demo test bench accept clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/snapwright demo -o demo-output

test: $(STAMP)
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) bench/bench_read_laz.py
	$(PY) bench/bench_reconstruct.py
	$(PY) bench/bench_snap.py

# accuracy against ground truth (minutes, not part of `make bench`'s speed figures)
accept: $(STAMP)
	$(PY) bench/accept_reconstruct.py --seeds 3
	$(PY) bench/accept_snap.py --seeds 3
	$(PY) bench/accept_snap.py --seeds 3 --holes 3 --outliers 0.01

clean:
	rm -rf $(VENV) demo-output bench/out
