#!/usr/bin/env bash
# The training campaign of the shipped models (models/README.md): generates the campaign data once
# (100 training + 6 validation rooms, seed 1000; 10 held-out test rooms, seed 2000), then trains
# each named model, or continues it with --resume when its checkpoint exists — run it again after
# an interruption and it goes on where the last checkpoint left off.
# Usage: scripts/train_models.sh WORKDIR MODEL...
#   MODEL: kinect.standard | kinect+noisy-kinect.standard | kinect+noisy-kinect.learned |
#          kinect+stereo-sgbm.standard | kinect+stereo-sgbm.learned |
#          kinect+stereo-sgbm.learned-prior (confidences as a correction of 1/σ², docs/model.md) |
#          kinect+noisy-kinect.standard-classweighted (L_s weighted by the inverse square root of
#          each class's frequency, docs/model.md; else the standard pair's command)
# Checkpoints: WORKDIR/models/MODEL.pt (+ .best.pt, .log.csv, .log.json); copy MODEL.best.pt into
# models/ to ship it. SEED (default 0) seeds the network and the crops; a seed other than 0 trains
# MODEL.seedN.pt (the three-seed spread of a pair, docs/results.md).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${SEMFUSE_BIN:-$here/build/apps/semfuse/semfuse}"
work="${1:?usage: scripts/train_models.sh WORKDIR MODEL...}"
shift
seed="${SEED:-0}"
mkdir -p "$work/models"
sensors=kinect,noisy-kinect,stereo-sgbm@15
[ -d "$work/rooms" ] || "$bin" simulate --scenes 106 --seed 1000 --sensors "$sensors" --frames 100 \
    --split 0.943,0.057,0 --out "$work/rooms" -q
[ -d "$work/test" ] || "$bin" simulate --scenes 10 --seed 2000 --sensors "$sensors" --frames 100 \
    --split 0,0,1 --out "$work/test" -q

# Shared by every model: 3 levels × 20 iterations (docs/results.md says why not 50), 24³ crops
# around surfaces, batch 4 × 2 accumulated (8 crops per step), Adam 1e-3 with 100 warm-up steps
# and a cosine to 1e-5, EMA 0.998 of the weights (validation and the best checkpoint use it).
common=(--data "$work/rooms" --iterations 20 --batch 4 --accumulate 2 --crop 24 --crops-per-scene 1
        --lr 1e-3 --warmup-steps 100 --schedule cosine --min-lr 1e-5 --ema 0.998
        --validate-every 5 --checkpoint-every 2 --seed "$seed")
# The pairs are scored in the paper's protocol (inputs from every 10th frame, visible ground
# truth) and start from the single-sensor network; standard and learned share data and schedule.
# Learned models take the paper's groups (d, g, n where the sensor is stereo) and ours, o and z
# (docs/model.md): without them the confidences cannot find outliers or weigh by depth.
pair=(--frame-step 10 --target visible --epochs 60 --init-from "$work/models/kinect.standard.best.pt")

for m in "$@"; do
  case "$m" in
    kinect.standard) args=(--sensors kinect --epochs 200) ;;
    kinect+noisy-kinect.standard) args=(--sensors kinect,noisy-kinect "${pair[@]}") ;;
    kinect+noisy-kinect.learned) args=(--sensors kinect,noisy-kinect --features d,g,o,z "${pair[@]}") ;;
    kinect+stereo-sgbm.standard) args=(--sensors kinect,stereo-sgbm "${pair[@]}") ;;
    kinect+stereo-sgbm.learned) args=(--sensors kinect,stereo-sgbm --features d,g,n,o,z "${pair[@]}") ;;
    kinect+noisy-kinect.standard-classweighted)
      args=(--sensors kinect,noisy-kinect --class-weighting inverse-sqrt "${pair[@]}") ;;
    kinect+stereo-sgbm.learned-prior)
      args=(--sensors kinect,stereo-sgbm --features d,g,n,o,z --confidence-prior inverse-variance "${pair[@]}") ;;
    *) echo "train_models.sh: unknown model '$m'" >&2; exit 2 ;;
  esac
  name="$m$([ "$seed" = 0 ] || echo ".seed$seed")"
  out="$work/models/$name.pt"
  if [ -f "$out" ]; then
    "$bin" train --resume --out "$out" >> "$work/models/$name.train.log" 2>&1
  else
    echo "semfuse train ${common[*]} ${args[*]} --out $out" > "$work/models/$name.command"
    "$bin" train "${common[@]}" "${args[@]}" --out "$out" >> "$work/models/$name.train.log" 2>&1
  fi
  echo "trained $name: $out"
done
