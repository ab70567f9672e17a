#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang-14, ASan and UBSan into
# build-fuzz/ and runs each for FUZZ_SECONDS (default 30) from its
# committed corpus (fuzz/corpus/NAME, read only; new inputs go to
# build-fuzz/corpus/NAME). A crash, leak, timeout or sanitizer report
# fails the run, and the input that caused it is kept in
# build-fuzz/crashes/NAME/. Prints each fuzzer's executions and time.
#   FUZZ_SECONDS=600 scripts/fuzz.sh [NAME...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-30}
fuzzers=("$@")
[ ${#fuzzers[@]} -gt 0 ] || fuzzers=(tensor_fuzzer observation_fuzzer jpeg_fuzzer
                                     trace_fuzzer checkpoint_fuzzer proto_convert_fuzzer)
flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1"
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=None \
  -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DACTIONCACHE_WITH_TORCH=OFF -DACTIONCACHE_BUILD_TESTS=OFF \
  -DACTIONCACHE_BUILD_BENCH=OFF -DACTIONCACHE_BUILD_FUZZERS=ON -DACTIONCACHE_TCMALLOC=OFF
cmake --build build-fuzz --parallel "${JOBS:-$(nproc)}" --target "${fuzzers[@]}"
for f in "${fuzzers[@]}"; do
  mkdir -p "build-fuzz/corpus/$f" "build-fuzz/crashes/$f"
  log="build-fuzz/$f.log"
  if ! "build-fuzz/fuzz/$f" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="build-fuzz/crashes/$f/" \
      "build-fuzz/corpus/$f" "fuzz/corpus/$f" >"$log" 2>&1; then
    tail -n 60 "$log"
    echo "fuzz: $f FAILED; input in build-fuzz/crashes/$f/" >&2
    exit 1
  fi
  execs=$(grep -m1 '^stat::number_of_executed_units' "$log" | awk '{print $2}')
  corpus=$(ls "build-fuzz/corpus/$f" | wc -l)
  echo "fuzz: $f: ${execs:-?} executions in ${seconds} s, no crash ($corpus new corpus inputs)"
done
