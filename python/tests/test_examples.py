"""The examples in examples/python, run reduced: the campaign summary on a planned and run campaign,
the soil-resistance plot, the bed's core and the window's table on a transplanting log,
GrainLearning's twin experiment."""

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import soilbin

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"

from test_soilbin import BIN, cli  # noqa: E402


def example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_campaign_summary(tmp_path):
    d = tmp_path / "pour"
    cli("campaign", "plan", ROOT / "calibration" / "pour-sensitivity.ron", "--dir", d)
    summary = example("campaign_summary")
    before = summary.trials(d)
    assert len(before) == 8 and set(before.state) == {"pending"}
    assert before["floor_fz"].isna().all()
    cli("campaign", "run", d, "--jobs", "1")
    df = summary.trials(d)
    assert set(df.state) == {"done"}
    assert list(df.attrs["parameters"]) == ["mu", "mu_wall", "density"]
    for name in ["floor_fz", "height", "phi"]:
        assert np.isfinite(df[name]).all(), name
    # the table agrees with the trial's own result file, and with a Python measurement of its log
    t = df.iloc[0]
    tdir = d / "trials" / "0000"
    again = soilbin.measure(tdir / "trial.mcap", {"height": soilbin.responses.bed_height()})
    assert math.isclose(again["height"], t["height"], rel_tol=1e-12)
    g = summary.by_point(df)
    assert len(g) == 8 and (g[("height", "count")] == 1).all()
    out = tmp_path / "s.csv"
    r = subprocess.run([sys.executable, str(EXAMPLES / "campaign_summary.py"), str(d), "--csv", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.read_text().startswith("index,point,seed")


@pytest.fixture(scope="module")
def small_transplanting_run():
    """The shipped small transplanting scene, restarted from the shipped small settled bed."""
    soilbin.run(ROOT / "scenes" / "soil-bed-settle-small.ron", threads=2)
    return soilbin.run(ROOT / "scenes" / "transplanting-kinematic-small.ron", threads=2)


def test_plot_of_a_transplanting_log(tmp_path, small_transplanting_run):
    done = small_transplanting_run
    log = soilbin.Log(done["log"])
    s = log.series("/soil_resistance", as_frame=False)
    assert {"carrier_angle_deg", "fx_n", "fy_n", "torque_nm"} <= set(s)
    png = example("plot_soil_resistance").plot(Path(done["log"]), tmp_path / "sr.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_grainlearning_twin_moves_toward_the_known_point():
    """Reduced and seeded: 6 samples, 2 iterations. The targets are soilbin's own responses at
    (0.05 J/m^2, 0.25); the filter's last estimate (after the second iteration, or the first where
    it stops there) must lie nearer that point
    (range-normalised distance) than the prior's mean does, and nearer than half the prior box's
    diagonal."""
    gl = example("grainlearning_repose")
    truth = (0.05, 0.25)
    lo, hi = np.array([0.0, 0.05]), np.array([0.4, 0.3])
    targets = gl.heap(truth, seed=1)
    assert targets["angle"] != gl.FAILED["angle"], targets
    lines = []
    history = gl.calibrate(targets, param_min=lo, param_max=hi, samples=6, iterations=2, seed=1,
                           random_state=0, log=lines.append)
    # GrainLearning ends early when its stopping criterion (the likelihood's sigma) is met: one or
    # two iterations, each 6 samples and the estimate
    assert len(history) in (1, 2) and len(lines) == 7 * len(history), (len(history), len(lines))
    norm = lambda p: np.linalg.norm((np.asarray(p) - truth) / (hi - lo))  # noqa: E731
    prior_mean = np.mean(history[0]["params"], axis=0)
    final = history[-1]["estimate"]
    print(f"prior mean {prior_mean}, distance {norm(prior_mean):.3f}; estimates "
          f"{[h['estimate'] for h in history]}, distances {[round(norm(h['estimate']), 3) for h in history]}")
    assert norm(final) < norm(prior_mean)
    assert norm(final) < 0.5 * math.sqrt(2)


def test_bed_core_and_window_table_of_a_transplanting_run(small_transplanting_run):
    """The bed's core: a poured bed's solid fraction, its density the particle density times it, a
    surface inside the bin; the window table's Fx peak (numpy over the exported columns) equals the
    engine's own Series extractor (Rust) over the same window, at an angle inside it."""
    done = small_transplanting_run
    bed = example("bed_core")
    box = ((0.06, 0.03, 0.01), (0.34, 0.07, 0.03))  # the small bin, 300 x 60 mm at (0.05, 0.02)
    r = bed.core(Path(done["log"]), box)
    assert 0.3 < r["phi"] < 0.7 and math.isclose(r["rho"], 2650.0 * r["phi"], rel_tol=1e-9), r
    assert 0.0 < r["surface_m"] < 0.2, r
    t = example("window_table").table(Path(done["log"]))
    want = soilbin.measure(done["log"], {"fx": soilbin.responses.series("/soil_resistance", "fx_n", "Max",
                                                                     angle_deg=(200.0, 306.0))})
    assert math.isclose(t["fx_peak_before_release"][0], want["fx"], rel_tol=1e-12), (t, want)
    assert 200.0 <= t["fx_peak_before_release"][1] <= 306.0
    a0, a1 = t["contact_deg"]
    assert a0 < a1
