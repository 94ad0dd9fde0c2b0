#!/usr/bin/env bash
# Builds and runs the benchmarks, printing figures and ratios against peers measured in the
# same run. Not part of the test suite.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${SEMFUSE_BUILD_DIR:-$here/build}"
"$here/scripts/setup.sh" --build-dir "$build_dir"
data="$here/../shared/data/7scenes-50"
echo "== TSDF integration: semfuse vs Open3D ScalableTSDFVolume =="
"$build_dir/bench/bench_tsdf_integration" "$data" --repeats "${REPEATS:-5}"
echo
echo "== Sparse fusion at scale: a 1000-frame 640x480 kinect sequence, whole process and accuracy against the truth =="
seq="$(mktemp -d)"
"$build_dir/apps/semfuse/semfuse" simulate --scenes 1 --frames 1000 --sensors kinect:640x480 --seed 11 --split 0,0,1 -q --out "$seq/sim"
BUILD="$build_dir" "$here/bench/fuse_process.sh" "$seq/sim/scene_0000" kinect 0.02
"$build_dir/bench/bench_surface_accuracy" "$seq/sim/scene_0000" --voxel-size 0.02
rm -rf "$seq"
echo
echo "== Simulator: 3 sensors x 100 frames at 320x240 =="
"$build_dir/bench/bench_simulate" --frames 100 --repeats "${REPEATS:-3}"
echo
echo "== Reconstruction network: one training step (batch 4, K=12, 24^3, 3 levels x 50 iterations) =="
"$build_dir/bench/bench_nn" --train-step --repeats "${REPEATS:-3}"
echo
echo "== Reconstruction network: one primal-dual iteration, fused kernels vs LibTorch operators (2 M voxels) =="
"$build_dir/bench/bench_nn" --iteration --voxels 2e6 --repeats "${REPEATS:-5}"
echo
echo "== Learned confidences: the confidence networks per million observed voxels =="
"$build_dir/bench/bench_nn" --confidence --repeats "${REPEATS:-5}"
echo
echo "== Reconstruction network: whole-scene inference, 320 x 240 x 196 = 15 M voxels, 3 levels x 50 iterations (~4 min) =="
"$build_dir/bench/bench_nn" --inference
echo
echo "== Tiling: label agreement with untiled inference against the margin (shipped model, generated room) =="
room="$(mktemp -d)"
trap 'rm -rf "$room"' EXIT
"$build_dir/apps/semfuse/semfuse" simulate --scenes 1 --seed 2026 --sensors kinect --frames 100 --split 0,0,1 -q --out "$room/sim"
"$build_dir/bench/bench_nn" --margin-curve "$here/models/kinect.standard.pt" "$room/sim/scene_0000" --tile 32
echo
echo "== Python: semfuse.fuse against the C++ call it wraps (50 7-Scenes frames at 2 cm) =="
"$here/bench/python_overhead.sh" "$build_dir" "$data"
