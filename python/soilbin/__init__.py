"""soilbin from Python: check and run scenes, read logs as NumPy arrays, run trials for optimisers.

The work is done by the soilbin library crates (the extension ``soilbin._native``); this package
adds what Python users expect around them: tqdm progress, pandas frames, NumPy views, response
helpers.  SI units throughout; degrees only where a name says so.

    >>> import soilbin
    >>> info = soilbin.check("scenes/two-spheres-impact.ron")    # doctest: +SKIP
    >>> done = soilbin.run("scenes/two-spheres-impact.ron", out="impact.mcap", progress=True)  # doctest: +SKIP
    >>> log = soilbin.Log(done["log"])                            # doctest: +SKIP
    >>> log.series("/diagnostics")["kinetic_energy_j"]           # doctest: +SKIP
"""

from __future__ import annotations

import os
import tempfile
from typing import Callable, Dict, Mapping, Optional, Union

from . import _native, responses
from ._log import Frame, Log
from ._native import LogError, RunError, SceneError
from .responses import (
    angle_of_repose,
    bed_height,
    bulk_density,
    series,
    solid_fraction,
)

__version__ = _native.__version__
__all__ = [
    "check",
    "run",
    "trial",
    "repose",
    "measure",
    "responses",
    "Log",
    "Frame",
    "SceneError",
    "RunError",
    "LogError",
    "angle_of_repose",
    "bed_height",
    "bulk_density",
    "series",
    "solid_fraction",
    "tine_forces",
]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[None, bool, Callable[[dict], object]]


def tine_forces(model: str, **inputs: float) -> dict:
    """The forces on a flat tine or blade by one of the closed-form models the DEM is validated
    against (docs/validation.md): ``"wedge_2d"``, ``"mckyes_ali"``, ``"log_spiral"``,
    ``"log_spiral_tine"`` or ``"godwin_odogherty"``.  Keyword inputs in SI units, angles in degrees: ``width_m``,
    ``depth_m``, ``friction_angle_deg``, ``interface_angle_deg``, ``bulk_density_kg_m3`` and
    optionally ``rake_deg`` (90), ``cohesion_pa``, ``adhesion_pa``, ``speed_m_s`` (0) and
    ``gravity_m_s2`` (9.81).  Returns ``draft_n``, ``lift_n``, ``static_draft_n``,
    ``speed2_coefficient``, ``rupture_distance_m`` and the N factors; an input out of range raises
    ``ValueError`` naming it.

    >>> f = soilbin.tine_forces("log_spiral_tine", width_m=0.06, depth_m=0.06,
    ...     friction_angle_deg=35, interface_angle_deg=20, bulk_density_kg_m3=1400)  # doctest: +SKIP
    """
    return _native.tine_forces(model, **inputs)


def check(path: PathLike) -> dict:
    """What ``soilbin check`` derives from a scene, without running it: ``time_step_s``,
    ``rayleigh_time_s``, ``particles``, ``engine_bytes``, ``steps``, ``materials``, ``geometries``,
    ``log``, ``warnings`` and the human ``report``.  A bad scene raises :class:`SceneError` with
    ``file``, ``line``, ``column``, ``field`` and ``message``."""
    return _native.check(os.fspath(path))


def _progress(progress: Progress, label: str):
    """A callback for the engine, and a closer for the bar it may open."""
    if progress is None or progress is False:
        return None, lambda finished: None
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=None, unit="step", desc=label, dynamic_ncols=True)
        first = []

        def tick(p: dict) -> None:
            if not first:
                first.append(p["steps"])
                bar.reset(total=p["total_steps"] - p["steps"])
            bar.n = p["steps"] - first[0]
            bar.set_postfix_str(f"t = {p['time_s']:.4g} of {p['end_s']:.4g} s, {p['rate']:.2e} particle-steps/s",
                                refresh=False)
            bar.refresh()

        def close(finished: bool) -> None:
            if finished and bar.total is not None:
                bar.n = bar.total
                bar.refresh()
            bar.close()

        return tick, close
    if callable(progress):
        return progress, lambda finished: None
    raise TypeError(f"progress must be None, True or a callable taking a dict, not {type(progress).__name__}")


