# hrc: `make demo` and `make test` each set up everything they need (idempotent, fast when done).
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := $(CURDIR)/.venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
PKGS := hrc_kinematics src/hrc_ros hrc_avoidance hrc_perception hrc_sim src/hrc_bringup
PKG_FILES := $(foreach p,$(PKGS),$(p)/setup.py $(p)/package.xml)
# Two cores: no solver/BLAS thread pools spinning for nothing.
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
export PIP_DISABLE_PIP_VERSION_CHECK := 1
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: setup test demo lint bench clean distclean wheel-check chromium

setup: $(VENV)/.stamp-pkgs $(VENV)/.stamp-msgs $(VENV)/.stamp-kernels

# The nodes' numba kernels, compiled once into the on-disk cache (a fresh clone's first
# `make demo` otherwise compiles for ~20 s inside its 20 s run; hrc_bringup/warm_kernels.py).
KERNEL_SRC := $(shell find hrc_perception/hrc_perception hrc_avoidance/hrc_avoidance hrc_kinematics/hrc_kinematics -name '*.py' 2>/dev/null)
$(VENV)/.stamp-kernels: $(VENV)/.stamp-pkgs $(VENV)/.stamp-msgs $(KERNEL_SRC)
	$(VENV)/bin/hrc warm
	@touch $@

# Debian packages: open3d's wheel links libusb-1.0; the message package builds with cmake + a C++
# compiler (also used by NMPC code generation). Installed only when missing.
$(VENV)/.stamp-sys:
	@missing=""; \
	ldconfig -p | grep -q 'libusb-1.0.so.0' || missing="$$missing libusb-1.0-0"; \
	command -v cmake >/dev/null || missing="$$missing cmake"; \
	command -v g++ >/dev/null || missing="$$missing g++"; \
	command -v make >/dev/null || missing="$$missing make"; \
	if [ -n "$$missing" ]; then \
	  echo ">> installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi
	@mkdir -p $(VENV) && touch $@

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.stamp-reqs: requirements.lock | $(VENV)/bin/python
	$(PIP) install -q --upgrade "pip==26.3" "setuptools==80.9.0" "wheel==0.45.1"
	$(PIP) install -q -r requirements.lock
	@touch $@

$(VENV)/.stamp-pkgs: $(VENV)/.stamp-sys $(VENV)/.stamp-reqs $(PKG_FILES)
	# compat mode: path entries (.pth) instead of an import hook, so running from the repo root
	# (where hrc_kinematics/ etc. are plain folders) still imports the real packages.
	$(PIP) install -q --no-deps --no-build-isolation --config-settings editable_mode=compat $(foreach p,$(PKGS),-e $(p))
	@touch $@

# ROS messages (src/hrc_interfaces, ament_cmake + rosidl): built with cmake from the pinned
# wheels in requirements-msgs.lock and installed into the venv prefix (~15 s).
MSG_PKG := src/hrc_interfaces
MSG_FILES := $(MSG_PKG)/CMakeLists.txt $(MSG_PKG)/package.xml $(wildcard $(MSG_PKG)/msg/*.msg)
MSG_TOOLS := src/hrc_bringup/scripts/build_interfaces.sh src/hrc_bringup/scripts/venv_wheel_fixups.cmake
# tf2_msgs has no wheel either: its messages (src/tf2_msgs, from ros2/geometry2) are built the same way.
TF_PKG := src/tf2_msgs
MSG_FILES += $(TF_PKG)/CMakeLists.txt $(TF_PKG)/package.xml $(wildcard $(TF_PKG)/msg/*.msg)
$(VENV)/.stamp-msgs: $(VENV)/.stamp-sys $(VENV)/.stamp-reqs requirements-msgs.lock $(MSG_FILES) $(MSG_TOOLS)
	$(PIP) install -q -r requirements-msgs.lock
	bash src/hrc_bringup/scripts/build_interfaces.sh $(VENV) $(MSG_PKG) build/hrc_interfaces
	bash src/hrc_bringup/scripts/build_interfaces.sh $(VENV) $(TF_PKG) build/tf2_msgs
	@touch $@

# Headless Chromium (Debian's package) renders the demo report in test/test_demo_report.py:
# installed when missing (root or sudo); if apt cannot, that test skips and says why.
chromium:
	@command -v chromium >/dev/null || { echo ">> installing Debian's chromium (the report test)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  { $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq \
	    chromium >/dev/null; } || echo ">> could not install chromium: the report test will skip"; }

test: setup chromium
	$(PY) -m pytest

demo: setup
	$(VENV)/bin/hrc demo

# A clean, non-editable wheel install of every package in a temporary venv runs `hrc demo`
# from outside the checkout (minutes; not part of `make test`). DEMO_ARGS go to hrc demo.
wheel-check: $(VENV)/.stamp-sys
	bash src/hrc_bringup/scripts/wheel_check.sh "" $(DEMO_ARGS)

# Every benchmark, one JSON each under out/bench/ (long: minutes; not part of `make test`).
BENCHES := kinematics clikfr nmpc perception camera thesis graph
bench: setup
	@mkdir -p out/bench
	@for b in $(BENCHES); do echo ">> hrc bench $$b"; $(VENV)/bin/hrc bench $$b --json out/bench/$$b.json || exit 1; done

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf build .pytest_cache .hypothesis
	find . -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
