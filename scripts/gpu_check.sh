#!/usr/bin/env bash
# The GPU check, one command, on a machine with a CUDA PyTorch (and CMake,
# ninja, a C++ compiler), no gRPC needed:
#   1. exports the pi0-shaped reference VLA on cuda:0 with that torch, as
#      TorchScript and as an AOTInductor package (torch >= 2.6), each
#      checked against eager PyTorch for the same noise;
#   2. times the model's stages in Python (stage_timing.py), TorchScript
#      beside AOTInductor, at 1, 8 and 32 robots;
#   3. builds the engine alone against the torch's LibTorch and runs
#      engine_bench on cuda:0: full NFE, hits at N_hit 1 and 0, the key
#      projection on the GPU, 1, 8 and 32 robots, for both files and for
#      the committed demo policy (models/demo_policy.pt).
# Every step writes its output under OUT (default gpu_check/) and a failed
# step does not stop the later ones; summary.md collects them.
#
#   scripts/gpu_check.sh [OUT]
# DEVICE=cpu runs the same steps without a GPU (a dry run of the script;
# the AOTInductor steps then need torch >= 2.6 there too).
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-${OUT:-gpu_check}}
mkdir -p "$OUT"
PY=${PYTHON:-python3}
MODELS="$OUT/models"
BUILD=${BUILD_DIR:-build-gpu}
DEVICE=${DEVICE:-cuda:0}

step() {  # step NAME SECONDS COMMAND...: runs it, logs to OUT/NAME.log
  local name=$1 limit=$2
  shift 2
  echo "== $name" | tee -a "$OUT/summary.md"
  if timeout "$limit" "$@" > "$OUT/$name.log" 2>&1; then
    echo "ok" >> "$OUT/summary.md"
  else
    echo "FAILED ($?), last lines:" >> "$OUT/summary.md"
    tail -n 15 "$OUT/$name.log" | sed 's/^/    /' >> "$OUT/summary.md"
  fi
  cat "$OUT/$name.log" | grep -E '^\||model |max \||first Predict' \
    >> "$OUT/summary.md" || true
  echo >> "$OUT/summary.md"
}

: > "$OUT/summary.md"
step environment 60 "$PY" -c '
import torch, platform
print("model", torch.__version__, "cuda", torch.version.cuda,
      "available", torch.cuda.is_available(),
      "cxx11_abi", torch.compiled_with_cxx11_abi(),
      "device", torch.cuda.get_device_name(0) if torch.cuda.is_available()
      else "-",
      "python", platform.python_version())
print("cmake prefix", torch.utils.cmake_prefix_path)'
nvidia-smi > "$OUT/nvidia-smi.txt" 2>&1 || true

# SentencePiece is seldom on such a machine: the model reads token ids as
# observation inputs instead of the server tokenizing.
step export 600 "$PY" models/reference_vla/export_reference_vla.py "$MODELS" \
  --device="${DEVICE%%:*}" --tokens_as_input --aoti --name=reference_vla_gpu
PT="$MODELS/reference_vla_gpu.pt"
PT2="$MODELS/reference_vla_gpu.pt2"
PT2_FLAG=""
[ -f "$PT2" ] && PT2_FLAG="--pt2=$PT2"
step stage_timing 300 "$PY" models/reference_vla/stage_timing.py \
  --model="$PT" $PT2_FLAG --device="$DEVICE" --batches=1,8,32 --repeats=30

PREFIX=$("$PY" -c 'import torch; print(torch.utils.cmake_prefix_path)')
step configure 300 cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DACTIONCACHE_BUILD_SERVICES=OFF -DACTIONCACHE_BUILD_TESTS=OFF \
  -DCMAKE_PREFIX_PATH="$PREFIX"
step build 900 cmake --build "$BUILD" --target engine_bench
if [ -x "$BUILD/bench/engine_bench" ]; then
  step engine_torchscript 300 "$BUILD/bench/engine_bench" --model="$PT" \
    --device="$DEVICE" --repeats=50 --batches=1,8,32
  [ -f "$PT2" ] && step engine_aoti 300 "$BUILD/bench/engine_bench" \
    --model="$PT2" --device="$DEVICE" --repeats=50 --batches=1,8,32
  step engine_demo_policy 300 "$BUILD/bench/engine_bench" \
    --model=models/demo_policy.pt --device="$DEVICE" --repeats=50 --batches=1,8,32
fi
cat "$OUT/summary.md"
