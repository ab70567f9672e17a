#!/usr/bin/env bash
# Trains the demo policy exactly as models/demo_policy.pt was made, in
# four stages (models/README.md): a policy trained on the expert's
# demonstrations, two rounds of expert corrections of the policy's own
# states (DAgger), each fine-tuning the previous stage's weights, then
# its action head widened and fine-tuned on the demonstrations with the
# hit shift (the last steps also learn chunks shifted as a cache hit's).
# Usage: scripts/train_demo_policy.sh [out.pt]   (builds train_policy first)
# The stages' files go to $WORK (default build/demo/train); about 85
# minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh train_policy
OUT=${1:-models/demo_policy.pt}
WORK=${WORK:-${BUILD_DIR:-build}/demo/train}
TRAIN="${BUILD_DIR:-build}/sim/train/train_policy"
mkdir -p "$WORK"
COMMON=(--layouts=1200 --every=4 --threads=2 --seed=0
  --perturb_scale=0.05 --perturb_roll_scale=0.5 --edge_orientation)

echo "== stage 1 of 4: demonstrations ($WORK/base.pt)"
"$TRAIN" --out="$WORK/base.pt" "${COMMON[@]}" --epochs=12

# One round: the previous stage runs 400 training layouts per task, the
# expert labels one visited state in 3 (not those whose jaws are shut on
# anything but the named object), and its weights are fine-tuned on the
# demonstrations plus those labels.
round() {
  "$TRAIN" --out="$2" "${COMMON[@]}" --correct_with="$1" --init_from="$1" \
    --correction_layouts=400 --correction_every=3 \
    --correct_skip_missed_grasps --epochs=3 --lr=3e-4
}
echo "== stage 2 of 4: first round of corrections ($WORK/round1.pt)"
round "$WORK/base.pt" "$WORK/round1.pt"
echo "== stage 3 of 4: second round of corrections ($WORK/round2.pt)"
round "$WORK/round1.pt" "$WORK/round2.pt"

# The head widened from 1,024 to 1,536 units (what it computes unchanged
# at first) and fine-tuned two epochs on the demonstrations, every draw
# below tau = 0.2 noising its chunk shifted by a random offset and drift
# (0.1 rad per arm joint, 0.6 rad for the wrist roll).
echo "== stage 4 of 4: wider head, hit shift ($OUT)"
"$TRAIN" --out="$OUT" "${COMMON[@]}" --init_from="$WORK/round2.pt" \
  --head_hidden=1536 --epochs=2 --lr=1e-4 --hit_shift=0.1 --hit_shift_roll=0.6
