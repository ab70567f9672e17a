#!/usr/bin/env bash
# Trains the demo policy exactly as models/demo_policy.pt was made.
# Usage: scripts/train_demo_policy.sh [out.pt]   (builds train_policy first)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh train_policy
"${BUILD_DIR:-build}/sim/train/train_policy" --out="${1:-models/demo_policy.pt}" \
  --layouts=1200 --every=4 --epochs=12 --threads=2 --seed=0 \
  --perturb_scale=0.05 --perturb_roll_scale=0.5
