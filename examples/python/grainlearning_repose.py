"""GrainLearning calibrating a soil's surface energy and rolling friction through soilbin.trial.

The iterative Bayesian filter of GrainLearning (Cheng et al., 2019; grainlearning.readthedocs.io)
proposes (surface energy, rolling friction) samples, soilbin runs each as a funnel heap
(scenes/heap-small.ron by default) and returns three responses: the angle of repose, the height
of the heap's crown on its fixed 100 mm plate and the solid fraction under the crown; the filter
weighs the samples against the targets, refits its Gaussian-mixture proposal and samples again.

On this small heap rolling friction sets the height and the angle, surface energy the packing
(probe of 7 trials: mu_r 0.05 -> 0.4 raises the crown from 22 to 46 mm; gamma 0 -> 0.5 J/m^2 lowers
phi from 0.55 to 0.46), so the pair is identifiable; the angle itself scatters by several degrees
with the seed (26.7 and 19.4 deg for two seeds of one point), the crown height by about 1 %.

Against the lab give ``--angle`` and, where they were measured, ``--height`` (the crown on the same
plate) and ``--phi`` (from the lab's bulk density over the particle density); the filter then
weighs only what was given. Without them the run is a *twin experiment*: the targets are soilbin's
own three responses at a known point (``--truth``), so the estimate can be checked against the
values that made the data.

    python examples/python/grainlearning_repose.py --samples 8 --iterations 2
    python examples/python/grainlearning_repose.py --angle 38.86 --samples 20 --iterations 4

Units: surface energy J/m², rolling friction dimensionless, angle deg, height m.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

import soilbin
from soilbin import responses as R

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "heap-small.ron"
PATHS = ("interactions[soil,soil].surface_energy", "interactions[soil,soil].rolling_friction")
NAMES = ("surface_energy", "rolling_friction")
RESPONSES = {
    # the small heap's angle: bins of one diameter, 4 bins, R^2 0.8 (docs/python.md)
    "angle": R.angle_of_repose(plate_z=0.0, plate_radius=0.05, bin_diameters=1.0, min_bins=4, min_r2=0.8),
    # the crown: the mean top of the cells within 10 mm of the axis
    "height": R.bed_height(min_xy=(-0.01, -0.01), max_xy=(0.01, 0.01)),
    # packing under the crown, |x|, |y| < 25 mm, the lowest 10 mm
    "phi": R.solid_fraction((-0.025, -0.025, 0.0), (0.025, 0.025, 0.01)),
}
# a heap whose angle cannot be read (it arched, or ran off the plate) counts as one far from any lab
FAILED = {"angle": 90.0, "height": 0.0, "phi": 0.0}


def heap(params: Sequence[float], seed: int, scene: Path = SCENE, threads: Optional[int] = None) -> Dict[str, float]:
    """One trial: the responses at (surface energy, rolling friction)."""
    values = soilbin.trial(scene, dict(zip(PATHS, map(float, params))), seed, RESPONSES, threads=threads, strict=False)
    return {k: (FAILED[k] if np.isnan(v) else v) for k, v in values.items()}


def calibrate(
    targets: Dict[str, float],
    param_min: Sequence[float] = (0.0, 0.05),
    param_max: Sequence[float] = (0.4, 0.3),
    samples: int = 8,
    iterations: int = 2,
    seed: int = 1,
    random_state: int = 0,
    scene: Path = SCENE,
    threads: Optional[int] = None,
    log=print,
) -> List[dict]:
    """Runs the filter against ``targets`` (any of ``angle``, ``height``, ``phi``); returns one
    record an iteration: the samples, their responses, the posterior-weighted estimate and its
    coefficient of variation."""
    from grainlearning import BayesianCalibration

    observed = [k for k in ("angle", "height", "phi") if targets.get(k) is not None]
    if not observed:
        raise ValueError("targets must give at least one of angle, height, phi")

    history: List[dict] = []

    def run_trials(calib) -> None:
        params = np.asarray(calib.system.param_data)
        sims, rows = [], []
        for k, p in enumerate(params):
            t = time.time()
            v = heap(p, seed, scene, threads)
            rows.append(v)
            sims.append(np.array([[v[k]] for k in observed]))
            log(f"  iteration {calib.curr_iter} sample {k}: gamma = {p[0]:.4f} J/m^2, mu_r = {p[1]:.4f} -> "
                f"angle {v['angle']:.2f} deg, height {v['height'] * 1e3:.1f} mm, phi {v['phi']:.4f} "
                f"({time.time() - t:.1f} s)")
        calib.system.set_sim_data(sims)
        history.append({"iteration": calib.curr_iter, "params": params.tolist(), "responses": rows})

    calib = BayesianCalibration.from_dict({
        "num_iter": iterations,
        "callback": run_trials,
        "system": {
            "param_names": list(NAMES),
            "param_min": list(param_min),
            "param_max": list(param_max),
            "num_samples": samples,
            "obs_names": observed,
            "obs_data": [[targets[k]] for k in observed],
            "ctrl_data": [0.0],
            "sim_name": "heap",
            "sigma_tol": 0.01,
        },
        "inference": {
            "Bayes_filter": {"ess_target": 0.3},
            "sampling": {"max_num_components": 2, "covariance_type": "full", "random_state": random_state},
        },
        "save_fig": -1,
    })
    for _ in range(iterations):
        stop = calib.run_one_iteration()
        est = calib.system.estimated_params[-1]
        cv = calib.system.estimated_params_cv[-1]
        sigma = float(np.ravel(calib.system.sigma_max)[0])
        history[-1].update(estimate=est.tolist(), cv=cv.tolist(), sigma=sigma)
        log(f"iteration {history[-1]['iteration']}: estimate gamma = {est[0]:.4f} J/m^2 (cv {cv[0]:.2f}), "
            f"mu_r = {est[1]:.4f} (cv {cv[1]:.2f}), sigma {sigma:.3g}")
        if stop:
            break
    return history


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", type=Path, default=SCENE)
    ap.add_argument("--angle", type=float, help="target angle of repose (deg); omit for the twin experiment")
    ap.add_argument("--height", type=float, help="target crown height (m)")
    ap.add_argument("--phi", type=float, help="target solid fraction under the crown")
    ap.add_argument("--truth", type=float, nargs=2, default=(0.05, 0.25), metavar=("GAMMA", "MU_R"),
                    help="the twin experiment's known point (default 0.05 J/m^2, 0.25)")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1, help="the heaps' seed")
    ap.add_argument("--threads", type=int)
    ap.add_argument("--json", type=Path, help="write the history here")
    a = ap.parse_args()
    if a.angle is None and (a.height is not None or a.phi is not None):
        ap.error("a lab calibration needs --angle (with --height and --phi where measured)")
    if a.angle is None:
        targets = heap(a.truth, a.seed, a.scene, a.threads)
        print(f"twin experiment: targets from gamma = {a.truth[0]} J/m^2, mu_r = {a.truth[1]}: "
              f"angle {targets['angle']:.2f} deg, height {targets['height'] * 1e3:.1f} mm, phi {targets['phi']:.4f}")
    else:
        targets = {"angle": a.angle, "height": a.height, "phi": a.phi}  # None: not measured
    history = calibrate(targets, samples=a.samples, iterations=a.iterations, seed=a.seed, scene=a.scene,
                        threads=a.threads)
    if a.json:
        a.json.write_text(json.dumps({"targets": targets, "history": history}, indent=1))


if __name__ == "__main__":
    main()
