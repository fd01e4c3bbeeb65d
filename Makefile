# The project's two commands: `make demo` (the main job) and `make test`.
# Both create or update the virtual environment and install what is missing, Debian packages included.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEB_STAMP := $(VENV)/.debian-packages
# Debian packages: Chromium for the browser tests, Mesa's EGL for offscreen rendering, eSpeak NG data.
DEB_PACKAGES := chromium fonts-dejavu-core libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libosmesa6
PYTEST_ARGS ?=

export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-quick lint bench clean-venv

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

demo: $(STAMP)
	$(PY) -m scripts.demo

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

test-quick: $(STAMP)
	$(PY) -m pytest -m "not slow and not browser" $(PYTEST_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(STAMP)
	$(PY) -m bench

clean-venv:
	rm -rf $(VENV)
