#!/usr/bin/env bash
# Build and install an ament_cmake + rosidl interface package into a Python venv that holds
# the ROS 2 Jazzy pip wheels (no /opt/ros). Used by `make setup` for src/hrc_interfaces.
#
#   build_interfaces.sh VENV PACKAGE_DIR BUILD_DIR
#
# colcon users on a standard Jazzy install do not need this: `colcon build` builds the
# package as it is. The wheel-specific parts live only here and in venv_wheel_fixups.cmake:
#   * AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH point at the venv (where the wheels put share/);
#   * the wheels' CMake exports name the wheel builder's Python include dirs, which are
#     rewritten at configure time (CMAKE_PROJECT_INCLUDE);
#   * the generated Python package is installed into the venv's site-packages.
set -euo pipefail
venv=$(realpath "$1"); src=$(realpath "$2"); build=$3
here=$(cd "$(dirname "$0")" && pwd)
export VIRTUAL_ENV=$venv PATH=$venv/bin:$PATH
export AMENT_PREFIX_PATH=$venv CMAKE_PREFIX_PATH=$venv
mkdir -p "$build"
cmake -S "$src" -B "$build" -Wno-dev \
  -DCMAKE_INSTALL_PREFIX="$venv" \
  -DCMAKE_BUILD_TYPE=Release \
  -DBUILD_TESTING=OFF \
  -DPython3_EXECUTABLE="$venv/bin/python" \
  -DCMAKE_PROJECT_INCLUDE="$here/venv_wheel_fixups.cmake" >"$build/configure.log" \
  || { tail -40 "$build/configure.log"; exit 1; }
cmake --build "$build" -j 2 >"$build/build.log" || { tail -40 "$build/build.log"; exit 1; }
cmake --install "$build" >"$build/install.log" || { tail -40 "$build/install.log"; exit 1; }
name=$(basename "$src")
cd / && "$venv/bin/python" -c "import importlib; importlib.import_module('$name.msg')" \
  || { echo "built $name but '$name.msg' does not import" >&2; exit 1; }
echo ">> built $name into $venv"
