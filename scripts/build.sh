#!/usr/bin/env bash
# Configures and builds the project into build/ (Release with debug info).
# Usage: [CMAKE_FLAGS="-D..."] scripts/build.sh [ninja targets...]
# (CMAKE_FLAGS apply when the build folder is first configured.)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  # shellcheck disable=SC2086  # CMAKE_FLAGS is a list of -D flags
  cmake -S . -B "$BUILD_DIR" "${GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CMAKE_FLAGS:-}
fi
cmake --build "$BUILD_DIR" --parallel "${JOBS:-$(nproc)}" ${1:+--target "$@"}
