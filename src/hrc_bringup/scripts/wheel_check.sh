#!/usr/bin/env bash
# A clean, non-editable install of every hrc package in a temporary venv, then `hrc demo`
# from outside the checkout: the data (presets, graphs, configs, the demo bag) must come from
# the installed packages, not from the repository.
#
#   bash src/hrc_bringup/scripts/wheel_check.sh [VENV_DIR [hrc demo args...]]  (VENV_DIR "" or
#   absent: a mktemp dir);  make wheel-check DEMO_ARGS="--seconds 40"
#
# Third-party wheels come from requirements.lock (pip's cache makes this minutes, not tens);
# the message packages are built into the venv with build_interfaces.sh, as make setup does.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../../.." && pwd)
venv=${1:-}
[ -n "$venv" ] || venv=$(mktemp -d /tmp/hrc-wheel-XXXXXX)
shift || true  # the rest goes to hrc demo
py=${PYTHON:-$(command -v python3.11 || command -v python3)}
echo ">> venv $venv"
"$py" -m venv "$venv"
"$venv/bin/pip" install -q --upgrade "pip==26.3" "setuptools==80.9.0" "wheel==0.45.1"
"$venv/bin/pip" install -q -r "$repo/requirements.lock"
"$venv/bin/pip" install -q -r "$repo/requirements-msgs.lock"
build=$(mktemp -d /tmp/hrc-wheel-build-XXXXXX)
for m in hrc_interfaces tf2_msgs; do
  bash "$repo/src/hrc_bringup/scripts/build_interfaces.sh" "$venv" "$repo/src/$m" "$build/$m"
done
wheels=$build/wheels
for p in hrc_kinematics src/hrc_ros hrc_avoidance hrc_perception hrc_sim src/hrc_bringup; do
  rm -rf "$repo/$p/build"  # in-tree build: no stale files from an earlier build
  "$venv/bin/pip" wheel -q --no-deps --no-build-isolation -w "$wheels" "$repo/$p"
  rm -rf "$repo/$p/build"
done
"$venv/bin/pip" install -q --no-deps "$wheels"/*.whl
out=$(mktemp -d /tmp/hrc-wheel-run-XXXXXX)
cd "$out"  # not the checkout: nothing may be found through the repository
"$venv/bin/python" -c "import hrc_bringup, sys; assert '$repo' not in hrc_bringup.__file__, hrc_bringup.__file__; print('>> hrc_bringup from', hrc_bringup.__file__)"
"$venv/bin/hrc" warm  # once per install, as make setup does (README)
"$venv/bin/hrc" demo "$@"
