#!/usr/bin/env python3
"""Two blade widths on one bed: how much of each draft is the face and how much the sides.

A narrow-tine model (Godwin & O'Dogherty 2007, McKyes & Ali 1977) is a front that scales with the
width w and side crescents that do not depend on it. With two widths w and 2w on the same bed, at
the same depth and speed, the width-independent part is S = 2 F(w) - F(2w) and the front per metre
of width is (F(2w) - F(w)) / w. The same split of the model's own drafts shows what the model puts in
its crescents; the DEM's split, what the granular bed's sides carry (docs/validation.md, "The 30 mm
blade on bed 1").

usage: scenes/validation/width_split.py NARROW_RECORD NARROW_MM WIDE_RECORD WIDE_MM [--seed S]
           [--soilbin BIN] [--shear DIR] [--interface DIR]
  e.g. scenes/validation/width_split.py docs/data/blade-30-calibrated 30 \
           docs/data/blade-60-calibrated 60 --seed 1

Each record's trials of the seed are copied into a scratch folder, `soilbin validate blade` is run
on each (fed the calibrated shear boxes), and its tables are read back. WIDE_MM must be twice
NARROW_MM.
"""
import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def tables(path):
    """The markdown tables of a file, each a list of rows of cells (the header row first)."""
    out, cur = [], None
    for line in Path(path).read_text().splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cur is None:
                cur = [cells]
            elif not set(cells[0]) <= set("-"):
                cur.append(cells)
        elif cur is not None:
            out.append(cur)
            cur = None
    if cur is not None:
        out.append(cur)
    return out


def num(cell):
    return float(cell.split()[0])


def analyse(record, width_mm, seed, args, scratch):
    """`soilbin validate blade` on the record's trials of one seed; its tables."""
    dest = Path(scratch) / f"w{width_mm}"
    manifest = json.loads((Path(record) / "manifest.json").read_text())
    dest.mkdir(parents=True)
    for name in ("manifest.json", "campaign.ron"):
        shutil.copy(Path(record) / name, dest / name)
    kept = 0
    for trial in manifest["trials"]:
        src = Path(record) / "trials" / trial["id"]
        if trial["seed"] == seed and (src / "result.json").exists():
            shutil.copytree(src, dest / "trials" / trial["id"])
            kept += 1
    if kept == 0:
        sys.exit(f"{record}: no finished trial of seed {seed}")
    subprocess.run([args.soilbin, "validate", "blade", str(dest), "--width-mm", str(width_mm),
                    "--shear", args.shear, "--interface", args.interface],
                   check=True, stdout=subprocess.DEVNULL)
    t = tables(dest / "analysis" / "blade-vs-model.md")
    # tables: cases (peak), H0 and k (peak), cases (critical state), H0 and k (critical state)
    cases = {(r[0], r[1]): {"dem": num(r[3]), "go": num(r[5])} for r in t[0][1:]}
    for r in t[2][1:]:
        cases[(r[0], r[1])]["go_cs"] = num(r[3])
    fits = {r[0]: {"dem": num(r[1]), "go": num(r[3]), "dem_k": num(r[2]), "go_k": num(r[5])}
            for r in t[1][1:]}
    for r in t[3][1:]:
        fits[r[0]].update(go_cs=num(r[2]), go_cs_k=num(r[5]))
    return cases, fits


def split(narrow, wide, width_m):
    """(wide/narrow ratio, sides, front per metre) of one quantity at widths w and 2w."""
    return narrow / wide, 2 * narrow - wide, (wide - narrow) / width_m


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("narrow")
    ap.add_argument("narrow_mm", type=float)
    ap.add_argument("wide")
    ap.add_argument("wide_mm", type=float)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--soilbin", default="target/release/soilbin")
    ap.add_argument("--shear", default="docs/data/shear-soil-calibrated")
    ap.add_argument("--interface", default="docs/data/shear-steel-calibrated")
    args = ap.parse_args()
    if abs(args.wide_mm - 2 * args.narrow_mm) > 1e-9:
        sys.exit("the wide blade must be twice the narrow one")
    w = args.narrow_mm / 1000
    with tempfile.TemporaryDirectory() as scratch:
        cn, fn = analyse(args.narrow, args.narrow_mm, args.seed, args, scratch)
        cw, fw = analyse(args.wide, args.wide_mm, args.seed, args, scratch)
    keys = sorted(set(cn) & set(cw), key=lambda k: (-float(k[0]), float(k[1])))
    n, m = f"{args.narrow_mm:g}", f"{args.wide_mm:g}"
    print(f"Seed {args.seed}: draft of the {n} mm blade over the {m} mm blade's, the sides "
          f"(2 F{n} − F{m}, N) and the front (N per metre of width), the DEM's and Godwin & "
          "O'Dogherty's fed the peak and the critical state.\n")
    print("| depth (mm) | speed (m/s) | DEM ratio | G–O peak | G–O CS | DEM sides (N) "
          "| G–O peak | G–O CS | DEM front (N/m) | G–O peak | G–O CS |")
    print("|---" * 11 + "|")
    for k in keys:
        parts = [split(cn[k][q], cw[k][q], w) for q in ("dem", "go", "go_cs")]
        print(f"| {k[0]} | {k[1]} | " + row(parts, "3f", "2f", "0f") + " |")
    depths = sorted((d for d in fn if d in fw), key=float)
    if depths:
        print("\nThe quasi-static draft H₀ and the speed² coefficient k split the same way "
              "(k's front in N s²/m² per metre):\n")
        print("| depth (mm) | H₀ ratio DEM | G–O peak | G–O CS | H₀ sides DEM (N) | G–O peak "
              "| G–O CS | H₀ front DEM (N/m) | G–O peak | G–O CS | k ratio DEM | G–O peak | G–O CS "
              "| k sides DEM | G–O peak | G–O CS | k front DEM | G–O peak | G–O CS |")
        print("|---" * 19 + "|")
        for d in depths:
            h = [split(fn[d][q], fw[d][q], w) for q in ("dem", "go", "go_cs")]
            kk = [split(fn[d][q], fw[d][q], w) for q in ("dem_k", "go_k", "go_cs_k")]
            print(f"| {d} | " + row(h, "3f", "2f", "0f") + " | " + row(kk, "3f", "3f", "1f") + " |")


def row(parts, *formats):
    """The ratios, then the sides, then the fronts of the DEM and the models, as table cells."""
    return " | ".join(f"{p[i]:.{f}}" for i, f in enumerate(formats) for p in parts)

if __name__ == "__main__":
    main()
