#!/usr/bin/env bash
# The two pairs of the paper's protocol (kinect + noisy-kinect, kinect + stereo-sgbm) at the
# paper's density of views. The campaign's rooms are 100-frame scans (3.3 s at 30 Hz on loops of
# 2.2–3.5 m), so "every 10th frame" leaves 10 views of a whole room, 22–33 cm apart; a ScanNet
# scan lasts minutes, and every 10th of its frames (3 Hz) is still hundreds of views about 10 cm
# apart. Here the same held-out rooms (seed 2000, the same scene.ply) are scanned ten times as
# long (1000 frames: 33 s at the simulator's 0.5 m/s, loops of 6.9–11.1 m), inputs are every
# 10th frame (100 views, 7–11 cm apart) and the visible ground truth is what the dense perfect
# trajectory of all 1000 frames sees. The shipped pair networks are scored unchanged (they were
# trained on the short scans). kinect + noisy-kinect: input, standard, learned, the standard
# network on the clean Kinect alone and (full profile) the other two training seeds of the
# standard and learned pair; kinect + stereo-sgbm (stereo at 15 Hz, so 50 of its views): input,
# standard, 1/σ_z(D)² and learned.
# Usage: experiments/view_density.sh quick|full [WORKDIR]
# quick: minutes (a CI test checks its table); full: about 45 min on 2 cores (docs/results.md).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
exp_init view_density "${1:?usage: view_density.sh quick|full [WORKDIR]}" "${2:-}"
frames=$((frames * 10))
# The campaign's sensors: each sensor's frames are the same whichever others are simulated.
[ -d "$work/test" ] || "$bin" simulate --scenes "$scenes_test" --seed 2000 --sensors kinect,noisy-kinect,stereo-sgbm@15 \
    --frames "$frames" "${size[@]}" --split 0,0,1 --out "$work/test" -q

models="$here/models"
inputs=(--sensors kinect,noisy-kinect --frame-step 10)
exp_row input fuse "${inputs[@]}"
exp_row standard reconstruct "${inputs[@]}" --model "$models/kinect+noisy-kinect.standard.pt"
exp_row learned reconstruct "${inputs[@]}" --model "$models/kinect+noisy-kinect.learned.pt"
exp_row standard-kinect-only reconstruct --sensors kinect --frame-step 10 --model "$models/kinect+noisy-kinect.standard.pt"
if [ "$profile" = full ]; then
  for seed in 1 2; do
    for kind in standard learned; do
      exp_row "$kind.seed$seed" reconstruct "${inputs[@]}" \
          --model "$models/campaign/kinect+noisy-kinect.$kind.seed$seed.best.pt"
    done
  done
fi
stereo=(--sensors kinect,stereo-sgbm --frame-step 10)
exp_row stereo-input fuse "${stereo[@]}"
exp_row stereo-standard reconstruct "${stereo[@]}" --model "$models/kinect+stereo-sgbm.standard.pt"
exp_row stereo-inverse-variance reconstruct "${stereo[@]}" --model "$models/kinect+stereo-sgbm.standard.pt" \
    --weighting inverse-variance
exp_row stereo-learned reconstruct "${stereo[@]}" --model "$models/kinect+stereo-sgbm.learned.pt"
exp_table --paper "input=0.507,3.376,0.55,0.79" --paper "standard=0.837,1.606,0.79,0.96" \
          --paper "learned=0.953,1.410,0.90,0.97"
