#!/usr/bin/env bash
# The HTML report in a real browser (run by ctest as `report_browser`): a small generated room is
# reconstructed with the shipped model and scored, then headless Chromium opens its index.html
# from disk. Passes when the page loads without a console message (errors, uncaught exceptions),
# every picture on it was shown (the page's own check writes <body data-images="shown/total">),
# and it holds the metrics, the class legend and a link to every mesh. Without Chromium it is
# skipped (exit 77), except under CI=true, where that is a failure.
# Usage: tests/report_browser_test.sh SEMFUSE_BINARY
set -u
bin="${1:?usage: report_browser_test.sh SEMFUSE_BINARY}"
browser="$(command -v chromium || command -v chromium-browser || true)"
if [ -z "$browser" ]; then
  if [ "${CI:-}" = "true" ]; then echo "report_browser: CI=true but chromium is not installed"; exit 1; fi
  echo "report_browser: SKIPPED: chromium is not installed (scripts/setup.sh --test-tools installs it)"
  exit 77
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "report_browser: $1"; exit 1; }

"$bin" simulate --scenes 1 --seed 7 --sensors kinect --frames 12 --width 160 --height 120 --split 0,0,1 \
    --out "$work/sim" -q || fail "simulate failed"
"$bin" reconstruct --dataset "$work/sim/scene_0000" --out "$work/out" -q || fail "reconstruct failed"
[ -f "$work/out/index.html" ] || fail "reconstruct wrote no index.html"
"$bin" eval --pred "$work/out" --gt "$work/sim/scene_0000" > "$work/eval.txt" || fail "eval failed"

# --dump-dom prints the DOM after the load event (the page's picture check has run then).
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --user-data-dir="$work/profile" --enable-logging=stderr --log-level=0 \
    --dump-dom "file://$work/out/index.html" > "$work/dom.html" 2> "$work/browser.log" ||
  fail "chromium failed: $(grep -v dbus "$work/browser.log" | tail -3)"
if grep -q "CONSOLE" "$work/browser.log"; then
  grep "CONSOLE" "$work/browser.log"
  fail "the page wrote to the console"
fi
images="$(grep -o 'data-images="[0-9]*/[0-9]*"' "$work/dom.html" | head -n1 | tr -dc '0-9/')"
[ -n "$images" ] || fail "the page's picture check did not run"
shown="${images%/*}"; total="${images#*/}"
[ "$total" -ge 1 ] || fail "the page shows no picture"
[ "$shown" = "$total" ] || fail "only $shown of $total pictures were shown: $(grep -o 'missing picture: [^<]*' "$work/dom.html")"
sa="$(python3 -c "import json,sys; print('%.3f' % json.load(open(sys.argv[1]))['sa'])" "$work/out/metrics.json")"
grep -q "<td class=\"n\">$sa</td>" "$work/dom.html" || fail "the metrics table does not show SA $sa"
for cls in ceiling floor wall free; do
  grep -q "<td>$cls</td>" "$work/dom.html" || fail "the legend lacks class '$cls'"
done
for mesh in "$work"/out/mesh_*.ply; do
  grep -q "href=\"$(basename "$mesh")\"" "$work/dom.html" || fail "no link to $(basename "$mesh")"
done
echo "report_browser: index.html loads cleanly, $shown/$total pictures shown, SA $sa in the table"
