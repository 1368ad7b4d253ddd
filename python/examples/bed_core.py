#!/usr/bin/env python3
# Usage: python python/examples/bed_core.py LOG [XMAX,YMAX,ZMAX]   (the core box starts 10 mm from the walls and floor)
"""Core bulk density, solid fraction and surface of the last frame of a soilbin log (the campaign
responses' definitions: spheres counted whole by centre; surface = mean over cells of two mean
diameters of the highest sphere top)."""
import sys, math
import numpy as np
import soilbin
log = soilbin.Log(sys.argv[1])
f = log.frame(-1)
x = np.asarray(f.positions, dtype=float); r = np.asarray(f.radii, dtype=float)
lo = np.array([0.01, 0.01, 0.01]); hi = np.array([float(v) for v in (sys.argv[2].split(",") if len(sys.argv) > 2 else ["0.49", "0.09", "0.08"])])
inside = np.all((x >= lo) & (x < hi), axis=1)
vol = np.prod(hi - lo)
solid = (4/3*math.pi*r[inside]**3).sum()
phi = solid / vol
cell = 4*r.mean()
keys = {}
for (px, py, pz), pr in zip(x, r):
    k = (math.floor(px/cell), math.floor(py/cell))
    keys[k] = max(keys.get(k, -1e9), pz+pr)
print(f"{sys.argv[1]}: t = {f.time_s:.4f} s, core solid fraction {phi:.4f} ({phi*2600:.1f} kg/m3), surface {1000*np.mean(list(keys.values())):.2f} mm, {len(r)} spheres")
