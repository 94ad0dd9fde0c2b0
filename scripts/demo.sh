#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the main job on an embedded default: a
# generated room seen by a simulated Kinect, reconstructed by the shipped model
# (models/kinect.standard.pt), scored against its ground truth and rendered. Results go to out/demo
# (replaced on every run); extra arguments are passed to `semfuse reconstruct`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${SEMFUSE_BUILD_DIR:-$here/build}"
"$here/scripts/setup.sh" --build-dir "$build_dir"
semfuse="$build_dir/apps/semfuse/semfuse"
scene="$here/out/demo-scene"
# A held-out room (seed 2026 is not among the training rooms of the shipped model).
"$semfuse" simulate --scenes 1 --seed 2026 --sensors kinect --frames 100 --split 0,0,1 \
  --out "$scene" --force -q
"$semfuse" reconstruct --dataset "$scene/scene_0000" --out "$here/out/demo" --force "$@"
"$semfuse" eval --pred "$here/out/demo" --gt "$scene/scene_0000"
"$semfuse" render --input "$here/out/demo" --cut-above 1.6 --out "$here/out/demo/classes.png"
echo "demo.sh: results in $here/out/demo (summary.json, volumes.npz, mesh_*.ply, metrics.json, classes.png)"
echo "demo.sh: report (open it in a browser): $here/out/demo/index.html"
