#!/usr/bin/env bash
# Reproduces the quality tables of docs/results.md: generated rooms (kinect, noisy-kinect,
# stereo-sgbm), a standard-fusion network, learned confidences for two sensor pairs and the
# feature-group ablation, each evaluated on the held-out test scenes against the "input" row.
# Usage: scripts/experiments.sh [WORKDIR] (default out/experiments). ~1.5 h on 2 cores.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${SEMFUSE_BIN:-$here/build/apps/semfuse/semfuse}"
work="${1:-$here/out/experiments}"
mkdir -p "$work"
data="$work/rooms"
# Shared settings of every run (docs/results.md says why they differ from the paper's).
common=(--data "$data" --iterations "${ITERATIONS:-20}" --lr 1e-3 --crops-per-scene 4 --validate-every 10 -q)
[ -d "$data" ] || "$bin" simulate --scenes 14 --seed 1 --sensors kinect,noisy-kinect,stereo-sgbm \
    --frames 100 --split 0.65,0.15,0.2 --out "$data" -q

train() {  # NAME ARGS...: trains $work/NAME.pt unless it exists
  local name="$1"; shift
  [ -f "$work/$name.pt" ] || "$bin" train "${common[@]}" --out "$work/$name.pt" "$@"
  echo "trained $name"
}
train kinect --sensors kinect --epochs "${BASE_EPOCHS:-40}"
# Pairs: 8 epochs at --lr, then 8 at a tenth of it (a constant 1e-3 keeps the validation SA
# swinging by ±0.1 from one validation to the next; docs/results.md).
ft=(--init-from "$work/kinect.pt" --epochs "${FT_EPOCHS:-16}" --lr-decay-every "${FT_DECAY_EVERY:-8}" --lr-decay 0.1)
train kinect+noisy-standard --sensors kinect,noisy-kinect "${ft[@]}"
train kinect+noisy-learned-dg --sensors kinect,noisy-kinect --features d,g "${ft[@]}"
train kinect+stereo-standard --sensors kinect,stereo-sgbm "${ft[@]}"
train kinect+stereo-learned-d --sensors kinect,stereo-sgbm --features d "${ft[@]}"
train kinect+stereo-learned-dg --sensors kinect,stereo-sgbm --features d,g "${ft[@]}"
train kinect+stereo-learned-dgn --sensors kinect,stereo-sgbm --features d,g,n "${ft[@]}"
train kinect+stereo-learned-dgn-count --sensors kinect,stereo-sgbm --features d,g,n,count "${ft[@]}"

# Evaluation on the test split: one line per (configuration, scene), then the means.
tests=$(sed -n '/"test"/,/]/p' "$data/splits.json" | grep -o 'scene_[0-9]*')
results="$work/results.txt"
: > "$results"
row() {  # CONFIG SCENE_OUT SCENE
  "$bin" eval --pred "$2" --gt "$data/$3" --out "$2/metrics.json" | head -1 |
    awk -v c="$1" -v s="$3" '{print c, s, $2, $4, $8, $10}' >> "$results"
}
for s in $tests; do
  for sensors in kinect kinect,noisy-kinect kinect,stereo-sgbm; do
    out="$work/eval/input-${sensors/,/+}/$s"
    [ -d "$out" ] || "$bin" fuse --dataset "$data/$s" --sensors "$sensors" --out "$out" -q
    row "input:$sensors" "$out" "$s"
  done
  for m in kinect kinect+noisy-standard kinect+noisy-learned-dg \
           kinect+stereo-standard kinect+stereo-learned-d kinect+stereo-learned-dg kinect+stereo-learned-dgn \
           kinect+stereo-learned-dgn-count; do
    out="$work/eval/$m/$s"
    [ -d "$out" ] || "$bin" reconstruct --dataset "$data/$s" --model "$work/$m.pt" --out "$out" -q
    row "$m" "$out" "$s"
  done
done
echo "configuration                    SA      FA      TP      dist(vox)   (mean over $(echo $tests | wc -w) test scenes)"
awk '{n[$1]++; sa[$1]+=$3; fa[$1]+=$4; tp[$1]+=$5; d[$1]+=$6; if (!($1 in o)) {o[$1]=++k; name[k]=$1}}
     END {for (i=1;i<=k;i++) {c=name[i]; printf "%-32s %.4f  %.4f  %.4f  %.3f\n", c, sa[c]/n[c], fa[c]/n[c], tp[c]/n[c], d[c]/n[c]}}' "$results"
