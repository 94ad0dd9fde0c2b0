#!/usr/bin/env bash
# An experiment's quick profile end to end (run by ctest as experiment_<name>_quick): it must
# finish and its table must hold every row it promises, each scored on all test rooms.
# Usage: tests/experiment_quick_test.sh SEMFUSE_BINARY EXPERIMENT_SCRIPT ROW...
set -u
bin="${1:?usage: experiment_quick_test.sh SEMFUSE_BINARY EXPERIMENT_SCRIPT ROW...}"
script="${2:?}"
shift 2
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
SEMFUSE_BIN="$bin" "$script" quick "$work" > "$work/out.txt" 2> "$work/err.txt" || {
  rc=$?
  tail -20 "$work/err.txt"
  [ "$rc" = 77 ] && { echo "experiment_quick: $(basename "$script") skipped"; exit 77; }
  echo "experiment_quick: $(basename "$script") quick failed"
  exit 1
}
cat "$work/table.md"
# Rows are scored on the generated test rooms, or on ROOMS scenes of the experiment's own.
rooms=${ROOMS:-$(ls -d "$work"/test/scene_* | wc -l)}
status=0
for row in "$@"; do
  line="$(grep -F "| $row | " "$work/table.md" | head -n1)"
  if [ -z "$line" ]; then echo "experiment_quick: no row '$row'"; status=1; continue; fi
  n="$(echo "$line" | awk -F'|' '{gsub(/ /, "", $3); print $3}')"
  [ "$n" = "$rooms" ] || { echo "experiment_quick: row '$row' scored on $n of $rooms rooms"; status=1; }
  echo "$line" | grep -q "nan" && { echo "experiment_quick: row '$row' has NaN scores"; status=1; }
done
exit $status
