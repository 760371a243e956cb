#!/usr/bin/env python3
"""Multipath estimators' error against their cost, on bench/scenes/multipath_room.toml.

Usage: /usr/bin/python3 bench/multipath_error.py TOFSIM OUTDIR [--bounces 1] [--reference 1024]
       [--paths 8,16,32,64] [--resolution 320x240] [--frames 4] [--plot docs/images/NAME.png]

For each estimator and path count: the Monte Carlo noise per pixel (median |A - B| / sqrt 2 of
two seeds), the bias (means over 8 x 8 blocks that lie on one object, against a path_traced
reference with many paths: median and 95th percentile of |block mean - reference block mean|),
and the time per frame (the best of the two seeds' renders: the whole command over --frames
frames, so that starting the program and loading the scene count once per sequence, as in a
dataset; the reference renders one frame). The errors are frame 0's. Prints a table
and, with --plot, draws noise and bias against time for both estimators.
"""
import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "scenes", "multipath_room.toml")


def render(tofsim, out, estimator, paths, seed, bounces, resolution, frames=1, scene=SCENE, extra=()):
    """Frame 0's distance, validity and object ids, and the seconds per frame. `paths` None: the
    estimator's default. Each frame its own light paths (sampling.pool_still_paths = false), so
    that a frame's error and cost are those of one frame."""
    folder = os.path.join(out, f"{estimator}_{bounces}_{paths or 'default'}_{seed}")
    if not os.path.isfile(os.path.join(folder, "distance", "000000.npy")):
        started = time.perf_counter()
        paths_key = ["--set", f"sampling.indirect_samples={paths}"] if paths else []
        subprocess.run([tofsim, "render", scene, "-o", folder, "-q", "--seed", str(seed),
                        "--channels", "distance,gt_distance,valid,object_id",
                        "--set", f"sampling.bounces={bounces}", *paths_key,
                        "--set", f"sampling.indirect_estimator=\"{estimator}\"",
                        "--set", "sampling.pool_still_paths=false",
                        "--set", f"sensor.resolution=[{resolution[0]},{resolution[1]}]",
                        "--set", f"sequence.frames={frames}", *extra], check=True)
        with open(os.path.join(folder, "seconds"), "w") as f:
            f.write(str((time.perf_counter() - started) / frames))
    with open(os.path.join(folder, "seconds")) as f:
        seconds = float(f.read())
    load = lambda name: np.load(os.path.join(folder, name, "000000.npy"))  # noqa: E731
    return load("distance"), load("valid") > 0, load("object_id"), seconds


def block_means(distance, usable, objects, block=8):
    """Mean distance of each block x block tile that lies wholly on one object and is valid."""
    h, w = distance.shape
    out = {}
    for y in range(0, h - block + 1, block):
        for x in range(0, w - block + 1, block):
            ids = objects[y:y + block, x:x + block]
            ok = usable[y:y + block, x:x + block]
            if ok.all() and (ids == ids[0, 0]).all():
                out[(y, x)] = float(distance[y:y + block, x:x + block].mean())
    return out


def errors_mm(a, valid_a, ids, b, valid_b, ref_valid, ref_blocks, block=8):
    """Noise (median |a - b| / sqrt 2 of two seeds' frames) and the bias of a's block x block
    means against the reference's (median, 95th percentile; NaN without a block), in mm."""
    both = valid_a & valid_b & ref_valid
    noise_mm = np.median(np.abs(a - b)[both]) / np.sqrt(2) * 1e3
    blocks = block_means(a, both, ids, block)
    errors = np.array([abs(blocks[k] - ref_blocks[k]) for k in blocks if k in ref_blocks]) * 1e3
    if errors.size == 0:
        return noise_mm, float("nan"), float("nan")
    return noise_mm, float(np.median(errors)), float(np.percentile(errors, 95))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("tofsim")
    parser.add_argument("out")
    parser.add_argument("--bounces", type=int, default=1)
    parser.add_argument("--reference", type=int, default=1024)
    parser.add_argument("--paths", default="8,16,32,64")
    parser.add_argument("--estimators", default="path_traced,filtered")
    parser.add_argument("--resolution", default="320x240")
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--plot", default="")
    args = parser.parse_args()
    resolution = tuple(int(v) for v in args.resolution.split("x"))
    reference, ref_valid, ref_ids, ref_seconds = render(args.tofsim, args.out, "path_traced", args.reference, 0,
                                                        args.bounces, resolution)
    ref_blocks = block_means(reference, ref_valid, ref_ids)
    rows = []
    for estimator in args.estimators.split(","):
        for paths in [int(p) for p in args.paths.split(",")]:
            a, va, ids, ta = render(args.tofsim, args.out, estimator, paths, 1, args.bounces, resolution, args.frames)
            b, vb, _, tb = render(args.tofsim, args.out, estimator, paths, 2, args.bounces, resolution, args.frames)
            noise_mm, bias_mm, bias95_mm = errors_mm(a, va, ids, b, vb, ref_valid, ref_blocks)
            rows.append((estimator, paths, min(ta, tb), noise_mm, bias_mm, bias95_mm))
    print(f"room, {args.bounces} bounce(s), {resolution[0]}x{resolution[1]}; reference: path_traced, "
          f"{args.reference} paths, {ref_seconds:.2f} s")
    print("| estimator | paths | s / frame | cost / reference | noise (mm) | bias median (mm) | bias p95 (mm) |")
    print("|---|---|---|---|---|---|---|")
    for estimator, paths, seconds, noise, bias, bias95 in rows:
        print(f"| {estimator} | {paths} | {seconds:.2f} | 1/{ref_seconds / seconds:.0f} | {noise:.1f} | {bias:.2f} | "
              f"{bias95:.2f} |")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
        for estimator in args.estimators.split(","):
            picked = [r for r in rows if r[0] == estimator]
            axes[0].loglog([r[2] for r in picked], [r[3] for r in picked], "o-", label=estimator)
            axes[1].loglog([r[2] for r in picked], [max(r[4], 1e-3) for r in picked], "o-", label=estimator + " median")
            axes[1].loglog([r[2] for r in picked], [max(r[5], 1e-3) for r in picked], "s--", label=estimator + " p95")
        axes[0].set(xlabel="seconds per frame", ylabel="Monte Carlo noise (mm)", title=f"{args.bounces} bounce(s)")
        axes[1].set(xlabel="seconds per frame", ylabel="bias of 8x8 block means (mm)")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
