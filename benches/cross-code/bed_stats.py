#!/usr/bin/env python3
"""Bed surface and solid fraction of the last snapshot of LAMMPS-style text dumps (LAMMPS, LIGGGHTS,
and `soilbin replay LOG --lammps-dump FILE`), columns found by name (x y z, radius or diameter).
The definitions are those of the peers' bed studies (docs/validation.md): surface height H = mean over
1 cm x 1 cm columns of the column's highest z + r; solid fraction = sphere volume with centre below
0.8 H over Lx Ly 0.8 H.
usage: bed_stats.py Lx Ly DUMP...   prints one JSON line per dump."""
import json, math, sys


def last_snapshot(path):
    lines = open(path).read().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP"))
    n, rows, cols = None, [], None
    for i in range(start, len(lines)):
        if lines[i].startswith("ITEM: NUMBER OF ATOMS"):
            n = int(lines[i + 1])
        if lines[i].startswith("ITEM: ATOMS"):
            cols = lines[i].split()[2:]
            rows = [list(map(float, l.split())) for l in lines[i + 1:i + 1 + n]]
            break
    if cols is None or len(rows) != n:
        sys.exit(f"{path}: no complete ITEM: ATOMS section in the last snapshot")
    c = {name: k for k, name in enumerate(cols)}
    rad = (lambda r: r[c["radius"]]) if "radius" in c else (lambda r: 0.5 * r[c["diameter"]])
    return [(r[c["x"]], r[c["y"]], r[c["z"]], rad(r)) for r in rows]


def stats(path, lx, ly, cell=0.01):
    p = last_snapshot(path)
    nx, ny = int(round(lx / cell)), int(round(ly / cell))
    top = [[0.0] * ny for _ in range(nx)]
    for x, y, z, r in p:
        i = min(max(int(x / cell), 0), nx - 1)
        j = min(max(int(y / cell), 0), ny - 1)
        top[i][j] = max(top[i][j], z + r)
    cols = [t for row in top for t in row]
    h = sum(cols) / len(cols)
    sd = math.sqrt(sum((t - h) ** 2 for t in cols) / len(cols))
    zc = 0.8 * h
    vol = sum(4.0 / 3.0 * math.pi * r ** 3 for x, y, z, r in p if z < zc)
    return {"dump": path, "particles": len(p), "surface_mm": round(1e3 * h, 2),
            "surface_sd_mm": round(1e3 * sd, 2), "solid_fraction": round(vol / (lx * ly * zc), 4)}


if __name__ == "__main__":
    lx, ly = float(sys.argv[1]), float(sys.argv[2])
    for d in sys.argv[3:]:
        print(json.dumps(stats(d, lx, ly)))
