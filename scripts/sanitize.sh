#!/usr/bin/env bash
# The sanitizer jobs, over everything that does not link LibTorch:
#   asan  ASan + UBSan build (build-asan/, clang-14) of the libraries, both
#         services, the CLI and their unit and integration tests, and a
#         run of all of those tests; any report fails it.
#   tsan  TSan build (build-tsan/) of the cache core's and the engine's
#         concurrency tests, against Abseil built from Debian's source
#         (Debian's libabsl is not instrumented), and their run.
# Usage (as root for the first run, which fetches Abseil's source):
#   scripts/sanitize.sh [asan] [tsan]       # default: both
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=("$@")
[ ${#jobs[@]} -gt 0 ] || jobs=(asan tsan)
export CC=clang-14 CXX=clang++-14
common=(-G Ninja -DCMAKE_BUILD_TYPE=None -DACTIONCACHE_WITH_TORCH=OFF
        -DACTIONCACHE_BUILD_BENCH=OFF -DACTIONCACHE_TCMALLOC=OFF)

asan() {
  local flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1"
  cmake -S . -B build-asan "${common[@]}" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
  cmake --build build-asan --parallel "${JOBS:-$(nproc)}"
  # Leaks are reported too; halt_on_error makes every report fail its test.
  ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure --timeout 900 -j "${JOBS:-$(nproc)}"
}

# Debian's Abseil source (20220623, the version the rest links), fetched
# once into build-tsan/abseil.
abseil_source() {
  local dir=build-tsan/abseil
  [ -f "$dir/CMakeLists.txt" ] && { echo "$dir"; return; }
  mkdir -p build-tsan/abseil-dl "$dir"
  if ! ls build-tsan/abseil-dl/abseil_*.orig.tar.gz >/dev/null 2>&1; then
    scripts/install_deps.sh --sources >&2
    (cd build-tsan/abseil-dl && apt-get source --download-only abseil >&2)
  fi
  tar -xzf build-tsan/abseil-dl/abseil_*.orig.tar.gz -C "$dir" --strip-components=1
  echo "$dir"
}

tsan() {
  local src flags="-fsanitize=thread -g -O1"
  src=$(abseil_source)
  cmake -S . -B build-tsan "${common[@]}" -DACTIONCACHE_BUILD_SERVICES=OFF \
    -DACTIONCACHE_ABSL_SOURCE="$PWD/$src" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread
  local tests=(common_test cache_test cache_episodes_test sqlite_store_test
               policy_engine_test)
  cmake --build build-tsan --parallel "${JOBS:-$(nproc)}" --target "${tests[@]}"
  for t in "${tests[@]}"; do
    echo "tsan: $t"
    TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan.supp" \
      "build-tsan/tests/unit/$t" --gtest_brief=1
  done
}

for job in "${jobs[@]}"; do
  case "$job" in
    asan) asan ;;
    tsan) tsan ;;
    *) echo "unknown job '$job' (asan, tsan)" >&2; exit 2 ;;
  esac
done
