#!/usr/bin/env bash
# Installs the Debian packages semfuse needs (only those missing) and builds it in Release.
# Usage: scripts/setup.sh [--no-build] [--build-dir DIR] [--test-tools]
#   --test-tools: also what only the test suite needs (a headless browser for the report test).
# Works as root or with sudo. Idempotent: a second run installs nothing and rebuilds incrementally.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${SEMFUSE_BUILD_DIR:-$here/build}"
do_build=1
test_tools=0
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) do_build=0 ;;
    --test-tools) test_tools=1 ;;
    --build-dir) build_dir="$2"; shift ;;
    *) echo "setup.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done

# docs/method.md §10. libopenblas0-openmp: without it LibTorch's matrix products run on reference BLAS.
packages=(
  build-essential cmake ninja-build pkg-config ccache git
  libeigen3-dev libopencv-dev libembree-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev libzip-dev libdeflate-dev libisal-dev libnanoflann-dev
  libtinyobjloader-dev pybind11-dev python3-dev python3-numpy
  libtorch-dev libopenblas0-openmp libgloo-dev
  libopen3d-dev
)
# The report test opens index.html in a real headless browser.
[ "$test_tools" -eq 1 ] && packages+=(chromium python3-pytest)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup.sh: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup.sh: need root or sudo to install packages" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Debian ships alternatives for libblas; make sure the OpenMP OpenBLAS is the one selected.
if [ "$(id -u)" -eq 0 ] && command -v update-alternatives >/dev/null; then
  for alt in libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu; do
    target=$(update-alternatives --list "$alt" 2>/dev/null | grep openblas-openmp | head -n1 || true)
    [ -n "$target" ] && update-alternatives --set "$alt" "$target" >/dev/null 2>&1 || true
  done
fi

if [ "$do_build" -eq 1 ]; then
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
  cmake --build "$build_dir" --parallel "$(nproc)"
fi
