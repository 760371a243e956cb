#!/usr/bin/env bash
# Quick start: installs the dependencies, builds, renders the bundled example and says what it
# wrote. Usage: scripts/demo.sh [OUTDIR] (default ./out). With TOFSIM=/path/to/tofsim it uses
# that build and skips installing and building.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
started=$SECONDS
step() { printf 'demo: [%4ds] %s\n' $((SECONDS - started)) "$*"; }

log=$(mktemp)
trap 'rm -f "$log"' EXIT
# A long step says it is still working every 30 s, so that a first run (minutes of apt-get
# and compiling) is never silent.
run_logged() {
  local what=$1
  shift
  "$@" >"$log" 2>&1 &
  local pid=$! waited=0
  while kill -0 "$pid" 2>/dev/null; do
    sleep 1
    waited=$((waited + 1))
    ((waited % 30 == 0)) && step "... still $what ($(tail -n 1 "$log" | cut -c1-70))"
  done
  if ! wait "$pid"; then
    cat "$log" >&2
    echo "demo: $what failed (output above)" >&2
    exit 1
  fi
}

tofsim=${TOFSIM:-}
if [[ -z $tofsim ]]; then
  step "installing the dependencies from Debian's archive (skipped when present) ..."
  run_logged "installing the dependencies" ./scripts/install-deps.sh
  step "building tofsim into ./build (several minutes the first time, seconds after) ..."
  run_logged "building" ./scripts/build.sh
  tofsim=./build/tofsim
else
  step "using $tofsim (TOFSIM is set: nothing installed or built)"
fi

scene=examples/default/scene.toml
step "rendering $scene into $out (npy files and preview PNGs) ..."
"$tofsim" render "$scene" -o "$out" --format npy,preview -q
step "done. Summary:"
/usr/bin/python3 - "$out" <<'EOF'
import json, os, sys
import numpy as np

out = sys.argv[1]
meta = json.load(open(os.path.join(out, "meta.json")))
frames = len(meta["frames"])
print(f"  {out}/: {frames} frame(s) of {meta['width']}x{meta['height']} pixels, "
      f"{meta['phases']} phase images at {meta['modulation_frequency_hz'] / 1e6:g} MHz; meta.json describes them")
first = f"{0:06d}.npy"
valid = np.load(os.path.join(out, "valid", first)) > 0
for name in ("distance", "gt_distance", "amplitude", "intensity"):
    values = np.load(os.path.join(out, name, first))
    unit = meta["channels"][name]["unit"]
    seen = values[valid] if name in ("distance", "amplitude") else values[values > 0]
    print(f"  {name:12s} frame 0: {seen.min():9.4g} .. {seen.max():9.4g} {unit}")
error = (np.load(os.path.join(out, "distance", first)) - np.load(os.path.join(out, "gt_distance", first)))[valid]
print(f"  valid pixels: {valid.mean() * 100:.1f} %; distance - gt_distance over them: "
      f"median {np.median(error) * 1000:.1f} mm, std {error.std() * 1000:.1f} mm")
print(f"  channels: {', '.join(sorted(meta['channels']))} (npy, one folder each)")
print(f"Look next: {out}/preview/distance/{0:06d}.png, the channels in numpy "
      f"(np.load('{out}/distance/{first}')), docs/output.md for every file, docs/scene-format.md to change the scene.")
EOF
