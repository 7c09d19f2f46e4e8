#!/usr/bin/python3
"""Reference values from mrcal (Debian's python3-mrcal) for vgm's cross-check test.

usage: mrcal_reference.py VGM_BINARY SOURCE_DIR OUT_JSON

For each model file: mrcal reads the original and the file `vgm camera convert` wrote (both
must give the same camera: vgm's writer is read by mrcal unchanged), then projects seeded random
rover-frame points. mrcal projects the unit-normalised camera-frame point, which for CAHVORE drops
the range dependence of E, so projections are compared only where E = 0.
"""
import json
import os
import subprocess
import sys
import tempfile

import mrcal
import numpy as np

MODELS = [
    "data/testbed/left.cahvore",
    "data/testbed/right.cahvore",
    "tests/core/data/hazcam.cahvor",
    "tests/core/data/navcam.cahv",
    "tests/core/data/vw_fisheye.cahvore",
]


def camera_points(model, rng, count):
    """Camera-frame points in view: unprojected random pixels at 0.3 to 20 m."""
    w, h = model.imagersize()
    lensmodel, intrinsics = model.intrinsics()
    uv = np.column_stack((rng.uniform(0, w - 1, count), rng.uniform(0, h - 1, count)))
    # Pinhole unprojection of the pixel, then the lens model's projection fixes the pixel: the
    # points need only be in view, not at any particular pixel.
    fx, fy, cx, cy = intrinsics[:4]
    v = np.column_stack(((uv[:, 0] - cx) / fx, (uv[:, 1] - cy) / fy, np.ones(count)))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * rng.uniform(0.3, 20.0, count)[:, None]


def main():
    vgm, source_dir, out_path = sys.argv[1:4]
    rng = np.random.default_rng(20261213)
    out = {"mrcal_version": getattr(mrcal, "__version__", "unknown"), "models": []}
    with tempfile.TemporaryDirectory() as tmp:
        for relative in MODELS:
            path = os.path.join(source_dir, relative)
            written = os.path.join(tmp, os.path.basename(relative))
            subprocess.run([vgm, "camera", "convert", path, written], check=True)
            original = mrcal.cameramodel(path)
            rewritten = mrcal.cameramodel(written)
            lensmodel, intrinsics = original.intrinsics()
            lensmodel2, intrinsics2 = rewritten.intrinsics()
            assert lensmodel == lensmodel2, (lensmodel, lensmodel2)
            Rt_ref_cam = original.extrinsics_Rt_toref()
            p_cam = camera_points(original, rng, 500)
            p_rover = mrcal.transform_point_Rt(Rt_ref_cam, p_cam)
            uv = mrcal.project(p_cam, lensmodel, intrinsics)
            Rt2 = rewritten.extrinsics_Rt_toref()
            uv_rewritten = mrcal.project(mrcal.transform_point_Rt(mrcal.invert_Rt(Rt2), p_rover),
                                         lensmodel2, intrinsics2)
            out["models"].append({
                "file": relative,
                "lensmodel": lensmodel,
                "intrinsics": intrinsics.tolist(),
                "rewritten_intrinsics": intrinsics2.tolist(),
                "R_RoverCam": Rt_ref_cam[:3, :].tolist(),
                "p_RoverCam": Rt_ref_cam[3, :].tolist(),
                "imagersize": [int(x) for x in original.imagersize()],
                "points_rover": p_rover.tolist(),
                "uv": uv.tolist(),
                "uv_rewritten": uv_rewritten.tolist(),
            })
        # HIPS writes camera models that mrcal must read unchanged (docs/interfaces.md §5).
        dataset = os.path.join(tmp, "dataset")
        model = os.path.join(tmp, "hips")
        subprocess.run([vgm, "simulate", os.path.join(source_dir, "data/testbed"), "--out",
                        dataset, "--seed", "3"], check=True, capture_output=True)
        subprocess.run([vgm, "fit", dataset, "--algorithm", "hips", "--out", model], check=True,
                       capture_output=True)
        for side in ("left", "right"):
            fitted = mrcal.cameramodel(os.path.join(model, side + ".cahvore"))
            lensmodel, _ = fitted.intrinsics()
            assert lensmodel.startswith("LENSMODEL_CAHVORE_linearity="), lensmodel
            out.setdefault("hips_models_read", []).append(lensmodel)
    with open(out_path, "w") as f:
        json.dump(out, f)
    print(f"mrcal_reference: {len(out['models'])} models -> {out_path}")


if __name__ == "__main__":
    main()
