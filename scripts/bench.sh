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
echo "== Simulator: 3 sensors x 100 frames at 320x240 =="
"$build_dir/bench/bench_simulate" --frames 100 --repeats "${REPEATS:-3}"
echo
echo "== Reconstruction network: one training step (batch 4, K=12, 24^3, 3 levels x 50 iterations) =="
"$build_dir/bench/bench_nn" --train-step --repeats "${REPEATS:-3}"
