#!/usr/bin/env bash
# Renders the first two frames of every example (its default channels, npy) and
# prints one SHA-256 per output file, meta.json without its run-dependent lines: a change that
# must keep every example's bytes compares this list before and after.
#   scripts/example-bytes.sh [TOFSIM] > sums.txt
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tofsim=${1:-$here/build/tofsim}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for scene in "$here"/examples/*/scene.toml; do
  name=$(basename "$(dirname "$scene")")
  # Two frames where the sequence has them, the taps beside the default channels.
  for frames in 0:2 0:1; do
    if "$tofsim" render -q --frames "$frames" -o "$work/$name" "$scene" >/dev/null 2>&1; then
      ok=1
      break
    fi
    ok=0
  done
  [ "$ok" = 1 ] || { echo "example-bytes: $name does not render" >&2; exit 1; }
done
cd "$work"
find . -type f ! -name meta.json ! -name '*.lock' | sort | xargs sha256sum
for m in $(find . -name meta.json | sort); do
  echo "$(grep -v -E '"(created|tofsim_version|elapsed|host|command|run_id|started|finished)' "$m" | sha256sum | cut -c1-64)  $m"
done
