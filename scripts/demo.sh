#!/usr/bin/env bash
# Quick start: installs the dependencies, builds, and renders the bundled example into ./out.
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! { ./scripts/install-deps.sh && ./scripts/build.sh; } >"$log" 2>&1; then
  cat "$log" >&2
  echo "demo: installing or building failed (output above)" >&2
  exit 1
fi
./build/tofsim render examples/default/scene.toml -o out
