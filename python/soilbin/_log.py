"""Logs as NumPy arrays: series as columns, particle frames as strided views of the point bytes."""

from __future__ import annotations

import os
from typing import Dict, Iterator, List, NamedTuple, Optional, Tuple

import numpy as np

from . import _native

# foxglove.NumericType -> NumPy little-endian dtype
_DTYPES = {1: "u1", 2: "i1", 3: "<u2", 4: "<i2", 5: "<u4", 6: "<i4", 7: "<f4", 8: "<f8"}


class Frame(NamedTuple):
    """One particle frame, in stable-id order: arrays are read-only views of the log's bytes
    (float32 as logged)."""

    time_s: float
    positions: np.ndarray  #: (N, 3) centres (m)
    radii: np.ndarray  #: (N,) radii (m)
    velocities: Optional[np.ndarray]  #: (N, 3) velocities (m/s); None in logs older than the field
    ids: np.ndarray  #: (N,) stable ids
    speed: np.ndarray  #: (N,) speeds (m/s)
    material: np.ndarray  #: (N,) material index


def _field(data: bytes, n: int, stride: int, offset: int, dtype: str) -> np.ndarray:
    return np.ndarray(shape=(n,), dtype=dtype, buffer=data, offset=offset, strides=(stride,))


def _vector(data: bytes, n: int, stride: int, offs: List[int], dtype: str) -> np.ndarray:
    size = np.dtype(dtype).itemsize
    if offs[1] == offs[0] + size and offs[2] == offs[0] + 2 * size:
        return np.ndarray(shape=(n, 3), dtype=dtype, buffer=data, offset=offs[0], strides=(stride, size))
    return np.stack([_field(data, n, stride, o, dtype) for o in offs], axis=1)


def _frame(time_s: float, stride: int, fields: List[Tuple[str, int, int]], data: bytes) -> Frame:
    n = len(data) // stride
    at = {name: (off, _DTYPES.get(kind, "<f4")) for name, off, kind in fields}

    def one(name: str, default=None):
        if name not in at:
            return default
        off, dt = at[name]
        return _field(data, n, stride, off, dt)

    def vec(names) -> Optional[np.ndarray]:
        if not all(k in at for k in names):
            return None
        return _vector(data, n, stride, [at[k][0] for k in names], at[names[0]][1])

    zeros = np.zeros(n, dtype="<f4")
    return Frame(
        time_s=time_s,
        positions=vec(("x", "y", "z")),
        radii=one("radius", zeros),
        velocities=vec(("vx", "vy", "vz")),
        ids=one("id", np.arange(n, dtype="<u4")),
        speed=one("speed", zeros),
        material=one("material", zeros),
    )


class Log:
    """An MCAP log written by soilbin, read once.

    ``series(topic)`` gives a JSON topic's columns (``time_s`` first, vectors as ``name_x``,
    ``name_y``, ``name_z`` — the columns of ``soilbin replay --csv``) as NumPy arrays, or a pandas
    DataFrame when pandas is installed; ``frames()`` yields :class:`Frame` s; ``checkpoints()`` the
    checkpoints' times.  A log cut short (a killed run) reads up to its last intact message and says
    so in ``damage``.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        self._log = _native.Log(self.path)

    def __repr__(self) -> str:
        return f"soilbin.Log({self.path!r}: {len(self.topics)} topics, {len(self)} frames)"

    @property
    def metadata(self) -> Dict[str, Dict[str, str]]:
        """Metadata records (``soilbin``: version, seed, threads …; ``scene``: name, ron, path)."""
        return self._log.metadata

    @property
    def scene(self) -> Optional[str]:
        """The scene text the run read (includes expanded), when the log records it."""
        return self._log.metadata.get("scene", {}).get("ron")

    @property
    def damage(self) -> Optional[str]:
        """Why the log ends early, if it does."""
        return self._log.damage

    @property
    def topics(self) -> Dict[str, Tuple[str, int]]:
        """Topic -> (schema, messages), in order of first appearance."""
        return {t: (schema, n) for t, schema, n in self._log.topics()}

    def series(self, topic: str, as_frame: Optional[bool] = None):
        """A JSON topic's columns: a dict of arrays (float64; text columns as lists of str), or a
        pandas DataFrame when pandas is importable and ``as_frame`` is not False."""
        cols = {}
        for name, col in self._log.columns(topic):
            cols[name] = np.frombuffer(col, dtype="<f8") if isinstance(col, bytes) else col
        if as_frame is None:
            try:
                import pandas  # noqa: F401

                as_frame = True
            except ImportError:
                as_frame = False
        if as_frame:
            import pandas

            return pandas.DataFrame(cols)
        return cols

    def __len__(self) -> int:
        return self._log.frame_count()

    def frame(self, k: int = -1) -> Frame:
        """Frame ``k`` (negative counts from the last)."""
        n = len(self)
        if k < 0:
            k += n
        return _frame(*self._log.frame(k))

    def frames(self) -> Iterator[Frame]:
        """Every particle frame, in time order."""
        for k in range(len(self)):
            yield _frame(*self._log.frame(k))

    def checkpoints(self) -> List[dict]:
        """The checkpoints: ``time_s``, ``bytes`` and layout ``version`` of each."""
        return self._log.checkpoints()
