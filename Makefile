# The two commands that matter: `make demo` and `make test`. Both set up .venv themselves.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
MISSION ?= Build the letter L within the grid
SPEED  ?= 2
PORT   ?= 8000
ZENOH  ?= tcp/127.0.0.1:7447

.PHONY: setup test demo plan serve stop-workers bench screenshots gl-libs browser clean

setup: $(STAMP)

# Re-install only when the dependency list changes; the editable install picks up code edits by itself.
$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "Python >= 3.11 is required")'
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@$(BIN)/python -c "$$GL_CHECK" 2>/dev/null || $(MAKE) --no-print-directory gl-libs
	@test -x /usr/bin/chromium || $(MAKE) --no-print-directory browser
	@touch $(STAMP)

# Offscreen rendering (the demo's snapshot) needs libEGL or libOSMesa; a bare Debian may lack both.
define GL_CHECK
import sim, mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=".1"/></worldbody></mujoco>')
mujoco.Renderer(m, 8, 8).close()
endef
export GL_CHECK

gl-libs:
	@echo "offscreen OpenGL is missing: installing Debian's EGL and OSMesa libraries"
	@if command -v apt-get >/dev/null; then \
	  SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libegl1 libgl1-mesa-dri libosmesa6 >/dev/null; \
	else echo "please install libEGL or libOSMesa"; fi

# The console's browser tests drive Debian's Chromium through Playwright (a browser cannot be
# downloaded here, so never `playwright install`).
browser:
	@echo "Chromium is missing: installing Debian's chromium for the console's browser tests"
	@if command -v apt-get >/dev/null; then \
	  SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq chromium >/dev/null; \
	else echo "please install Chromium at /usr/bin/chromium"; fi

test: setup
	@test -x /usr/bin/chromium || $(MAKE) --no-print-directory browser
	$(BIN)/python -m pytest -q

demo: setup
	$(BIN)/tessera demo "$(MISSION)" --speed $(SPEED) --zenoh-listen $(ZENOH)

plan: setup
	$(BIN)/tessera plan "$(MISSION)"

serve: setup
	$(BIN)/tessera serve --spawn-workers --port $(PORT) --zenoh-listen $(ZENOH)

stop-workers: setup
	$(BIN)/tessera stop-workers

bench: setup
	$(BIN)/python -m bench

# The console's screenshots in docs/, from a served mission (offline, spawned workers).
screenshots: setup
	@test -x /usr/bin/chromium || $(MAKE) --no-print-directory browser
	$(BIN)/python docs/screenshots.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis *.egg-info out
