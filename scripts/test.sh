#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the whole test suite.
# Real-data tests read ../shared/data; they skip visibly without it, and fail when CI=true.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${SEMFUSE_BUILD_DIR:-$here/build}"
"$here/scripts/setup.sh" --build-dir "$build_dir" --test-tools
cd "$build_dir"
ctest --output-on-failure --parallel "$(nproc)" --timeout 900
