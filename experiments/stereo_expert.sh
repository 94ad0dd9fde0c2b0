#!/usr/bin/env bash
# The paper's stereo "expert system" (its Fig. 5) on generated rooms: four depth-from-images
# methods — OpenCV's block matching (BM) and semi-global matching (SGBM), a learned-stereo-like
# model (stereo-net, standing in for PSMNet) and a monocular-network-like one (mono, for FCRN) —
# each alone, then the three stereo methods fused with learned confidences from depth patches
# (d), gradients (g) and stereo-patch NCC (n), and all four with (d, g). Beyond the paper:
# standard fusion and the hand-crafted 1/σ_z(D)² and 1/D² of the three stereo methods.
# Usage: experiments/stereo_expert.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: hours, resumable (docs/results.md).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init stereo_expert "${1:?usage: stereo_expert.sh quick|full [WORKDIR]}" "${2:-}"
exp_data stereo-sgbm,stereo-bm,stereo-net,mono@15

for m in stereo-sgbm stereo-bm stereo-net mono; do
  exp_base "$m.standard" "$m"
done
three=(--sensors stereo-sgbm,stereo-bm,stereo-net)
tuned=(--epochs "$finetune_epochs" --init-from "$(exp_model stereo-sgbm.standard)")
exp_train abc.standard "${three[@]}" "${tuned[@]}"
exp_train abc.learned-d "${three[@]}" "${tuned[@]}" --features d
exp_train abc.learned-dg "${three[@]}" "${tuned[@]}" --features d,g
exp_train abc.learned-dgn "${three[@]}" "${tuned[@]}" --features d,g,n
exp_train abcd.learned-dg --sensors stereo-sgbm,stereo-bm,stereo-net,mono "${tuned[@]}" --features d,g

exp_row sgbm reconstruct --sensors stereo-sgbm --model "$(exp_model stereo-sgbm.standard)"
exp_row bm reconstruct --sensors stereo-bm --model "$(exp_model stereo-bm.standard)"
exp_row stereo-net reconstruct --sensors stereo-net --model "$(exp_model stereo-net.standard)"
exp_row mono reconstruct --sensors mono --model "$(exp_model mono.standard)"
exp_row abc reconstruct "${three[@]}" --model "$(exp_model abc.standard)"
exp_row abc-inverse-variance reconstruct "${three[@]}" --model "$(exp_model abc.standard)" --weighting inverse-variance
exp_row abc-inverse-depth reconstruct "${three[@]}" --model "$(exp_model abc.standard)" --weighting inverse-depth
exp_row abc-d reconstruct "${three[@]}" --model "$(exp_model abc.learned-d)"
exp_row abc-dg reconstruct "${three[@]}" --model "$(exp_model abc.learned-dg)"
exp_row abc-dgn reconstruct "${three[@]}" --model "$(exp_model abc.learned-dgn)"
exp_row abcd-dg reconstruct --sensors stereo-sgbm,stereo-bm,stereo-net,mono --model "$(exp_model abcd.learned-dg)"
# The paper's Fig. 5 (SUNCG; A SGBM, B BM, C PSMNet, D FCRN): semantic accuracy.
exp_table --paper-heading "SA" --paper sgbm=0.71 --paper bm=0.71 --paper stereo-net=0.69 --paper mono=0.44 \
          --paper abc-d=0.72 --paper abc-dg=0.725 --paper abc-dgn=0.735 --paper abcd-dg=0.73
