"""The core of a soil bin: bulk density, solid fraction and surface of a log's last particle frame.

    python examples/python/bed_core.py out/soil-bin-dense-calibrated-cohesive.mcap

The core is the bin less 10 mm (two mean diameters) at the walls and the floor, up to 80 mm (the
shipped 500 x 100 mm bins; ``--core XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX`` in metres for another). The
figures are soilbin's own campaign responses (``BulkDensity``, ``SolidFraction``, ``BedHeight``:
spheres counted whole where their centres lie; the surface the mean, over square cells of two mean
diameters, of the highest sphere top), measured through ``soilbin.measure``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import soilbin

CORE = ((0.01, 0.01, 0.01), (0.49, 0.09, 0.08))


def core(log_path: Path, box=CORE) -> dict:
    """{"rho": kg/m^3, "phi": solid fraction, "surface_m": m} of the log's last frame."""
    lo, hi = box
    return soilbin.measure(
        log_path,
        {
            "rho": soilbin.responses.bulk_density(lo, hi),
            "phi": soilbin.responses.solid_fraction(lo, hi),
            "surface_m": soilbin.responses.bed_height(),
        },
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--core", help="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in metres")
    a = ap.parse_args()
    box = CORE
    if a.core:
        v = [float(x) for x in a.core.split(",")]
        if len(v) != 6:
            ap.error("--core takes six numbers")
        box = (tuple(v[:3]), tuple(v[3:]))
    r = core(a.log, box)
    print(f"{a.log}: core solid fraction {r['phi']:.4f} ({r['rho']:.1f} kg/m3), "
          f"surface {1000 * r['surface_m']:.2f} mm")


if __name__ == "__main__":
    main()
