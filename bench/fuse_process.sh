#!/usr/bin/env bash
# Whole process, semfuse against Open3D: `semfuse fuse` end to end (decode, fuse, mesh, write its
# outputs) against Open3D reading the same depth frames, integrating them and writing its mesh
# (bench_open3d_fuse_peer), alternately, REPEATS times each; prints wall times, peak memory and
# their medians and ratio. Usage: bench/fuse_process.sh SCENE_DIR [SENSOR=kinect] [VOXEL=0.02]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$here/build}"
scene="${1:?usage: bench/fuse_process.sh SCENE_DIR [SENSOR] [VOXEL]}"
sensor="${2:-kinect}"
voxel="${3:-0.02}"
repeats="${REPEATS:-3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run() {  # NAME COMMAND...: one timed run, "NAME seconds peak_kB"
  local name="$1"; shift
  /usr/bin/time -f "%e %M" -o "$tmp/time" "$@" > "$tmp/out" 2>&1 || { cat "$tmp/out" >&2; exit 1; }
  echo "$name $(cat "$tmp/time")"
}
for r in $(seq "$repeats"); do
  run semfuse "$build/apps/semfuse/semfuse" fuse -q --dataset "$scene" --sensors "$sensor" --voxel-size "$voxel" \
      --out "$tmp/semfuse" --force
  run open3d "$build/bench/bench_open3d_fuse_peer" "$scene" "$sensor" "$voxel" "$tmp/open3d.ply"
done | tee "$tmp/runs"
python3 - "$tmp/runs" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    name, s, kb = line.split()
    runs.setdefault(name, []).append((float(s), int(kb)))
med = {n: statistics.median(s for s, _ in v) for n, v in runs.items()}
peak = {n: max(kb for _, kb in v) / 2**20 for n, v in runs.items()}
for n in med:
    print(f"{n:8s} median {med[n]:.2f} s, peak memory {peak[n]:.2f} GiB")
print(f"open3d / semfuse wall time: {med['open3d'] / med['semfuse']:.2f}x")
PY
