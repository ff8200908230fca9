PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# numba does not invalidate a cached kernel when a function it calls changes: key the
# cache folder by the physics sources.
export NUMBA_CACHE_DIR := $(CURDIR)/.cache/numba/$(shell cat physics/*.py | sha1sum | cut -c1-12)

.PHONY: demo serve test bench fuzz lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# A game, planner against the simulated human, a picture per stroke (README: the five-minute tour).
demo: $(STAMP)
	$(BIN)/robopool demo

# The API and dashboard on http://127.0.0.1:8000/ with in-process workers; --dev: writes need
# no token on this loopback address (set ROBOPOOL_API_TOKEN to require one).
serve: $(STAMP)
	$(BIN)/robopool serve --host 127.0.0.1 --dev

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python bench/physics.py

fuzz: $(STAMP)
	$(BIN)/python bench/fuzz_physics.py --shots 100000

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) .cache
