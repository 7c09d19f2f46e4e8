#!/usr/bin/env python3
"""Writes vgm's generality testbeds under data/: nominal arms, stereo pairs and grids that differ
from the MER-like data/testbed in every way the science could have been tuned to (arm length,
joint count, offsets off the axes, image size, focal length, baseline, pointing, lens model).

  python3 tools/testbeds/make_testbeds.py data

Every file is derived from the few design numbers below; `vgm simulate data/NAME --errors none`
checks that each grid point is reachable by the nominal arm and seen by both cameras
(tests/tools run it for every testbed).
"""
import json
import math
import os
import sys

PI = math.pi


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def camera(c, pitch_deg, yaw_deg, width, height, focal_px, kind, linearity=1.0, r=(0, 0, 0),
           e=(0, 0, 0), comment=""):
    """A CAHVORE camera at c (rover frame: x forward, y right, z down) looking forward, turned
    yaw_deg to the right and pitch_deg down; image x to the right, y down."""
    p, w = math.radians(pitch_deg), math.radians(yaw_deg)
    a = [math.cos(p) * math.cos(w), math.cos(p) * math.sin(w), math.sin(p)]
    h_hat = [-math.sin(w), math.cos(w), 0.0]
    v_hat = [-math.sin(p) * math.cos(w), -math.sin(p) * math.sin(w), math.cos(p)]
    hc, vc = (width - 1) / 2.0, (height - 1) / 2.0
    h = [focal_px * h_hat[i] + hc * a[i] for i in range(3)]
    v = [focal_px * v_hat[i] + vc * a[i] for i in range(3)]
    fmt = lambda xs: "  ".join("%.10f" % x for x in xs)
    if kind == "cahvore":
        model = "CAHVORE3,%s = general" % repr(float(linearity))
    else:
        model = kind.upper()
    lines = ["# " + comment, "# rover frame: x forward, y right, z down; metres",
             "Dimensions = %d %d" % (width, height), "Model = " + model,
             "C = " + fmt(c), "A = " + fmt(a), "H = " + fmt(h), "V = " + fmt(v)]
    if kind in ("cahvor", "cahvore"):
        lines += ["O = " + fmt(a), "R = " + fmt(r)]
    if kind == "cahvore":
        lines += ["E = " + fmt(e)]
    return "\n".join(lines) + "\n"


def joint(name, a, alpha, d, lo=-3.0, hi=3.0, offset=0.0):
    return {"name": name, "a": a, "alpha": alpha, "d": d, "theta_offset": offset, "min": lo,
            "max": hi}


def arm(name, base_xyz, joints, tool, base_rpy=(0.0, 0.0, 0.0)):
    return {"name": name, "convention": "standard-dh", "units": {"length": "m", "angle": "rad"},
            "base": {"xyz": list(base_xyz), "rpy": list(base_rpy)}, "joints": joints,
            "tool": {"xyz": list(tool)}}


def grid(description, x, y, z):
    return {"description": description, "x": x, "y": y, "z": z}


def steps(lo, hi, n):
    return [round(lo + (hi - lo) * i / (n - 1), 4) for i in range(n)]


# The MER IDD's joint structure, shared by the 5-DOF designs.
def idd_like(a2, a3, d4, d5, lo_hi=3.0):
    return [joint("shoulder_azimuth", 0.06, PI / 2, 0.05, -1.6, 1.6),
            joint("shoulder_elevation", a2, 0.0, 0.0, -2.0, 2.0),
            joint("elbow", a3, 0.0, 0.0, -2.9, 2.9),
            joint("wrist", 0.0, -PI / 2, d4, -lo_hi, lo_hi),
            joint("turret", 0.0, PI / 2, d5, -lo_hi, lo_hi)]


