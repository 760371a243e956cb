#!/usr/bin/env bash
# What each output format and option takes on disk, and what the whole command costs with it:
# the bundled example at 320x240, 60 frames, every default channel, noise on.
#   bench/output_size.sh build/tofsim [FRAMES]
# Prints a Markdown table: files' megabytes (meta.json left out) and the command's seconds.
set -euo pipefail
tofsim=${1:-build/tofsim}
frames=${2:-60}
scene="$(dirname "$0")/../examples/default/scene.toml"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| --format (and --format-option) | MB | MB/frame | seconds |"
echo "|---|---|---|---|"
run() {
  local label=$1
  shift
  rm -rf "$work/out"
  local start end
  start=$(date +%s.%N)
  "$tofsim" render "$scene" -o "$work/out" -q --set "sensor.resolution=[320, 240]" --set "sequence.frames=$frames" "$@"
  end=$(date +%s.%N)
  local bytes
  bytes=$(find "$work/out" -type f ! -name meta.json -printf '%s\n' | awk '{s += $1} END {print s}')
  awk -v l="$label" -v b="$bytes" -v f="$frames" -v s="$start" -v e="$end" \
    'BEGIN {printf "| %s | %.1f | %.2f | %.1f |\n", l, b / 1e6, b / 1e6 / f, e - s}'
}
run "npy" --format npy
run "npy,exr,ply" --format npy,exr,ply
run "npz" --format npz
run "npz, compression_level=6" --format npz --format-option npz.compression_level=6
run "npz, compression_level=9" --format npz --format-option npz.compression_level=9
run "exr" --format exr
run "exr, zip_level=6" --format exr --format-option exr.zip_level=6
run "exr, piz" --format exr --format-option exr.compression=piz
run "exr, pixel_type=half" --format exr --format-option exr.pixel_type=half
run "exr, pixel_type=half, piz" --format exr --format-option exr.pixel_type=half --format-option exr.compression=piz
run "exr, none" --format exr --format-option exr.compression=none
run "ply" --format ply
