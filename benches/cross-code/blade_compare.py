#!/usr/bin/env python3
"""Steady draft and vertical force of the cross-code blade runs in RUNS (blade.sh), LAMMPS against
soilbin, case by case: the mean over 100-200 mm of travel (t = 0.1/v .. 0.2/v s), its standard error
from 10 block means (the force is correlated over many samples), and the ratio soilbin / LAMMPS.
Draft = force of the blade on the soil along +x: LAMMPS's summed contacts force on the particles
(in.blade's .force file), minus soilbin's /geometry/blade/wrench force (the soil's force on the blade).
Vertical = the soil's force on the blade along +z (up).
usage: blade_compare.py RUNS SPEED_M_S   prints a Markdown table."""
import csv, glob, json, math, os, sys


def lammps(path, dt=2.5e-5):
    rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
    return [(int(r[0]) * dt, float(r[1]), -float(r[3])) for r in rows]


def soilbin(path):
    with open(path) as f:
        return [(float(r["time_s"]), -float(r["force_n_x"]), float(r["force_n_z"]))
                for r in csv.DictReader(f)]


def steady(series, t0, t1, blocks=10):
    s = [(x, z) for t, x, z in series if t0 <= t <= t1]
    if len(s) < blocks:
        return None
    mean = lambda v: sum(v) / len(v)
    n = len(s) // blocks
    out = []
    for k in (0, 1):
        v = [p[k] for p in s]
        b = [mean(v[i * n:(i + 1) * n]) for i in range(blocks)]
        m = mean(b)
        se = math.sqrt(sum((x - m) ** 2 for x in b) / (blocks - 1) / blocks)
        out.append((mean(v), se))
    return out


def main():
    runs, v = sys.argv[1], float(sys.argv[2])
    t0, t1 = 0.1 / v, 0.2 / v
    cases = {}
    for f in glob.glob(os.path.join(runs, "lmp-*.force")):
        cases.setdefault(os.path.basename(f)[4:-6], {})["lmp"] = steady(lammps(f), t0, t1)
    for f in glob.glob(os.path.join(runs, "soilbin-*.csv")):
        cases.setdefault(os.path.basename(f)[8:-4], {})["soilbin"] = steady(soilbin(f), t0, t1)
    print(f"steady part: travel 100-200 mm (t {t0:.2f}-{t1:.2f} s); mean ± standard error of 10 block means\n")
    print("| case | LAMMPS draft (N) | soilbin draft (N) | ratio | LAMMPS vertical (N) | soilbin vertical (N) |")
    print("|---|---|---|---|---|---|")
    rows = []
    for case in sorted(cases):
        l, s = cases[case].get("lmp"), cases[case].get("soilbin")
        f = lambda r, k: f"{r[k][0]:.2f} ± {r[k][1]:.2f}" if r else "—"
        ratio = s[0][0] / l[0][0] if l and s and l[0][0] != 0 else None
        rel = (math.hypot(s[0][1] / s[0][0], l[0][1] / l[0][0]) * ratio) if ratio else None
        rt = f"{ratio:.3f} ± {rel:.3f}" if ratio else "—"
        print(f"| {case} | {f(l, 0)} | {f(s, 0)} | {rt} | {f(l, 1)} | {f(s, 1)} |")
        rows.append({"case": case, "lammps": l, "soilbin": s, "ratio": ratio})
    with open(os.path.join(runs, "compare.json"), "w") as out:
        json.dump(rows, out)


if __name__ == "__main__":
    main()
