"""The transplanting window's figures of docs/validation.md from a two-way transplanting log.

    python examples/python/window_table.py out/transplanting-duckbill-dense-calibrated-240rpm.mcap

From ``/soil_resistance`` (the soil's force and torque on the arm, this model's axes) and
``/mechanism/state`` (the driving torque, the support reaction) against the carrier angle: the soil
contact (force above 1 N), the peaks of Fx before the release (to 306 deg) and at it (306-330 deg), of
Fy and of the torque about B, where Fy's 15-sample running mean turns negative after its peak, the
driving torque's and the support reaction's peaks. Angles in degrees, forces in N, torques in N m.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import soilbin


def _peak(angle, value, lo, hi, absolute=False):
    m = (angle >= lo) & (angle <= hi)
    if not m.any():
        return float("nan"), float("nan")
    v = np.abs(value[m]) if absolute else value[m]
    k = int(np.argmax(v))
    return float(value[m][k]), float(angle[m][k])


def table(log_path: Path) -> dict:
    """The window's figures: each a (value, carrier angle) pair, the contact a (first, last) pair."""
    log = soilbin.Log(log_path)
    sr = log.series("/soil_resistance", as_frame=False)
    a, fx, fy, fz = (np.asarray(sr[k]) for k in ("carrier_angle_deg", "fx_n", "fy_n", "fz_n"))
    out = {}
    touching = a[np.sqrt(fx**2 + fy**2 + fz**2) > 1.0]
    out["contact_deg"] = (float(touching[0]), float(touching[-1])) if touching.size else (float("nan"),) * 2
    out["fy_peak"] = _peak(a, fy, 200.0, 345.0)
    out["fx_peak_before_release"] = _peak(a, fx, 200.0, 306.0)
    out["fx_peak_release"] = _peak(a, fx, 306.0, 330.0)
    out["torque_b_peak_before_release"] = _peak(a, np.asarray(sr["torque_nm"]), 200.0, 306.0)
    out["torque_b_peak_release"] = _peak(a, np.asarray(sr["torque_nm"]), 306.0, 330.0)
    kp = int(np.argmax(fy))
    mean = np.array([fy[max(0, k - 7):k + 8].mean() for k in range(len(fy))])
    after = np.nonzero(mean[kp:] < 0.0)[0]
    out["fy_reversal_deg"] = float(a[kp + after[0]]) if after.size else float("nan")
    if "/mechanism/state" in log.topics:
        ms = log.series("/mechanism/state", as_frame=False)
        b = np.asarray(ms["carrier_angle_deg"])
        t = np.asarray(ms["drive_torque_nm"])
        out["drive_torque_peak_before_release"] = _peak(b, t, 200.0, 306.0, absolute=True)
        out["drive_torque_peak"] = _peak(b, t, 200.0, 345.0, absolute=True)
        s = np.sqrt(sum(np.asarray(ms[f"support_n_{c}"]) ** 2 for c in "xyz"))
        out["support_peak"] = _peak(b, s, 200.0, 345.0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    for name, v in table(ap.parse_args().log).items():
        print(f"{name}: {v[0]:.2f} at {v[1]:.1f} deg" if not name.endswith("_deg") else f"{name}: {v}")


if __name__ == "__main__":
    main()