def run(
    path: PathLike,
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    end: Optional[float] = None,
    overrides: Optional[Mapping[str, float]] = None,
    progress: Progress = None,
) -> dict:
    """Runs a scene into its MCAP log, the GIL released.

    ``out`` the log (default the scene's ``output.mcap``); ``threads`` the engine's threads (default
    all); ``end`` the end time (s); ``overrides`` fields set by parameter path first
    (``{"interactions[soil,soil].surface_energy": 0.5, "seed": 3}``); ``progress`` ``True`` for a
    tqdm bar or a callable given ``{"steps", "total_steps", "time_s", "end_s", "rate"}`` about ten
    times a second.  Ctrl-C (or an exception raised by the callback) stops the run between two steps,
    closes the log — valid, readable by :class:`Log` — and is raised.  Returns what the run did
    (``log``, ``time_s``, ``steps``, ``particles``, ``wall_s``, ``particle_steps_per_s`` …).
    """
    tick, close = _progress(progress, os.path.basename(os.fspath(path)))
    finished = False
    try:
        done = _native.run(
            os.fspath(path),
            out=None if out is None else os.fspath(out),
            end=end,
            threads=threads,
            overrides=None if overrides is None else {str(k): float(v) for k, v in overrides.items()},
            progress=tick,
        )
        finished = True
        return done
    finally:
        close(finished)


def _definitions(responses: Mapping[str, str]) -> Dict[str, str]:
    if not isinstance(responses, Mapping) or not responses:
        raise TypeError("responses must be a non-empty dict of name -> response (soilbin.angle_of_repose(), …)")
    return {str(k): str(v) for k, v in responses.items()}


def measure(log: Union["Log", PathLike], definitions: Mapping[str, str], strict: bool = True) -> Dict[str, float]:
    """The named responses of a finished log (definitions as :mod:`soilbin.responses` writes them,
    or the RON of a campaign file).  ``strict`` raises :class:`LogError` when one cannot be read;
    otherwise it is NaN."""
    path = log.path if isinstance(log, Log) else os.fspath(log)
    values, errors = _native.responses(path, _definitions(definitions))
    return _finish(values, errors, strict, path)


def repose(
    log: Union["Log", PathLike],
    plate_z: Optional[float] = None,
    plate_radius: Optional[float] = None,
    bin_diameters: Optional[float] = None,
    min_bins: Optional[int] = None,
    min_r2: Optional[float] = None,
) -> float:
    """The angle of repose (deg) of a log's last particle frame (the mean of the accepted views, as
    ``soilbin repose`` reports it); options as :func:`soilbin.responses.angle_of_repose`."""
    return measure(log, {"angle": angle_of_repose(plate_z, plate_radius, bin_diameters, min_bins, min_r2)})["angle"]


def _finish(values: Dict[str, Optional[float]], errors: Dict[str, str], strict: bool, where: str) -> Dict[str, float]:
    if errors and strict:
        raise LogError(f"{where}: " + "; ".join(f"{k}: {v}" for k, v in errors.items()))
    return {k: (float("nan") if v is None else v) for k, v in values.items()}


def trial(
    scene: PathLike,
    parameters: Mapping[str, float],
    seed: int,
    responses: Mapping[str, str],
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    progress: Progress = None,
    strict: bool = True,
) -> Dict[str, float]:
    """One trial for an optimiser: the template ``scene`` with ``parameters`` set by path (the
    campaign grammar) and its seed set to ``seed``, run, its named ``responses`` measured.

    ``out`` the trial's log (default a temporary file, removed afterwards).  A response that cannot
    be read raises :class:`LogError` (``strict``) or is NaN.  A scene the parameters make impossible
    raises :class:`SceneError`; a run that goes unstable :class:`RunError`.
    """
    definitions = _definitions(responses)
    params = {str(k): float(v) for k, v in parameters.items()}
    tick, close = _progress(progress, os.path.basename(os.fspath(scene)))
    tmp = None
    finished = False
    try:
        if out is None:
            tmp = tempfile.TemporaryDirectory(prefix="soilbin-trial-")
            out = os.path.join(tmp.name, "trial.mcap")
        values, errors, log, _wall = _native.trial(
            os.fspath(scene), params, int(seed), definitions, os.fspath(out), threads=threads, progress=tick
        )
        finished = True
        return _finish(values, errors, strict, log)
    finally:
        close(finished)
        if tmp is not None:
            tmp.cleanup()
