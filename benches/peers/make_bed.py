#!/usr/bin/env python3
"""The reference soil bed's starting state, as a LAMMPS data file (atom_style sphere; LIGGGHTS's
atom_style granular reads it too; soilbin's bench reads it with --data): one line per sphere,
`id type diameter density x y z`, all at rest.

The bed's definition (docs/performance.md, "The reference bed"):
- a simple-cubic lattice of pitch 5.8 mm, centred in the bin's footprint Lx x Ly, its first layer
  half a pitch above the floor, nz layers (31 by default);
- each sphere's radius uniform in [2.25, 2.75] mm, then its x, y, z each jittered uniformly by at
  most 0.15 mm, drawn in that order, sphere after sphere (x fastest, then y, then the layer), from
  Python's Mersenne Twister seeded with --seed (12345): the same seed gives the same bytes;
- density 2650 kg/m^3; the box is 0.20 m tall (the walls are planes; the height only has to hold
  the lattice).
0.5 x 0.1 m gives 86 x 17 x 31 = 45,322 spheres; 0.12 x 0.05 m gives 20 x 8 x 31 = 4,960.

usage: make_bed.py OUT LX LY [NZ] [--seed S]
"""
import argparse
import random

PITCH = 5.8e-3  # m
JITTER = 0.15e-3  # m, each coordinate
RADIUS = (2.25e-3, 2.75e-3)  # m
DENSITY = 2650.0  # kg/m^3
BOX_HEIGHT = 0.20  # m


def lattice(lx, ly, nz, seed):
    """(nx, ny, rows): rows of (diameter, x, y, z) in metres."""
    draw = random.Random(seed).uniform
    nx = int((lx - PITCH) / PITCH) + 1
    ny = int((ly - PITCH) / PITCH) + 1
    x0 = 0.5 * (lx - (nx - 1) * PITCH)
    y0 = 0.5 * (ly - (ny - 1) * PITCH)
    rows = []
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                d = 2.0 * draw(*RADIUS)
                x = x0 + i * PITCH + draw(-JITTER, JITTER)
                y = y0 + j * PITCH + draw(-JITTER, JITTER)
                z = 0.5 * PITCH + k * PITCH + draw(-JITTER, JITTER)
                rows.append((d, x, y, z))
    return nx, ny, rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="data file to write")
    p.add_argument("lx", type=float, help="bin length along x (m)")
    p.add_argument("ly", type=float, help="bin width along y (m)")
    p.add_argument("nz", type=int, nargs="?", default=31, help="lattice layers (31)")
    p.add_argument("--seed", type=int, default=12345, help="jitter and radius seed (12345)")
    a = p.parse_args()
    if a.lx < PITCH or a.ly < PITCH or a.nz < 1:
        p.error(f"the bin must hold one pitch ({PITCH} m) each way and at least one layer")
    nx, ny, rows = lattice(a.lx, a.ly, a.nz, a.seed)
    with open(a.out, "w") as f:
        f.write(f"DEM soil-bin initial lattice ({nx}x{ny}x{a.nz}), seed {a.seed}\n\n")
        f.write(f"{len(rows)} atoms\n2 atom types\n\n")
        f.write(f"0.0 {a.lx} xlo xhi\n0.0 {a.ly} ylo yhi\n0.0 {BOX_HEIGHT} zlo zhi\n\nAtoms\n\n")
        for n, (d, x, y, z) in enumerate(rows, start=1):
            f.write(f"{n} 1 {d:.9e} {DENSITY:.1f} {x:.9e} {y:.9e} {z:.9e}\n")
    print(f"{a.out}: {len(rows)} particles ({nx} x {ny} x {a.nz})")


if __name__ == "__main__":
    main()
