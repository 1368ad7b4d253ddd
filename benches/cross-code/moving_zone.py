#!/usr/bin/env python3
"""The soil a blade sets moving: from two frames of a LAMMPS text dump (`soilbin replay LOG
--lammps-dump FILE`), the spheres whose speed in the later frame exceeds a fraction of the blade's,
and the same spheres' displacement between the frames (docs/validation.md, the speed² coefficient).

    moving_zone.py DUMP FACE_X_M BLADE_SPEED_M_S [--y0 0.12 --y1 0.18] [--frame -1] [--fraction 0.1]

FACE_X_M is the blade's front face at the later frame; the blade spans y0..y1. Prints, for the
spheres moving faster than fraction × the blade's speed: their count and mass, how far ahead of the
face they reach in the blade's own strip (median, 90th and 99th percentile), how wide they spread
(the 5th to 95th percentile of y), their mean speed over the blade's, and their momentum divided by
the blade's speed (the mass that, moving with the blade, would carry it). Densities are the
particles' own (`--density`, 2600 kg/m³ by default, the soil's), radii from the dump.
"""
import argparse
import math


def frames(path):
    """Yields (time, {id: (r, x, y, z, speed)}) for each snapshot."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIME"):
                continue
            t = float(f.readline())
            f.readline()
            f.readline()
            f.readline()
            n = int(f.readline())
            for _ in range(4):
                f.readline()
            cols = f.readline().split()[2:]
            ix = {c: i for i, c in enumerate(cols)}
            atoms = {}
            for _ in range(n):
                v = f.readline().split()
                atoms[int(v[ix["id"]])] = tuple(
                    float(v[ix[c]]) for c in ("radius", "x", "y", "z", "speed")
                )
            yield t, atoms


def pct(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    return v[min(len(v) - 1, int(q * len(v)))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dump")
    ap.add_argument("face_x", type=float)
    ap.add_argument("speed", type=float)
    ap.add_argument("--y0", type=float, default=0.12)
    ap.add_argument("--y1", type=float, default=0.18)
    ap.add_argument("--frame", type=int, default=-1)
    ap.add_argument("--fraction", type=float, default=0.1)
    ap.add_argument("--density", type=float, default=2600.0)
    a = ap.parse_args()
    all_frames = list(frames(a.dump))
    (t0, first), (t1, last) = all_frames[0], all_frames[a.frame]
    moving = [(i, p) for i, p in last.items() if p[4] > a.fraction * a.speed]
    mass = lambda p: a.density * 4.0 / 3.0 * math.pi * p[0] ** 3
    strip = [p for _, p in moving if a.y0 <= p[2] <= a.y1 and p[1] > a.face_x]
    ahead = [p[1] - a.face_x for p in strip]
    m_total = sum(mass(p) for _, p in moving)
    momentum = sum(mass(p) * p[4] for _, p in moving)
    print(f"frames t = {t0:.4f} and {t1:.4f} s; blade face at x = {a.face_x:.4f} m, {a.speed} m/s")
    print(f"moving faster than {a.fraction:.2f} v: {len(moving)} spheres, {m_total:.4f} kg")
    print(
        "reach ahead of the face in the blade's strip (mm): median %.1f, 90th %.1f, 99th %.1f"
        % (1e3 * pct(ahead, 0.5), 1e3 * pct(ahead, 0.9), 1e3 * pct(ahead, 0.99))
    )
    ys = [p[2] for _, p in moving]
    print("lateral spread, 5th to 95th percentile of y (mm): %.1f to %.1f"
          % (1e3 * pct(ys, 0.05), 1e3 * pct(ys, 0.95)))
    if m_total > 0:
        print(f"mean speed over the blade's: {momentum / m_total / a.speed:.3f}")
    print(f"momentum / blade speed (kg): {momentum / a.speed:.4f}")
    moved = [
        math.dist(first[i][1:4], p[1:4]) for i, p in moving if i in first
    ]
    print("displacement since the first frame (mm): median %.1f, 90th %.1f"
          % (1e3 * pct(moved, 0.5), 1e3 * pct(moved, 0.9)))


if __name__ == "__main__":
    main()
