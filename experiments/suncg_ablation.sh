#!/usr/bin/env bash
# The paper's SUNCG ablation (its Fig. 3) on generated rooms: a stereo matcher (SGBM) and a
# Kinect, each alone, then together with each seeing half of the trajectory ("half": completion
# from complementary views) with standard fusion and with learned confidences from depth
# patches (d) and gradients (g), then both seeing every view, and a perfect sensor as the upper
# bound. Beyond the paper: standard fusion and the hand-crafted weightings 1/σ_z(D)² and 1/D² of
# both sensors on every view, so that learned confidences are measured against them.
# Usage: experiments/suncg_ablation.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: hours, resumable (docs/results.md).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init suncg_ablation "${1:?usage: suncg_ablation.sh quick|full [WORKDIR]}" "${2:-}"
exp_data perfect,kinect,stereo-sgbm@15

# Single-sensor networks (exp_base: the shipped Kinect network, the others fine-tuned from it);
# the pairs start from the Kinect network.
exp_base stereo-sgbm.standard stereo-sgbm
exp_base kinect.standard kinect
exp_base perfect.standard perfect
pair=(--sensors kinect,stereo-sgbm --epochs "$finetune_epochs" --init-from "$(exp_model kinect.standard)")
exp_train half.standard "${pair[@]}" --split-views
exp_train half.learned-d "${pair[@]}" --split-views --features d
exp_train half.learned-dg "${pair[@]}" --split-views --features d,g
exp_train full.standard "${pair[@]}"
exp_train full.learned-dg "${pair[@]}" --features d,g

both=(--sensors kinect,stereo-sgbm)
exp_row stereo reconstruct --sensors stereo-sgbm --model "$(exp_model stereo-sgbm.standard)"
exp_row kinect reconstruct --sensors kinect --model "$(exp_model kinect.standard)"
exp_row half reconstruct "${both[@]}" --split-views --model "$(exp_model half.standard)"
exp_row half-d reconstruct "${both[@]}" --split-views --model "$(exp_model half.learned-d)"
exp_row half-dg reconstruct "${both[@]}" --split-views --model "$(exp_model half.learned-dg)"
exp_row full reconstruct "${both[@]}" --model "$(exp_model full.standard)"
exp_row full-inverse-variance reconstruct "${both[@]}" --model "$(exp_model full.standard)" --weighting inverse-variance
exp_row full-inverse-depth reconstruct "${both[@]}" --model "$(exp_model full.standard)" --weighting inverse-depth
exp_row full-dg reconstruct "${both[@]}" --model "$(exp_model full.learned-dg)"
exp_row perfect reconstruct --sensors perfect --model "$(exp_model perfect.standard)"
# The paper's Fig. 3 (SUNCG, 38 classes): semantic accuracy over the whole dataset.
exp_table --paper-heading "SA" --paper stereo=0.71 --paper kinect=0.77 --paper half=0.76 --paper half-d=0.77 \
          --paper half-dg=0.78 --paper full-dg=0.786 --paper perfect=0.794
