#!/usr/bin/env python3
"""Generates samples/fuselage-joint/fuselage-joint.tracker.csv: a synthetic laser-tracker
grid of the positioning error of a drilling robot, shaped like the paper's measurement
(X error mostly negative, about -0.06 mm mean and 0.035 mm standard deviation, smallest
near the X drive at low Y and growing with Y; Y and Z errors about ten times smaller).

Grid: 15 x 12 points at 20 mm, X 500..780, Y 300..520, Z fixed at -100 (machine
coordinates, mm). Tracker noise: 0.004 mm per component. Deterministic (fixed seed).

Usage: python3 tools/gen_fuselage_tracker.py [OUTPUT]
"""

import math
import random
import sys

SEED = 20240613
NOISE = 0.004
X0, Y0, Z = 500.0, 300.0, -100.0
NX, NY, STEP = 15, 12, 20.0


def true_error(x, y):
    """The machine's positioning error (mm) at commanded (x, y)."""
    u = (x - X0) / ((NX - 1) * STEP)  # 0..1 along X
    v = (y - Y0) / ((NY - 1) * STEP)  # 0..1 along Y, away from the drive
    ex = (
        -0.012
        - 0.068 * v
        - 0.032 * v * v
        + 0.012 * (u - 0.5)
        - 0.015 * u * v
        + 0.006 * (u - 0.5) ** 2
        # small ripple of the ball screw along X, not a polynomial
        + 0.002 * math.sin(2.0 * math.pi * u * 1.5)
    )
    ey = 0.003 + 0.006 * u - 0.004 * v * v
    ez = -0.002 + 0.003 * u * v
    return ex, ey, ez


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "samples/fuselage-joint/fuselage-joint.tracker.csv"
    rng = random.Random(SEED)
    rows = []
    for j in range(NY):
        for i in range(NX):
            x, y = X0 + STEP * i, Y0 + STEP * j
            ex, ey, ez = true_error(x, y)
            mx = x + ex + rng.gauss(0.0, NOISE)
            my = y + ey + rng.gauss(0.0, NOISE)
            mz = Z + ez + rng.gauss(0.0, NOISE)
            rows.append((x, y, Z, mx, my, mz))
    errs = [r[3] - r[0] for r in rows]
    mean = sum(errs) / len(errs)
    std = math.sqrt(sum((e - mean) ** 2 for e in errs) / (len(errs) - 1))
    with open(out, "w", newline="\n") as f:
        f.write("x,y,z,mx,my,mz\n")
        for r in rows:
            f.write("%.3f,%.3f,%.3f,%.4f,%.4f,%.4f\n" % r)
    neg = sum(1 for e in errs if e < 0)
    print("%d points, X error mean %.4f std %.4f min %.4f max %.4f, %d negative"
          % (len(rows), mean, std, min(errs), max(errs), neg), file=sys.stderr)


if __name__ == "__main__":
    main()
