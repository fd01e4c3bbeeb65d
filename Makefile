# The project's two commands: `make demo` (the main job) and `make test`.
# Both create or update the virtual environment and install what is missing, Debian packages included.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEB_STAMP := $(VENV)/.debian-packages
# axe-core for the browser tests' accessibility checks, from package-lock.json (Node 20 and npm).
NODE_STAMP := node_modules/.installed
# Debian packages: Chromium for the browser tests, Mesa's EGL for offscreen rendering, eSpeak NG data.
DEB_PACKAGES := chromium fonts-dejavu-core libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libosmesa6
PYTEST_ARGS ?=
# make test's processes (pytest-xdist): one per core; each test goes to whichever is free.
# TEST_PROCESSES="-n 0" runs the suite in one process.
TEST_PROCESSES ?= -n auto --dist worksteal
# make demo CORPUS=var/own/corpus MODELS=var/own/models DEMO_ARGS="--phrases 3 --min-s 2":
# the survey on your own recordings (docs/recordings.md: "The whole study on your own recordings").
CORPUS ?=
MODELS ?=
DEMO_ARGS ?=

export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-quick test-browser-repeat lint bench models clean-venv

$(DEB_STAMP):
	@mkdir -p $(VENV)
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
		echo "Installing Debian packages:" $$missing; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
	@touch $@

$(STAMP): requirements.txt requirements-nodeps.txt | $(DEB_STAMP)
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps -r requirements-nodeps.txt
	@touch $@

# Reinstalled when node_modules is missing or package-lock.json is newer than the last install.
$(NODE_STAMP): package.json package-lock.json
	@command -v npm >/dev/null || { \
		echo "Installing Debian packages: nodejs npm"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq nodejs npm; }
	npm ci --no-audit --no-fund
	@touch $@

demo: $(STAMP)
	$(if $(CORPUS),HEADMOTION_CORPUS=$(CORPUS)) $(if $(MODELS),HEADMOTION_MODELS=$(MODELS)) $(PY) -m scripts.demo $(DEMO_ARGS)

# On SQLite (the default database), then the tests that touch the database again on
# DATABASE_URL's database when it is set (.ci/run sets the local PostgreSQL).
test: $(STAMP) $(NODE_STAMP)
	env -u DATABASE_URL $(PY) -m pytest $(TEST_PROCESSES) $(PYTEST_ARGS)
	@if [ -n "$$DATABASE_URL" ]; then \
		echo "== the tests that touch the database, again on $$DATABASE_URL"; \
		$(PY) -m pytest --database-only $(TEST_PROCESSES) $(PYTEST_ARGS); \
	fi

# The browser tests REPEAT times in a row (default 10), each run a fresh session; stops at the
# first failure and says which run it was.
REPEAT ?= 10
test-browser-repeat: $(STAMP) $(NODE_STAMP)
	@for i in $$(seq $(REPEAT)); do \
		echo "== browser tests, run $$i of $(REPEAT)"; \
		env -u DATABASE_URL $(PY) -m pytest -q -m browser $(TEST_PROCESSES) $(PYTEST_ARGS) || { echo "run $$i failed"; exit 1; }; \
	done

test-quick: $(STAMP)
	$(PY) -m pytest -m "not slow and not browser" $(TEST_PROCESSES) $(PYTEST_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports

bench: $(STAMP)
	$(PY) -m bench

# Retrain the committed checkpoints on the whole procedural corpus (docs/models.md: about 30
# minutes on two shared cores), then write their metrics on the test split. The corpus is built
# unless it is whole already (a demo's build of the test split only is replaced).
models: $(STAMP)
	$(PY) -m synthesis corpus build --unless-whole
	$(PY) -m synthesis train --model rnn --arch 300F-200R-200R --threads 1 --epochs 40 --strip
	$(PY) -m synthesis train --model encdec --threads 1 --epochs 40 --strip
	$(PY) -m synthesis train --model encdec_attention --threads 1 --epochs 40 --strip
	$(PY) -m synthesis evaluate --write-metrics models/metrics.json

clean-venv:
	rm -rf $(VENV)
