#!/usr/bin/env bash
# The main job: installs dependencies, builds, takes the committed demo
# policy (models/demo_policy.pt; trained here if missing), then runs the
# evaluation end to end through the real services: cache_service and
# policy_servers on 127.0.0.1, a fleet of K = 8 simulated SO-101 robots,
# prefill with T_hit = 1, every condition over several noise seeds, the
# offline replacement-policy replay of the recorded traffic. Writes the
# tables (Markdown, CSV) to reports/, prints Table 1, then draws the
# figures (PNG, SVG) from the CSV files with scripts/plot_reports.py.
# Extra arguments go to evaluate (e.g. --noise_seeds=5).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh >/dev/null
scripts/build.sh evaluate train_policy cache_service policy_server
BUILD_DIR=${BUILD_DIR:-build}
MODEL=${MODEL:-models/demo_policy.pt}
OUT=${OUT:-reports}
if [ ! -f "$MODEL" ]; then
  echo "== $MODEL is missing: training it (models/README.md; about 85 minutes)"
  scripts/train_demo_policy.sh "$MODEL"
fi
mkdir -p "$BUILD_DIR/demo"
INPUTS=$BUILD_DIR/demo/demo_policy_input_keys.pt
"$BUILD_DIR/sim/train/train_policy" --rekey_from="$MODEL" --inputs_key_out="$INPUTS"
echo "== evaluating $MODEL (reports in $OUT/, server logs in $OUT/work/)"
"$BUILD_DIR/sim/experiment/evaluate" --bin_dir="$BUILD_DIR" --model="$MODEL" \
  --inputs_model="$INPUTS" --out_dir="$OUT" "$@"
# Debian's python3, which has python3-matplotlib.
"${PYTHON:-/usr/bin/python3}" scripts/plot_reports.py "$OUT"
