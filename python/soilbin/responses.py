"""Responses, written as a campaign file writes them (RON): each helper returns the definition's
text, which :func:`soilbin.trial` and :func:`soilbin.responses` accept beside hand-written RON.

    >>> from soilbin.responses import series, angle_of_repose
    >>> series("/soil_resistance", "fx_n", "AbsMax", angle_deg=(216.0, 339.0))
    'Series(topic: "/soil_resistance", field: "fx_n", stat: AbsMax, window: Angle(216.0, 339.0))'
    >>> angle_of_repose()
    'AngleOfRepose()'
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

STATS = ("Mean", "Min", "Max", "AbsMax", "Impulse", "Final")


def _num(x: float) -> str:
    x = float(x)
    if x != x or x in (float("inf"), float("-inf")):
        raise ValueError(f"expected a finite number, found {x}")
    return repr(x)


def _pair(p: Sequence[float], what: str) -> Tuple[float, float]:
    if len(p) != 2:
        raise ValueError(f"{what} must be two numbers, found {p!r}")
    return float(p[0]), float(p[1])


def _triple(p: Sequence[float]) -> str:
    if len(p) != 3:
        raise ValueError(f"a point must be three numbers (m), found {p!r}")
    return "(" + ", ".join(_num(v) for v in p) + ")"


def _string(s: str) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


def series(
    topic: str,
    field: str,
    stat: str = "Mean",
    time_s: Optional[Sequence[float]] = None,
    angle_deg: Optional[Sequence[float]] = None,
    travel_m: Optional[Sequence[float]] = None,
) -> str:
    """A statistic (``Mean``, ``Min``, ``Max``, ``AbsMax``, ``Impulse``, ``Final``) of a field of a
    JSON topic (``/soil_resistance`` ``fx_n``; ``/geometry/blade/wrench`` ``force_n_x``;
    ``/mechanism/state`` ``drive_torque_nm``) over a window: simulated time, carrier angle, or a
    geometry's travel — at most one."""
    if stat not in STATS:
        raise ValueError(f"stat must be one of {', '.join(STATS)}, found {stat!r}")
    windows = [w for w in (("Time", time_s), ("Angle", angle_deg), ("Travel", travel_m)) if w[1] is not None]
    if len(windows) > 1:
        raise ValueError("give at most one of time_s, angle_deg, travel_m")
    text = f"Series(topic: {_string(topic)}, field: {_string(field)}, stat: {stat}"
    if windows:
        kind, w = windows[0]
        a, b = _pair(w, kind.lower())
        text += f", window: {kind}({_num(a)}, {_num(b)})"
    return text + ")"


def angle_of_repose(
    plate_z: Optional[float] = None,
    plate_radius: Optional[float] = None,
    bin_diameters: Optional[float] = None,
    min_bins: Optional[int] = None,
    min_r2: Optional[float] = None,
) -> str:
    """The angle of repose (deg) of the last frame; the plate's height and radius (m) default to
    the lowest sphere bottom and unbounded; the profile's bins ``bin_diameters`` mean diameters wide
    (default 1.5), at least ``min_bins`` (default 5) in the 20-80 % height band, a view counting
    when its line's R² is at least ``min_r2`` (default 0.95)."""
    args = []
    if plate_z is not None:
        args.append(f"plate_z: Some({_num(plate_z)})")
    if plate_radius is not None:
        args.append(f"plate_radius: Some({_num(plate_radius)})")
    if bin_diameters is not None:
        args.append(f"bin_diameters: Some({_num(bin_diameters)})")
    if min_bins is not None:
        args.append(f"min_bins: Some({int(min_bins)})")
    if min_r2 is not None:
        args.append(f"min_r2: Some({_num(min_r2)})")
    return "AngleOfRepose(" + ", ".join(args) + ")"


def _box(kind: str, min_m: Sequence[float], max_m: Sequence[float], first: bool) -> str:
    return f"{kind}(min: {_triple(min_m)}, max: {_triple(max_m)}, first: {'true' if first else 'false'})"


def bulk_density(min_m: Sequence[float], max_m: Sequence[float], first: bool = False) -> str:
    """Mass of the spheres whose centres lie in the box over its volume (kg/m³), last frame (or
    the first)."""
    return _box("BulkDensity", min_m, max_m, first)


def solid_fraction(min_m: Sequence[float], max_m: Sequence[float], first: bool = False) -> str:
    """Volume of the spheres whose centres lie in the box over its volume, last frame (or first)."""
    return _box("SolidFraction", min_m, max_m, first)


def bed_height(
    min_xy: Optional[Sequence[float]] = None, max_xy: Optional[Sequence[float]] = None, first: bool = False
) -> str:
    """The bed's surface height (m): the mean of the highest sphere top in cells of two diameters,
    within an optional xy rectangle, last frame (or first)."""
    args = []
    if min_xy is not None:
        a, b = _pair(min_xy, "min_xy")
        args.append(f"min: Some(({_num(a)}, {_num(b)}))")
    if max_xy is not None:
        a, b = _pair(max_xy, "max_xy")
        args.append(f"max: Some(({_num(a)}, {_num(b)}))")
    if first:
        args.append("first: true")
    return "BedHeight(" + ", ".join(args) + ")"
