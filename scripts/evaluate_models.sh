#!/usr/bin/env bash
# Scores trained models on the campaign's held-out test rooms (models/README.md) in both
# protocols and prints one markdown table: mean, standard deviation and per-room range.
# Usage: scripts/evaluate_models.sh WORKDIR OUTDIR MODEL...
#   MODEL: a checkpoint path or a campaign name (kinect.standard, kinect+noisy-kinect.learned,
#   …, optionally with a seed suffix such as kinect+noisy-kinect.learned.seed1), which means
#   WORKDIR/models/NAME.best.pt. The sensors are the part of the name before the first '.';
#   pairs are fused from every 10th frame (the paper's protocol), single sensors from every frame
#   (FRAME_STEP overrides both).
# Each room's reconstruction and metrics.json stay in OUTDIR/NAME/scene_XXXX (an existing one is
# reused, so an interrupted run goes on where it stopped).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${SEMFUSE_BIN:-$here/build/apps/semfuse/semfuse}"
work="${1:?usage: scripts/evaluate_models.sh WORKDIR OUTDIR MODEL...}"
out="${2:?usage: scripts/evaluate_models.sh WORKDIR OUTDIR MODEL...}"
shift 2
mkdir -p "$out"
names=()
for m in "$@"; do
  if [ -f "$m" ]; then model="$m"; name="$(basename "$m" .pt)"; name="${name%.best}"
  else model="$work/models/$m.best.pt"; name="$m"; fi
  [ -f "$model" ] || { echo "evaluate_models.sh: no checkpoint $model" >&2; exit 2; }
  sensors="${name%%.*}"
  sensors="${sensors//+/,}"
  step="${FRAME_STEP:-$([[ "$sensors" == *,* ]] && echo 10 || echo 1)}"
  for room in "$work"/test/scene_*; do
    dir="$out/$name/$(basename "$room")"
    [ -f "$dir/metrics.json" ] && continue
    "$bin" reconstruct --dataset "$room" --model "$model" --sensors "$sensors" --frame-step "$step" \
        --out "$dir" --force -q
    "$bin" eval --pred "$dir" --gt "$room" > "$dir/eval.txt"
  done
  echo "$name: model $model, sensors $sensors, frame step $step" >&2
  names+=("$name")
done
python3 "$here/scripts/summarize_metrics.py" "$out" "${names[@]}"
