#!/usr/bin/env python3
"""The default multipath estimator on the scene suite (bench/scenes/multipath/ and the room of
bench/scenes/multipath_room.toml): noise, block bias and cost against a path-traced reference,
per scene, for one bounce at 320 x 240 and two bounces at 160 x 120 (docs/physics.md,
"Multipath at dataset scale"), measured as bench/multipath_error.py measures the room.

Usage: /usr/bin/python3 bench/multipath_suite.py TOFSIM OUTDIR [--scenes a,b] [--bounces 1,2]
       [--scale 1] [--reference 1024,4096] [--frames 3] [--plot docs/images/NAME.png] [--check]

--crop 0.3 renders the middle 0.3 of each side with the full size's focal length (each pixel
sees what it sees at full size: the filter's windows cover the same surface), the README's
test command's small version. --check exits 1 when a scene misses a target (noise <= 2 / 3 mm,
bias median <= 2 / 3 mm, p95 <= 8 / 12 mm, cost <= 1/20 / 1/50 of the reference; cost is
checked only at full size, where the per-frame time is the figure's), except the
SCENE:BOUNCES pairs --known-misses names (the suite's open cases, docs/physics.md).
"""
import argparse
import glob
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from multipath_error import block_means, errors_mm, render  # noqa: E402

# bounces -> (resolution, reference paths, noise, bias median, bias p95 in mm, cost ratio)
TARGETS = {1: ((320, 240), 1024, 2.0, 2.0, 8.0, 20), 2: ((160, 120), 4096, 3.0, 3.0, 12.0, 50)}
DEFAULT_PATHS = {1: 24, 2: 48}  # the filtered estimator's defaults (scene_keys.cpp, indirect_samples_used)


def suite_scenes():
    scenes = sorted(glob.glob(os.path.join(HERE, "scenes", "multipath", "*.toml")))
    return scenes + [os.path.join(HERE, "scenes", "multipath_room.toml")]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("tofsim")
    parser.add_argument("out")
    parser.add_argument("--scenes", default="")
    parser.add_argument("--bounces", default="1,2")
    parser.add_argument("--crop", type=float, default=1.0)
    parser.add_argument("--known-misses", default="")
    parser.add_argument("--sweep", default="1",
                        help="multiples of the default paths to render (1: the default), e.g. 0.5,1,2")
    parser.add_argument("--reference", default="")
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--plot", default="")
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    scenes = suite_scenes()
    if args.scenes:
        wanted = args.scenes.split(",")
        scenes = [s for s in scenes if os.path.splitext(os.path.basename(s))[0] in wanted]
    rows, missed = [], []
    for bounces in [int(b) for b in args.bounces.split(",")]:
        resolution, reference_paths, noise_max, bias_max, bias95_max, cost_min = TARGETS[bounces]
        if args.reference:
            reference_paths = int(args.reference.split(",")[bounces - 1])
        extra = ()
        if args.crop < 1.0:
            # The full size's pinhole (the scenes' 70 degrees across), a middle part of its image.
            focal = resolution[0] / 2 / math.tan(math.radians(70.0) / 2)
            extra = ("--unset", "sensor.fov_deg", "--set", f"sensor.fx={focal}", "--set", f"sensor.fy={focal}")
            resolution = tuple(int(round(v * args.crop / 8)) * 8 for v in resolution)
        for scene in scenes:
            name = os.path.splitext(os.path.basename(scene))[0]
            out = os.path.join(args.out, name)
            ref, ref_valid, ref_ids, ref_s = render(args.tofsim, out, "path_traced", reference_paths, 0, bounces,
                                                    resolution, scene=scene, extra=extra)
            ref_blocks = block_means(ref, ref_valid, ref_ids)
            for multiple in [float(m) for m in args.sweep.split(",")]:
                paths = None if multiple == 1 else max(1, int(round(multiple * DEFAULT_PATHS[bounces])))
                a, va, ids, ta = render(args.tofsim, out, "filtered", paths, 1, bounces, resolution, args.frames,
                                        scene, extra)
                b, vb, _, tb = render(args.tofsim, out, "filtered", paths, 2, bounces, resolution, args.frames,
                                      scene, extra)
                noise, bias, bias95 = errors_mm(a, va, ids, b, vb, ref_valid, ref_blocks)
                seconds = min(ta, tb)
                cost = ref_s / seconds
                rows.append((name, bounces, resolution, paths or DEFAULT_PATHS[bounces], seconds, cost, noise, bias,
                             bias95))
                if paths is not None:
                    continue
                misses = [what for what, bad in [("noise", noise > noise_max), ("bias median", not bias <= bias_max),
                                                 ("bias p95", not bias95 <= bias95_max),
                                                 ("cost", args.crop == 1.0 and cost < cost_min)] if bad]
                if misses and f"{name}:{bounces}" not in args.known_misses.split(","):
                    missed.append(f"{name}, {bounces} bounce(s): {', '.join(misses)}")
                elif misses:
                    print(f"known miss: {name}, {bounces} bounce(s): {', '.join(misses)}")
    print("| scene | bounces | resolution | paths | s / frame | cost / reference | noise (mm) | bias median (mm) | "
          "bias p95 (mm) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, bounces, res, paths, seconds, cost, noise, bias, bias95 in rows:
        print(f"| {name} | {bounces} | {res[0]}x{res[1]} | {paths} | {seconds:.2f} | 1/{cost:.0f} | {noise:.2f} | "
              f"{bias:.2f} | {bias95:.2f} |")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for k, bounces in enumerate(sorted({r[1] for r in rows})):
            ax = axes[k] if len(axes) > k else axes[-1]
            for i, name in enumerate(dict.fromkeys(r[0] for r in rows)):
                picked = sorted((r for r in rows if r[1] == bounces and r[0] == name), key=lambda r: r[5])
                colour = f"C{i}"
                ax.plot([1 / r[5] for r in picked], [r[8] for r in picked], "o-", color=colour, label=name + " p95")
                ax.plot([1 / r[5] for r in picked], [r[7] for r in picked], "s--", color=colour, ms=3)
            _, _, noise_max, bias_max, bias95_max, cost_min = TARGETS[bounces]
            ax.axhline(bias_max, color="k", lw=0.8, ls="--")
            ax.axhline(bias95_max, color="k", lw=0.8, ls=":")
            ax.axvline(1 / cost_min, color="r", lw=0.8, ls="--")
            ax.set(xscale="log", yscale="log", xlabel="cost: time per frame / the reference's",
                   ylabel="block bias (mm): p95 (solid), median (dashed)", title=f"{bounces} bounce(s)")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
    if missed:
        print("missed targets:\n  " + "\n  ".join(missed))
    return 1 if args.check and missed else 0


if __name__ == "__main__":
    sys.exit(main())
