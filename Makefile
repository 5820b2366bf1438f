# railwind: two commands do all set-up on a fresh machine.
#   make demo   the main job on the bundled bag
#   make test   the whole test suite
# Both create or update .venv idempotently: a second call installs nothing and starts its real work
# at once. Stamps in .venv record what was installed; they are remade when their inputs change.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
MSG_SOURCES := $(wildcard msgs_spec/railwind_msgs/msg/*.msg) msgs_spec/railwind_msgs/CMakeLists.txt msgs_spec/railwind_msgs/package.xml

STAMP_VENV := $(VENV)/.stamp-venv
STAMP_ROS  := $(VENV)/.stamp-ros
STAMP_PKG  := $(VENV)/.stamp-pkg
STAMP_MSGS := $(VENV)/.stamp-msgs
# System packages the set-up and the tests need (Debian names), installed by apt as root when missing:
# cmake and a C/C++ compiler build railwind_msgs; python3-venv makes .venv; iproute2 (`ip`) builds the
# multi-host test's network namespaces; chromium is the report's headless browser test.
SYSTEM_PACKAGES := cmake:cmake gcc:gcc g++:g++ ip:iproute2 chromium:chromium
STAMP_SYSTEM := build/.stamp-system
STAMP_CHROMIUM := $(STAMP_SYSTEM)

# Tests and the demo keep ROS logs out of ~/.ros and stay on this machine's loopback.
export ROS_LOG_DIR ?= $(CURDIR)/build/ros-log
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: demo test venv bench lint clean system-deps browser help
.DEFAULT_GOAL := help

help:
	@echo "make demo    run the main job on the bundled bag (sets up .venv first)"
	@echo "make test    run the test suite (sets up .venv first)"
	@echo "make venv    set up .venv only (ROS 2, railwind_msgs, railwind); a second call installs nothing"
	@echo "make lint    ruff and mypy (make test runs it first)"
	@echo "make bench   run the benchmarks (railwind bench)"
	@echo "make system-deps   apt-get install the system tools the set-up needs (root)"
	@echo "make clean   remove .venv and build/"

# .venv alone: ROS 2, railwind_msgs and railwind with its test tools (what demo and test start with).
venv: $(STAMP_MSGS) $(STAMP_PKG)

# Installs the missing ones of SYSTEM_PACKAGES (command:package) with apt-get when run as root; otherwise
# names them. Re-checked when the Makefile changes; a second call does nothing.
$(STAMP_SYSTEM): Makefile
	@mkdir -p $(dir $@)
	@missing=""; for cp in $(SYSTEM_PACKAGES); do command -v $${cp%%:*} >/dev/null 2>&1 || missing="$$missing $${cp##*:}"; done; \
	$(PYTHON) -c 'import ensurepip, venv' >/dev/null 2>&1 || missing="$$missing python3-venv"; \
	if [ -z "$$missing" ]; then touch $@; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing system packages:$$missing (apt-get, as root) ..."; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null && touch $@ \
	    || { echo "error: apt-get could not install:$$missing"; exit 1; }; \
	else echo "note: missing system packages:$$missing; as root, make system-deps installs them (tests that need them skip)"; fi

$(STAMP_VENV): | $(STAMP_SYSTEM)
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found. railwind needs CPython 3.11 (Debian 12: apt-get install python3 python3-venv), or set PYTHON=/path/to/python3.11"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { echo "error: $(PYTHON) is not Python 3.11; the ROS 2 Jazzy wheels are built for CPython 3.11. Set PYTHON=/path/to/python3.11"; exit 1; }
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || { echo "error: could not create $(VENV). On Debian: apt-get install python3-venv"; rm -rf $(VENV); exit 1; }
	$(PY) -m pip install --quiet --upgrade "pip>=24"
	@touch $@

$(STAMP_ROS): requirements/ros.txt $(STAMP_VENV)
	$(PY) -m pip install --quiet -r requirements/ros.txt
	@touch $@

$(STAMP_PKG): pyproject.toml requirements/python.txt $(STAMP_ROS)
	$(PY) -m pip install --quiet -c requirements/python.txt -e '.[test]'
	@touch $@

$(STAMP_MSGS): $(MSG_SOURCES) tools/build_msgs.py $(STAMP_ROS)
	$(PY) tools/build_msgs.py
	@$(PY) -c "import rclpy; from railwind_msgs.msg import GustEstimate, WheelUnloadingWarning" || { echo "error: railwind_msgs was built but does not import"; exit 1; }
	@touch $@

demo: $(STAMP_MSGS) $(STAMP_PKG)
	$(VENV)/bin/railwind demo

test: lint $(STAMP_MSGS) $(STAMP_PKG) browser
	$(PY) -m pytest -q $(PYTEST_ARGS)

# ruff and mypy, pinned in requirements/python.txt (the test extra); configured in pyproject.toml.
lint: $(STAMP_PKG)
	$(PY) -m ruff check .
	$(PY) -m mypy

bench: $(STAMP_MSGS) $(STAMP_PKG)
	$(VENV)/bin/railwind bench

# `make test` installs the system packages (chromium for the report's browser test included) as root.
browser: $(STAMP_SYSTEM)

system-deps:
	apt-get update && apt-get install -y python3 python3-venv make $(foreach cp,$(SYSTEM_PACKAGES),$(lastword $(subst :, ,$(cp))))

clean:
	rm -rf $(VENV) build
