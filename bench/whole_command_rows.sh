#!/usr/bin/env bash
# Frames per second of the whole `tofsim render` command (load, BVH build, every frame,
# default channels written as npy) for the rows of the CamSim comparison: 176x144 and
# 640x480; 22k, 100k and 1M triangles; 1x1 samples, 3x3, and 3x3 with 4 temporal samples.
# A bumpy height field 2 m in front fills the 60-degree view; nothing moves.
#   bench/whole_command_rows.sh [build/tofsim] [frames]
set -euo pipefail
tofsim=$(realpath "${1:-build/tofsim}")
frames=${2:-10}
work=$(mktemp -d /tmp/tofsim_rows.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
/usr/bin/python3 - <<'PY'
import numpy as np
for name, quads in (("22k", 105), ("100k", 224), ("1M", 708)):
    n = quads + 1
    x, y = np.meshgrid(np.linspace(-2, 2, n), np.linspace(-2, 2, n))
    z = 0.02 * np.sin(40 * x) * np.cos(37 * y)
    v = np.stack([x.ravel(), y.ravel(), z.ravel()], 1).astype("<f4")
    j, i = np.meshgrid(np.arange(quads), np.arange(quads), indexing="ij")
    a = (j * n + i).ravel(); b = a + 1; c = a + n + 1; d = a + n
    f = np.zeros(2 * len(a), dtype=[("n", "u1"), ("i", "<i4", 3)])
    f["n"] = 3
    f["i"][0::2] = np.stack([a, b, c], 1)
    f["i"][1::2] = np.stack([a, c, d], 1)
    with open(f"field_{name}.ply", "wb") as out:
        out.write((f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\nproperty float x\n"
                   f"property float y\nproperty float z\nelement face {len(f)}\n"
                   "property list uchar int vertex_indices\nend_header\n").encode())
        out.write(v.tobytes())
        out.write(f.tobytes())
PY
echo "| resolution | triangles | samples | frames/s (whole command, $frames frames) |"
echo "|---|---|---|---|"
for resolution in "176, 144" "640, 480"; do
  for mesh in 22k 100k 1M; do
    for sampling in "spatial = 1" "spatial = 3" "spatial = 3
temporal = 4"; do
      cat > scene.toml <<TOML
format = 1
[sensor]
resolution = [$resolution]
fov_deg = 60.0
[sampling]
$sampling
[sequence]
frames = $frames
[[object]]
name = "field"
file = "field_$mesh.ply"
position = [0.0, 0.0, -2.0]
TOML
      rm -rf out
      start=$(date +%s.%N)
      "$tofsim" render scene.toml -o out -q
      end=$(date +%s.%N)
      label=$(echo "$sampling" | tr '\n' ' ' | sed 's/spatial = \([0-9]\)/\1x\1/; s/temporal = \([0-9]\)/+ \1 temporal/')
      printf '| %s | %s | %s | %.1f |\n' "${resolution/, /x}" "$mesh" "$label" "$(echo "$frames / ($end - $start)" | bc -l)"
    done
  done
done
