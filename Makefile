# Clipwright: `make run` and `make test` set up everything they need on a fresh machine.
SHELL := /bin/bash
VENV  := .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell sha1sum pyproject.toml | cut -c1-12)

.PHONY: setup system run plan serve test test-fast lint bench clean

setup: system $(STAMP)

# Debian packages, installed only when missing (CI and fresh machines run as root).
system:
	@missing=""; \
	command -v chromium >/dev/null 2>&1 || missing="$$missing chromium"; \
	ldconfig -p | grep -q 'libEGL.so.1 ' || missing="$$missing libegl1"; \
	ldconfig -p | grep -q libEGL_mesa.so.0 || missing="$$missing libegl-mesa0 libgl1-mesa-dri"; \
	ldconfig -p | grep -q libOpenGL.so.0 || missing="$$missing libopengl0"; \
	command -v pdftoppm >/dev/null 2>&1 || missing="$$missing poppler-utils"; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,dev,rerun]'
	rm -f $(VENV)/.installed-*
	touch $@

run: setup
	$(VENV)/bin/clipwright serve --session assets/sessions/example.json

plan: setup
	mkdir -p out
	$(VENV)/bin/clipwright plan assets/shapes/drawn_stroke.png --scale 0.001 --out out/layout.json --plot out/layout.png

# One worker per core; a file's tests stay on one worker (they share module fixtures, and
# the browser tests of a file share one server).
PYTEST_PAR := -n auto --dist loadfile

test: setup
	$(VENV)/bin/pytest -q $(PYTEST_PAR)

test-fast: setup
	$(VENV)/bin/pytest -q $(PYTEST_PAR) -m "not slow and not browser"

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) bench/plan_bench.py
	$(PY) bench/shape_bench.py
	$(PY) bench/perception_bench.py
	$(PY) bench/sim_bench.py
	$(PY) bench/workbench_bench.py
	$(PY) bench/clip_probe.py
	$(PY) bench/clip_trials_bench.py
	$(PY) bench/motion_bench.py

clean:
	rm -rf $(VENV) out .pytest_cache
