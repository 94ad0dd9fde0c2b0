#!/usr/bin/env bash
# The module layering of docs/architecture.md, checked on the sources (run by ctest as
# `layering`): LibTorch headers appear only in src/nn, tests/nn and bench/nn_bench.cpp; src/nn
# includes no semfuse module but core; core includes no other module; pipeline includes no nn
# (so that the verbs without a network do not load LibTorch); only learned, apps/semfuse and the
# tests include pipeline; OpenCV's image codecs only in src/io/plugin. Prints every violation and fails if there is one.
set -u
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
cd "$root" || exit 2
status=0
fail() { echo "layering: $1"; status=1; }

torch_re='#include *[<"](torch|ATen|c10)/'
while IFS= read -r f; do
  case "$f" in
    src/nn/*|tests/nn/*|bench/nn_bench.cpp) ;;
    *) fail "$f includes a LibTorch header (allowed in src/nn, tests/nn and bench/nn_bench.cpp only)" ;;
  esac
done < <(grep -rlE "$torch_re" src apps tests bench --include='*.h' --include='*.cpp' 2>/dev/null)

# OpenCV's image codecs load on first use from src/io/plugin (src/io/internal/opencv_codecs.h):
# linked anywhere else, every program would load them, and their ~140 libraries, at start-up.
while IFS= read -r f; do
  case "$f" in
    src/io/plugin/*) ;;
    *) fail "$f includes opencv2/imgcodecs.hpp (allowed in src/io/plugin only, which io loads on first use)" ;;
  esac
done < <(grep -rlE '#include *<opencv2/imgcodecs' src apps --include='*.h' --include='*.cpp' 2>/dev/null)

# Which modules a module may include (besides its own).
allowed() {
  case "$1" in
    core) echo "" ;;
    io|fusion|mesh|sim|eval|viz|nn) echo "core" ;;
    pipeline) echo "core io fusion mesh sim eval viz" ;;
    learned) echo "core io fusion mesh sim eval viz nn pipeline" ;;
  esac
}
for dir in src/*/; do
  module=$(basename "$dir")
  ok=" $(allowed "$module") $module "
  while IFS=: read -r file line; do
    included=$(echo "$line" | sed -E 's/.*#include *"([a-z_]+)\/.*/\1/')
    case "$ok" in
      *" $included "*) ;;
      *) fail "$file includes \"$included/…\", which $module must not depend on" ;;
    esac
  done < <(grep -rnE '#include *"[a-z_]+/' "$dir" | sed -E 's/^([^:]+):[0-9]+:/\1:/')
done
[ $status -eq 0 ] && echo "layering: ok"
exit $status
