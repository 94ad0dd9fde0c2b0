#!/usr/bin/env bash
# The paper's ETH3D experiment (its Table 2) on generated rooms: two sensors of different
# resolution and noise — a sparse, accurate scanner-like sensor (a time-of-flight model at
# 64×48, 5 Hz: 1 cm + 0.5 % noise, 1/25 of the camera's pixels) and a dense, noisy camera (SGBM
# stereo at 320×240, 15 Hz). Rows: input, each sensor alone, standard fusion, the hand-crafted
# 1/σ_z(D)² and 1/D², and learned confidences (d, g). ETH3D has no semantics (the paper's label
# set is occupied / free); generated rooms keep their classes, so SA here is semantic.
# Usage: experiments/two_resolutions.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: hours, resumable (docs/results.md).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init two_resolutions "${1:?usage: two_resolutions.sh quick|full [WORKDIR]}" "${2:-}"
# The sensors' resolutions are fixed whatever the profile's default image size.
size=()
exp_data tof:64x48@5,stereo-sgbm:320x240@15

exp_base tof.standard tof
exp_base stereo-sgbm.standard stereo-sgbm
pair=(--sensors tof,stereo-sgbm --epochs "$finetune_epochs" --init-from "$(exp_model stereo-sgbm.standard)")
exp_train pair.standard "${pair[@]}"
exp_train pair.learned-dg "${pair[@]}" --features d,g

both=(--sensors tof,stereo-sgbm)
exp_row input fuse "${both[@]}"
exp_row scanner reconstruct --sensors tof --model "$(exp_model tof.standard)"
exp_row camera reconstruct --sensors stereo-sgbm --model "$(exp_model stereo-sgbm.standard)"
exp_row standard reconstruct "${both[@]}" --model "$(exp_model pair.standard)"
exp_row inverse-variance reconstruct "${both[@]}" --model "$(exp_model pair.standard)" --weighting inverse-variance
exp_row inverse-depth reconstruct "${both[@]}" --model "$(exp_model pair.standard)" --weighting inverse-depth
exp_row learned reconstruct "${both[@]}" --model "$(exp_model pair.learned-dg)"
# The paper's Table 2 (ETH3D, laser scan ground truth, occupied / free): SA, FA.
exp_table --paper-heading "SA / FA" --paper standard=0.50,0.96 --paper learned=0.59,0.97
