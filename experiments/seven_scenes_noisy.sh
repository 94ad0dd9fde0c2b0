#!/usr/bin/env bash
# Real depth with a simulated noisy second sensor, in the paper's ScanNet protocol: the 50 real
# 7-Scenes Kinect frames (../shared/data/7scenes-50) and a copy of them with 1 % of the pixels
# replaced by N(0, 2 m) outliers; ground truth fused from all 50 frames, inputs from every 10th
# of both. Geometry only (K = 2: occupied / free), so the networks are trained with --geometry on
# generated rooms (kinect + noisy-kinect, as kinect_noisy_kinect.sh). Rows: input, standard,
# inverse-variance, inverse-depth, learned (d, g).
# Usage: experiments/seven_scenes_noisy.sh quick|full [WORKDIR]
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init seven_scenes_noisy "${1:?usage: seven_scenes_noisy.sh quick|full [WORKDIR]}" "${2:-}"
frames_dir="${SEVEN_SCENES:-$here/../shared/data/7scenes-50}"
if [ ! -d "$frames_dir" ]; then
  echo "seven_scenes_noisy: no 7-Scenes frames at $frames_dir (clone ../shared beside the repo)" >&2
  # A user's clone skips (77); CI must not pass by skipping.
  [ "${CI:-}" = true ] && exit 1 || exit 77
fi
exp_data kinect,noisy-kinect

exp_train kinect.geometry --sensors kinect --geometry --epochs "$base_epochs"
pair=(--sensors kinect,noisy-kinect --frame-step 10 --target visible --geometry --epochs "$finetune_epochs"
      --init-from "$(exp_model kinect.geometry)")
exp_train kinect+noisy-kinect.geometry-standard "${pair[@]}"
exp_train kinect+noisy-kinect.geometry-learned "${pair[@]}" --features d,g

# The Python module of the same build as the CLI.
PYTHONPATH="$(cd "$(dirname "$bin")/../.." && pwd)/python${PYTHONPATH:+:$PYTHONPATH}" /usr/bin/python3 \
    "$here/experiments/seven_scenes_noisy.py" "$frames_dir" "$work/eval" \
    "$(exp_model kinect+noisy-kinect.geometry-standard)" "$(exp_model kinect+noisy-kinect.geometry-learned)"
rows=(input standard inverse-variance inverse-depth learned)
# The paper's Table 1 (ScanNet, real Kinect + simulated noisy Kinect, semantic): TP, distance, SA, FA.
exp_table --paper "input=0.507,3.376,0.55,0.79" --paper "standard=0.837,1.606,0.79,0.96" \
          --paper "learned=0.953,1.410,0.90,0.97"
