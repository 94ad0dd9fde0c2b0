#!/usr/bin/env bash
# The installed package from a clean prefix: `cmake --install` into an empty directory, the
# installed CLI's two tools, then a program outside the tree (tests/package) built with find_package(semfuse) and, separately,
# with pkg-config; both run (fusion, meshing, loading the shipped model).
# Usage: tests/package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="${1:?usage: package_test.sh BUILD_DIR SOURCE_DIR}"
src="${2:?}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
test -f "$prefix/lib/cmake/semfuse/semfuseConfig.cmake"
test -f "$prefix/include/semfuse/fusion/multi_sensor_fuser.h"
# The installed launcher finds both tools in libexec/semfuse: a network verb (semfuse-cli) and
# a verb without one (semfuse-cli-torchfree, which must not link LibTorch).
"$prefix/bin/semfuse" reconstruct --help > "$work/help.txt" && grep -q -- "--model" "$work/help.txt"
"$prefix/bin/semfuse" fuse --help > "$work/help.txt" && grep -q -- "--voxel-size" "$work/help.txt"
if ldd "$prefix/libexec/semfuse/semfuse-cli-torchfree" | grep -q libtorch; then
  echo "package: semfuse-cli-torchfree links LibTorch"; exit 1
fi
# OpenCV's image codecs are a plugin beside the libraries, loaded on first use (the consumer
# below reads and writes a TIFF through it), not a dependency every program loads.
test -f "$prefix/lib/libsemfuse_opencv_codecs.so"
if ldd "$prefix/libexec/semfuse/semfuse-cli-torchfree" | grep -q libopencv_imgcodecs; then
  echo "package: semfuse-cli-torchfree links OpenCV's image codecs"; exit 1
fi
cmake -S "$src/tests/package" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/consumer" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
"$work/consumer/consumer" "$src/models/kinect.standard.pt"
# pkg-config, with the prefix's semfuse.pc.
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" c++ -std=c++17 "$src/tests/package/main.cpp" -o "$work/consumer_pc" \
    $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs semfuse) -Wl,-rpath,"$prefix/lib"
"$work/consumer_pc"
# The Python package from the same prefix.
PYTHONPATH="$prefix/lib/python3/dist-packages" /usr/bin/python3 -c "import semfuse, sys; print('python', semfuse.__version__)"
echo "package: ok"
