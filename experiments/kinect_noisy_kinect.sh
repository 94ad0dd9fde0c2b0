#!/usr/bin/env bash
# The paper's ScanNet experiment (its Table 1) on generated rooms: a Kinect and a noisy Kinect
# (1 % of the pixels replaced by N(0, 2 m) outliers), inputs from every 10th frame, scored against
# the ground truth a dense perfect trajectory sees. Rows: input (the fused data term's argmin),
# standard fusion (Cherabier et al.), the hand-crafted weightings 1/σ_z(D)² and 1/D² on the same
# standard network, learned confidences (d, g, o, z), and the standard network on the clean Kinect alone.
# Usage: experiments/kinect_noisy_kinect.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: hours, resumable (docs/results.md).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init kinect_noisy_kinect "${1:?usage: kinect_noisy_kinect.sh quick|full [WORKDIR]}" "${2:-}"
exp_data kinect,noisy-kinect

pair=(--sensors kinect,noisy-kinect --frame-step 10 --target visible --epochs "$finetune_epochs")
# Named as the campaign's (scripts/train_models.sh), so that the full profile reuses them.
exp_base kinect.standard kinect
exp_train kinect+noisy-kinect.standard "${pair[@]}" --init-from "$(exp_model kinect.standard)"
exp_train kinect+noisy-kinect.learned "${pair[@]}" --features d,g,o,z --init-from "$(exp_model kinect.standard)"

inputs=(--sensors kinect,noisy-kinect --frame-step 10)
exp_row input fuse "${inputs[@]}"
exp_row standard reconstruct "${inputs[@]}" --model "$(exp_model kinect+noisy-kinect.standard)"
exp_row inverse-variance reconstruct "${inputs[@]}" --model "$(exp_model kinect+noisy-kinect.standard)" --weighting inverse-variance
exp_row inverse-depth reconstruct "${inputs[@]}" --model "$(exp_model kinect+noisy-kinect.standard)" --weighting inverse-depth
exp_row learned reconstruct "${inputs[@]}" --model "$(exp_model kinect+noisy-kinect.learned)"
# What the noisy copy adds at all: the standard network on the clean Kinect's frames alone.
exp_row standard-kinect-only reconstruct --sensors kinect --frame-step 10 --model "$(exp_model kinect+noisy-kinect.standard)"
# The paper's Table 1 (ScanNet, real Kinect + simulated noisy Kinect): TP, distance, SA, FA.
exp_table --paper "input=0.507,3.376,0.55,0.79" --paper "standard=0.837,1.606,0.79,0.96" \
          --paper "learned=0.953,1.410,0.90,0.97"
