#!/usr/bin/env bash
# Overhead of the Python path over the C++ call it wraps: the 50 shared 7-Scenes frames fused at
# 2 cm by `semfuse.fuse` (open + fuse + the arrays) and by bench_fuse_dataset (the same library
# calls), alternating, REPEATS runs each; prints both medians and their ratio.
# Usage: bench/python_overhead.sh [BUILD_DIR] [DATASET]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
data="${2:-$here/../shared/data/7scenes-50}"
repeats="${REPEATS:-5}"
cpp=() py=()
for r in $(seq "$repeats"); do
  cpp+=("$("$build/bench/bench_fuse_dataset" "$data" 0.02 1 | sed -n 's/^c++ median: \([0-9.]*\) s/\1/p')")
  py+=("$(PYTHONPATH="$build/python" /usr/bin/python3 - "$data" <<'PY'
import sys, time
import numpy as np
import semfuse as sf
t = time.perf_counter()
fused = sf.fuse(sf.open_dataset(sys.argv[1]), voxel_size=0.02)
arrays = (fused.tsdf, fused.weight, fused.labels, fused.data_term, fused.observed)
assert all(isinstance(a, np.ndarray) for a in arrays)
print(f"{time.perf_counter() - t:.3f}")
PY
)")
  echo "run $r: c++ ${cpp[-1]} s, python ${py[-1]} s"
done
python3 - "${cpp[*]}" "${py[*]}" <<'PY'
import statistics, sys
c = [float(x) for x in sys.argv[1].split()]
p = [float(x) for x in sys.argv[2].split()]
mc, mp = statistics.median(c), statistics.median(p)
print(f"median over {len(c)} runs: c++ {mc:.3f} s, python {mp:.3f} s, python / c++ = {mp / mc:.3f}")
PY
