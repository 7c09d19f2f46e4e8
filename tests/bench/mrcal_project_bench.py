#!/usr/bin/python3
"""Times mrcal.project (python3-mrcal's C core) on one million points, for the same cameras
that vgm's core_bench projects: prints points per second per lens model.

usage: mrcal_project_bench.py SOURCE_DIR [--points N] [--repeats R]
"""
import argparse
import os
import time

import mrcal
import numpy as np


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("source_dir")
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    models = [
        ("CAHVOR", "tests/core/data/hazcam.cahvor"),
        ("CAHVORE_E0", "data/testbed/left.cahvore"),
        ("CAHVORE_E", "tests/core/data/vw_fisheye.cahvore"),
    ]
    rng = np.random.default_rng(42)
    for name, relative in models:
        m = mrcal.cameramodel(os.path.join(args.source_dir, relative))
        lensmodel, intrinsics = m.intrinsics()
        w, h = m.imagersize()
        fx, fy, cx, cy = intrinsics[:4]
        uv = np.column_stack((rng.uniform(0, w - 1, args.points), rng.uniform(0, h - 1, args.points)))
        v = np.column_stack(((uv[:, 0] - cx) / fx, (uv[:, 1] - cy) / fy, np.ones(args.points)))
        p = v * rng.uniform(0.3, 5.0, args.points)[:, None]
        best = float("inf")
        for _ in range(args.repeats):
            start = time.perf_counter()
            mrcal.project(p, lensmodel, intrinsics)
            best = min(best, time.perf_counter() - start)
        print(f"mrcal {name:<11} {args.points / best / 1e6:8.2f} M points/s  ({lensmodel})")


if __name__ == "__main__":
    main()
