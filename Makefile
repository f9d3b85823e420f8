# Snapwright: `make demo` and `make test` set everything up on a fresh machine and are quick when done.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
# cjval, the official CityJSON validator (Rust), built once into .tools for the CityJSON export tests
CJVAL  := .tools/bin/cjval
CJVAL_VERSION := 0.10.0
CARGO  ?= cargo
# the Khronos glTF validator (npm), for the glTF export tests
GLTF_VALIDATOR := .tools/node_modules/gltf-validator
GLTF_VALIDATOR_VERSION := 2.0.0-dev.3.10
# the browser editor (web/): npm ci when the lockfile changes, a Vite build when a source changes
WEB_MODULES := web/node_modules/.package-lock.json
WEB_DIST    := web/dist/index.html
WEB_SRC     := $(shell find web/src web/bench -type f 2>/dev/null) web/index.html web/vite.config.ts web/tsconfig.json
# Debian's Chromium drives the editor's end-to-end test (tests/test_web_editor.py)
CHROMIUM    := /usr/bin/chromium
SERVE       ?= 1
DEMO_PORT   ?= 8000

.PHONY: setup demo test bench accept bench-peer clean web

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

setup: $(STAMP)

$(CJVAL):
	$(CARGO) install cjval --version $(CJVAL_VERSION) --features build-binary --root .tools --locked

$(GLTF_VALIDATOR):
	npm install --silent --no-audit --no-fund --prefix .tools gltf-validator@$(GLTF_VALIDATOR_VERSION)

$(WEB_MODULES): web/package.json web/package-lock.json
	cd web && npm ci --no-audit --no-fund

$(WEB_DIST): $(WEB_MODULES) $(WEB_SRC)
	cd web && npm run build

web: $(WEB_DIST)

$(CHROMIUM):
	$(SUDO) apt-get update && $(SUDO) apt-get install -y chromium

# the pipeline on the demo building, then the editor on it (blocks until Ctrl+C; SERVE=0: files only)
demo: $(STAMP) $(WEB_DIST)
	$(VENV)/bin/snapwright demo -o demo-output
	@if [ "$(SERVE)" = 1 ]; then \
	  echo "the editor: http://127.0.0.1:$(DEMO_PORT)/  (Ctrl+C stops it)"; \
	  $(VENV)/bin/snapwright serve demo-output/demo.snapwright --port $(DEMO_PORT); \
	fi

test: $(STAMP) $(CJVAL) $(GLTF_VALIDATOR) $(WEB_DIST) $(CHROMIUM)
	$(PY) -m pytest

bench: $(STAMP) $(WEB_DIST) $(CHROMIUM)
	$(PY) bench/bench_read_laz.py
	$(PY) bench/bench_reconstruct.py
	$(PY) bench/bench_snap.py
	$(PY) bench/bench_edit_api.py
	$(PY) bench/bench_editor.py
	cd web && npm run bench:temporal -- --json ../bench/out/temporal.json
	cd web && npm run bench:adaptive -- --json ../bench/out/adaptive.json

# accuracy against ground truth (minutes, not part of `make bench`'s speed figures)
accept: $(STAMP)
	$(PY) bench/accept_reconstruct.py --seeds 3
	$(PY) bench/accept_snap.py --seeds 3
	$(PY) bench/accept_snap.py --seeds 3 --holes 3 --outliers 0.01

# Side by side with PolyFit (CGAL): the peer is built once into bench/out (see bench/bench_peer.py).
PEER_SRC      ?= $(firstword $(wildcard ../shared/peers/polyfit /work/shared/peers/polyfit))
PEER_DEBS     := libcgal-dev libglpk-dev libeigen3-dev cmake g++
POLYFIT_BUILD := bench/out/polyfit-build
POLYFIT       := $(POLYFIT_BUILD)/polyfit_cli
SUDO          ?= $(shell [ "$$(id -u)" = 0 ] || echo sudo)

$(POLYFIT):
	dpkg -s $(PEER_DEBS) >/dev/null 2>&1 || { $(SUDO) apt-get update && $(SUDO) apt-get install -y $(PEER_DEBS); }
	$(PEER_SRC)/build.sh $(CURDIR)/$(POLYFIT_BUILD)

# e.g. make bench-peer ARGS="--seeds 1 --no-details --skip-real --timeout 120"
bench-peer: $(STAMP) $(POLYFIT)
	$(PY) bench/bench_peer.py --polyfit $(POLYFIT) $(ARGS)

clean:
	rm -rf $(VENV) demo-output bench/out .tools web/dist web/node_modules
