"""The soil resistance of a transplanting log against carrier angle, with matplotlib.

    python examples/python/plot_soil_resistance.py out/transplanting-kinematic-small.mcap --out fig.png

Draws Fx, Fy (N) and the torque about the planet axis (N m) of ``/soil_resistance`` against the
carrier angle (deg), the soil window shaded, and, when the log holds the mechanism's state, the
driving torque. A log without ``/soil_resistance`` (the mechanism alone) draws the torque only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import soilbin


def plot(log_path: Path, out: Path, window_deg=(216.0, 339.0)) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = soilbin.Log(log_path)
    topics = log.topics
    panels = [t for t in ("/soil_resistance", "/mechanism/state") if t in topics]
    if not panels:
        raise SystemExit(f"{log_path}: neither /soil_resistance nor /mechanism/state; topics: {', '.join(topics)}")
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 3.2 * len(panels)), sharex=True, squeeze=False)
    for ax, topic in zip(axes[:, 0], panels):
        s = log.series(topic, as_frame=False)
        angle = s["carrier_angle_deg"]
        if topic == "/soil_resistance":
            ax.plot(angle, s["fx_n"], label="Fx (N)")
            ax.plot(angle, s["fy_n"], label="Fy (N)")
            ax2 = ax.twinx()
            ax2.plot(angle, s["torque_nm"], "k--", lw=1, label="torque about the planet axis (N m)")
            ax2.set_ylabel("torque (N m)")
            ax.set_ylabel("force (N)")
            ax.legend(loc="upper left")
            ax2.legend(loc="upper right")
        else:
            ax.plot(angle, s["drive_torque_nm"], label="driving torque (N m)")
            ax.set_ylabel("torque (N m)")
            ax.legend(loc="upper left")
        ax.axvspan(*window_deg, color="0.9", zorder=0)
        ax.set_title(f"{topic} — {Path(log_path).name}")
    axes[-1, 0].set_xlabel("carrier angle (deg)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--out", type=Path, default=Path("soil_resistance.png"))
    a = ap.parse_args()
    print(f"wrote {plot(a.log, a.out)}")


if __name__ == "__main__":
    main()