TESTBEDS = {
    "long5": dict(
        readme="A longer 5-DOF arm of the IDD's structure (links 0.50 and 0.45 m) with a "
               "1024 x 1024 stereo pair, f = 1200 px, 20 cm baseline, 40 deg down, mounted "
               "higher and further back.",
        arm=arm("long-5dof", (0.50, -0.15, -0.22), idd_like(0.50, 0.45, -0.10, -0.08),
                (-0.02, 0.0, -0.13)),
        cameras=[dict(c=(0.35, y, -0.70), pitch_deg=40, yaw_deg=0, width=1024, height=1024,
                      focal_px=1200, kind="cahvore", linearity=0.5,
                      r=(0.0, -0.008, 0.002), e=(0, 0, 0)) for y in (-0.25, -0.05)],
        grid=grid("5 x 5 x 4 targets in front of the long arm (rover frame, m)",
                  steps(1.00, 1.24, 5), steps(-0.28, -0.04, 5), steps(-0.06, 0.12, 4))),
    "offset6": dict(
        readme="A 6-DOF arm with a 12 cm shoulder offset (d2), an elbow offset (a3) and a tool "
               "point 3 cm and 2 cm off the last axis; a 640 x 480 CAHVOR pair, f = 700 px, "
               "15 cm baseline, 35 deg down and toed in.",
        arm=arm("offset-6dof", (0.55, -0.10, -0.20), [
            joint("waist", 0.0, -PI / 2, 0.10),
            joint("shoulder", 0.42, 0.0, 0.12, -2.5, 2.5),
            joint("elbow", 0.05, -PI / 2, 0.0, -2.9, 2.9),
            joint("forearm_roll", 0.0, PI / 2, 0.38),
            joint("wrist_pitch", 0.0, -PI / 2, 0.0, -2.5, 2.5),
            joint("tool_roll", 0.0, 0.0, 0.08)], (0.03, 0.02, 0.10)),
        cameras=[dict(c=(0.40, y, -0.55), pitch_deg=35, yaw_deg=yaw, width=640, height=480,
                      focal_px=700, kind="cahvor", r=(0.0, -0.02, 0.004))
                 for y, yaw in ((-0.175, 2.0), (-0.025, -2.0))],
        grid=grid("5 x 5 x 4 targets in front of the offset arm (rover frame, m)",
                  steps(0.95, 1.15, 5), steps(-0.20, 0.00, 5), steps(-0.04, 0.11, 4))),
    "redundant7": dict(
        readme="A 7-DOF redundant arm (spherical shoulder and wrist, like an SRS arm) with a "
               "1280 x 960 CAHVORE pair, f = 1000 px, 25 cm baseline, 45 deg down.",
        arm=arm("redundant-7dof", (0.55, -0.12, -0.20), [
            joint("shoulder_yaw", 0.0, -PI / 2, 0.10),
            joint("shoulder_pitch", 0.0, PI / 2, 0.0, -2.2, 2.2),
            joint("upper_arm_roll", 0.0, -PI / 2, 0.40),
            joint("elbow", 0.0, PI / 2, 0.0, -2.6, 2.6),
            joint("forearm_roll", 0.0, -PI / 2, 0.36),
            joint("wrist_pitch", 0.0, PI / 2, 0.0, -2.2, 2.2),
            joint("wrist_roll", 0.0, 0.0, 0.09)], (0.0, 0.025, 0.11)),
        cameras=[dict(c=(0.40, y, -0.62), pitch_deg=45, yaw_deg=0, width=1280, height=960,
                      focal_px=1000, kind="cahvore", linearity=0.7,
                      r=(0.0, -0.01, 0.003), e=(0, 0, 0)) for y in (-0.245, 0.005)],
        grid=grid("5 x 5 x 4 targets in front of the redundant arm (rover frame, m)",
                  steps(0.90, 1.10, 5), steps(-0.22, -0.02, 5), steps(-0.02, 0.13, 4))),
    "wide": dict(
        readme="The MER-like arm with a wide-angle pair: CAHVORE linearity 0 (fisheye), a moving "
               "entrance pupil (E != 0), 640 x 480, f = 260 px, 12 cm baseline, 50 deg down.",
        arm=arm("mer-idd-like", (0.56258, -0.16008, -0.18607),
                idd_like(0.352648, 0.329735, -0.100183, -0.077359, 3.1), (-0.022588, 0.0, -0.128124)),
        cameras=[dict(c=(0.45, y, -0.45), pitch_deg=50, yaw_deg=0, width=640, height=480,
                      focal_px=260, kind="cahvore", linearity=0.0,
                      r=(0.0, -0.03, 0.005), e=(0.0, 0.004, -0.002)) for y in (-0.21, -0.09)],
        grid=grid("5 x 5 x 4 targets in front of the arm (rover frame, m)",
                  steps(0.75, 0.99, 5), steps(-0.22, 0.02, 5), steps(-0.05, 0.13, 4))),
}


def main(out_root):
    for name, t in TESTBEDS.items():
        d = os.path.join(out_root, name)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "arm.json"), "w") as f:
            json.dump(t["arm"], f, indent=2)
            f.write("\n")
        for side, cam in zip(("left", "right"), t["cameras"]):
            with open(os.path.join(d, side + ".cahvore"), "w") as f:
                f.write(camera(comment="nominal %s camera of the vgm '%s' testbed" % (side, name),
                               **cam))
        with open(os.path.join(d, "grid.json"), "w") as f:
            json.dump(t["grid"], f, indent=2)
            f.write("\n")
        with open(os.path.join(d, "README.md"), "w") as f:
            f.write("# The '%s' testbed (nominal models)\n\n%s\n\n" % (name, t["readme"]) +
                    "Written by `python3 tools/testbeds/make_testbeds.py data` (edit the design "
                    "there, not these files). Formats: docs/formats.md. A simulated truth draws "
                    "its errors at the sizes of data/testbed/README.md, scaled by `vgm simulate "
                    "--scale`.\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "data")
