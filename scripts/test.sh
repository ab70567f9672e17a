#!/usr/bin/env bash
# Installs dependencies, builds everything and runs every test: unit tests
# and integration tests that start the real binaries on 127.0.0.1.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure --timeout 600 "$@"
