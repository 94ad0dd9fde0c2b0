#!/usr/bin/env bash
# Training curves (loss, validation SA/FA, learning rate) of one or more models into a PNG.
# Usage: scripts/plot_training.sh OUT.png MODEL.log.csv [MORE.log.csv ...]
# Installs Debian's python3-matplotlib when it is missing (root or sudo).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends python3-matplotlib >/dev/null
fi
exec /usr/bin/python3 "$here/plot_training.py" "$@"
