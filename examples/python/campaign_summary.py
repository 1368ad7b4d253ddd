"""A campaign directory as a pandas DataFrame: one row a trial (its parameters, seed, responses,
wall time), then the mean and standard deviation of each response over the seeds of each point.

    soilbin campaign plan calibration/pour-sensitivity.ron --dir runs/pour && soilbin campaign run runs/pour
    python examples/python/campaign_summary.py runs/pour --csv runs/pour/summary.csv

Reads only the directory's own files (``manifest.json``, ``trials/NNNN/result.json``); trials not
run yet (or failed) appear with their responses missing (NaN) and their state.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd


def trials(campaign_dir: Path) -> pd.DataFrame:
    d = Path(campaign_dir)
    manifest = json.loads((d / "manifest.json").read_text())
    rows = []
    for t in manifest["trials"]:
        tdir = d / "trials" / t["id"]
        row = {"index": t["index"], "point": t["point"], "seed": t["seed"], "verification": t["verification"]}
        row.update(dict(zip(manifest["parameters"], t["values"])))
        result, failed = tdir / "result.json", tdir / "failed.json"
        if result.exists():
            r = json.loads(result.read_text())
            row["state"] = "done"
            row["wall_s"] = r["wall_s"]
            for name, v in r["responses"].items():
                row[name] = v["Ok"] if isinstance(v, dict) and "Ok" in v else float("nan")
        else:
            row["state"] = "failed" if failed.exists() else "pending"
        rows.append(row)
    df = pd.DataFrame(rows).set_index("index")
    for name in manifest["responses"]:
        if name not in df:
            df[name] = float("nan")
    df.attrs.update(name=manifest["name"], parameters=manifest["parameters"], responses=manifest["responses"])
    return df


def by_point(df: pd.DataFrame) -> pd.DataFrame:
    """Each response's mean and SD over the seeds of a design point, beside the point's parameters."""
    keys = ["point", *df.attrs["parameters"]]
    return df.groupby(keys)[df.attrs["responses"]].agg(["mean", "std", "count"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--csv", type=Path, help="write the trial table here")
    a = ap.parse_args()
    df = trials(a.dir)
    print(f"campaign {df.attrs['name']}: {len(df)} trials, {int((df.state == 'done').sum())} done")
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        print(df)
        print(by_point(df))
    if a.csv:
        df.to_csv(a.csv)
        print(f"wrote {a.csv}")


if __name__ == "__main__":
    main()
