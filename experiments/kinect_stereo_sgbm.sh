#!/usr/bin/env bash
# Two sensors of different noise in the paper's protocol: a Kinect and SGBM stereo, inputs from
# every 10th frame, scored against the ground truth a dense perfect trajectory sees. Rows: input
# (the fused data term's argmin), standard fusion, the hand-crafted 1/σ_z(D)² (Nguyen's model for
# the Kinect, z²·σ_d/(f·b) for SGBM) on the same standard network, and learned confidences
# (d, g, n, o, z), learned from scratch and as a correction of 1/σ_z(D)² (--confidence-prior
# inverse-variance; shipped as kinect+stereo-sgbm.learned.pt). Where the sensors' noise differs
# the weightings can differ from the uniform mean (for kinect + noisy-kinect they cannot: both
# have the same noise model).
# Usage: experiments/kinect_stereo_sgbm.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: hours, resumable (docs/results.md). With
# WORKDIR the campaign's (scripts/train_models.sh), its data and models are reused.
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init kinect_stereo_sgbm "${1:?usage: kinect_stereo_sgbm.sh quick|full [WORKDIR]}" "${2:-}"
exp_data kinect,stereo-sgbm@15

pair=(--sensors kinect,stereo-sgbm --frame-step 10 --target visible --epochs "$finetune_epochs")
# Named as the campaign's, so that the full profile reuses them.
exp_base kinect.standard kinect
exp_train kinect+stereo-sgbm.standard "${pair[@]}" --init-from "$(exp_model kinect.standard)"
exp_train kinect+stereo-sgbm.learned "${pair[@]}" --features d,g,n,o,z --init-from "$(exp_model kinect.standard)"
# The same, its confidences learned as a correction of each sensor's 1/σ_z(D)² (docs/model.md).
exp_train kinect+stereo-sgbm.learned-prior "${pair[@]}" --features d,g,n,o,z --confidence-prior inverse-variance \
    --init-from "$(exp_model kinect.standard)"

# Row names carry the pair, so that they share a work directory with kinect_noisy_kinect.sh.
inputs=(--sensors kinect,stereo-sgbm --frame-step 10)
exp_row stereo-input fuse "${inputs[@]}"
exp_row stereo-standard reconstruct "${inputs[@]}" --model "$(exp_model kinect+stereo-sgbm.standard)"
exp_row stereo-inverse-variance reconstruct "${inputs[@]}" --model "$(exp_model kinect+stereo-sgbm.standard)" \
    --weighting inverse-variance
exp_row stereo-learned reconstruct "${inputs[@]}" --model "$(exp_model kinect+stereo-sgbm.learned)"
exp_row stereo-learned-prior reconstruct "${inputs[@]}" --model "$(exp_model kinect+stereo-sgbm.learned-prior)"
exp_table
