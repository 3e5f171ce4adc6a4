"""A case's outputs back in Python: :func:`fvdem.read` (docs/output.md).

``fvdem.read(case_dir)`` returns a :class:`Results` that reads, on demand, what a
run wrote: the VTK series through their ``.pvd`` indexes (``VTK/particles.pvd``
grains, ``VTK/fluid.pvd`` gas mesh) and the CSV series of ``postProcessing/``.
Arrays come back as the simulation held them: grain arrays (N,) or (N, 2), gas
fields (nx, ny) or (nx, ny, 2) indexed ``[i, j]`` with i along x (docs/architecture.md
conventions), node fields (nx + 1, ny + 1); float64 bit for bit, or rounded to
float32 when the case wrote ``[output] precision = "float32"``.

It works on a running case: the indexes are rewritten atomically after each
piece, so they list only complete pieces; they are re-read whenever they change
on disk, and a piece that disappears between the index and the read (a run
restarted fresh) is looked up again once before an error is raised. A CSV row
still being written (no final newline) is left out. Damaged files are one line
(:mod:`fvdem.io.readfiles`): a :class:`~fvdem.errors.OutputError` naming the file and
line, or, for an unreadable or missing ``.pvd``, the series read from the pieces' own times; what
is not there (no output yet, no such series) is a :class:`~fvdem.errors.CaseError`.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from fvdem.errors import CaseError, OutputError
from fvdem.grid.mesh import StaggeredGrid
from fvdem.io.readfiles import (PARSE_ERRORS, output_index, pieces_of, read_config, read_index,
                        series_text)
from fvdem.io.vtk import KNOWN_UNITS, read_piece

__all__ = ["Results", "fluid_piece", "particles_piece", "read", "split_unit"]

_UNIT = re.compile(r"^(.*?)\s*\[([^\[\]]*)\]$")


def split_unit(header: str) -> tuple[str, str]:
    """``"time [s]"`` -> ``("time", "s")``; a bare name gets the unit ``""``."""
    m = _UNIT.match(header.strip())
    return (m.group(1), m.group(2)) if m else (header.strip(), "")


def read(case_dir) -> Results:
    """The outputs of a finished or running case directory.

    Parameters
    ----------
    case_dir : str or Path
        A case directory (``case.toml``, ``VTK/``, ``postProcessing/``).

    Returns
    -------
    Results

    Examples
    --------
    >>> r = fvdem.read("cases/settling-box")  # doctest: +SKIP
    >>> r.times[-1], r.particles(-1)["position"].shape  # doctest: +SKIP
    (0.6, (1981, 2))
    """
    return Results(case_dir)


class Results:
    """Outputs of one case directory, read on demand (see :func:`read`).

    Attributes
    ----------
    path : Path
        The case directory.
    """

    def __init__(self, case_dir):
        self.path = Path(case_dir)
        if not self.path.is_dir():
            raise CaseError(f"{self.path}: no such case directory")
        self._indexes: dict[str, tuple[tuple, list]] = {}

    def __repr__(self) -> str:
        return f"Results({str(self.path)!r}: {len(self.times)} outputs, series {self.series_names})"

    # -- the VTK series -------------------------------------------------------------
    def _index(self, name: str) -> list[tuple[float, Path]]:
        """(time, piece) of ``VTK/<name>.pvd``, re-read when the file changed; [] if none
        (a missing index beside its pieces is rebuilt from them, with a warning)."""
        pvd = self.path / "VTK" / f"{name}.pvd"
        try:
            st = pvd.stat()
            key = (st.st_mtime_ns, st.st_size, st.st_ino)
        except (FileNotFoundError, NotADirectoryError):
            pieces = pieces_of(pvd.parent, name) if pvd.parent.is_dir() else []
            if not pieces:
                return []
            key = ("missing", pvd.parent.stat().st_mtime_ns, tuple(p.name for p in pieces))
        cached = self._indexes.get(name)
        if cached is None or cached[0] != key:
            entries = [(t, pvd.parent / f) for t, f in read_index(pvd, name)]
            self._indexes[name] = cached = (key, entries)
        return cached[1]

    @property
    def times(self) -> np.ndarray:
        """Output times, s: those at which every VTK series of the case has a piece."""
        series = [[t for t, _ in self._index(n)] for n in ("particles", "fluid")]
        series = [s for s in series if s]
        if not series:
            return np.array([], dtype=float)
        common = set(series[0]).intersection(*series[1:])
        return np.array(sorted(common), dtype=float)

    def index(self, time: float) -> int:
        """The output ``k`` whose time is nearest ``time`` (s); a time beyond the outputs
        gives the first or last (clipped first: 1e300 - t rounds to one float for all t)."""
        if not np.isfinite(time):
            raise ValueError(f"index(time): time must be a finite number in s, got {time!r}")
        t = self.times
        if t.size == 0:
            raise CaseError(f"{self.path}: no VTK output yet (VTK/*.pvd)")
        time = min(max(float(time), float(t[0])), float(t[-1]))
        return int(np.argmin(np.abs(t - time)))

    def _piece(self, name: str, k: int) -> dict:
        """Read the piece of series ``name`` at output ``k`` (retried once if it vanished)."""
        k = output_index(k)
        for attempt in (0, 1):
            times = self.times
            if not -len(times) <= k < len(times):
                raise IndexError(f"{self.path}: output {k} out of range ({len(times)} outputs)")
            t = times[k]
            entries = dict(self._index(name))
            if not entries:
                raise CaseError(f"{self.path}: no VTK/{name}.pvd (a case without a gas model "
                                "writes no gas output)" if name == "fluid" else
                                f"{self.path}: no VTK/{name}.pvd")
            if t not in entries:
                raise CaseError(f"{self.path}: VTK/{name}.pvd has no piece at t = {t!r} s "
                                "(this case writes no such output)")
            try:
                return read_piece(entries[t])
            except PARSE_ERRORS as exc:
                raise OutputError(entries[t], f"not a readable VTK XML piece ({exc})") from None
            except FileNotFoundError:
                if attempt:
                    raise OutputError(entries[t], f"listed in VTK/{name}.pvd but missing "
                                      "(was the run restarted?)") from None
                self._indexes.pop(name, None)
        raise AssertionError("unreachable")

    def particles(self, k: int) -> dict[str, np.ndarray]:
        """Grain arrays of output ``k`` (negative counts from the end); see
        :func:`particles_piece`."""
        return _particles(self._piece("particles", k))

    def fluid(self, k: int) -> dict[str, np.ndarray]:
        """Gas fields of output ``k``: cell fields (nx, ny) or (nx, ny, 2), node fields
        (nx + 1, ny + 1) or (nx + 1, ny + 1, 2), in SI (units: :meth:`units` ``("fluid")``).
        """
        return _fluid(self._piece("fluid", k))[0]

    @property
    def grid(self) -> StaggeredGrid | None:
        """The gas mesh (of the last gas output), or None for a case without gas output."""
        return _fluid(self._piece("fluid", -1))[1] if self._index("fluid") else None

    # -- [[output.average]] --------------------------------------------------------
    def average_times(self, name: str) -> np.ndarray:
        """Times (s) of the pieces of ``VTK/average_<name>.pvd`` (the window's end, or
        the end of a run that stopped inside it)."""
        return np.array([t for t, _ in self._index(f"average_{name}")], dtype=float)

    def average(self, name: str, k: int = -1) -> dict[str, np.ndarray]:
        """The fields of ``[[output.average]] name = "<name>"``, piece ``k`` (default the
        last): gas fields and ``grains_solid_fraction`` (nx, ny), ``grains_velocity``
        (nx, ny, 2) m/s, ``granular_temperature`` (nx, ny) m^2/s^2, ``samples``; the
        mesh is :meth:`average_grid`."""
        return self._average(name, k)[0]

    def average_grid(self, name: str, k: int = -1) -> StaggeredGrid:
        """The mesh of the averages ``name`` (the gas mesh, or the table's ``cells``)."""
        return self._average(name, k)[1]

    def _average(self, name, k):
        entries = self._index(f"average_{name}")
        if not entries:
            pvd = self.path / "VTK" / f"average_{name}.pvd"
            if pvd.is_file():  # written by an older fvdem for a window that got no sample
                raise CaseError(f"{pvd}: holds no average: its [[output.average]] window "
                                "got no sample during the run (fvdem now refuses such a "
                                "window at load)")
            raise CaseError(f"{self.path}: no VTK/average_{name}.pvd (an [[output.average]] "
                            "is written when its window ends)")
        k = output_index(k)
        if not -len(entries) <= k < len(entries):
            raise IndexError(f"{self.path}: average {name!r} piece {k} out of range "
                             f"({len(entries)} pieces)")
        path = entries[k][1]
        try:
            return _fluid(read_piece(path))
        except PARSE_ERRORS as exc:
            raise OutputError(path, f"not a readable VTK XML piece ({exc})") from None

    # -- CSV series -----------------------------------------------------------------
    @property
    def series_names(self) -> list[str]:
        """Names of the CSV series in ``postProcessing/`` (``dem``, ``fluid``, ``probes``...)."""
        return sorted(p.stem for p in (self.path / "postProcessing").glob("*.csv"))

    def series(self, name: str):
        """``postProcessing/<name>.csv`` as a :class:`pandas.DataFrame`.

        Column names are bare (``"time"``: a header ``time [s]`` loses its unit,
        which goes to ``df.attrs["units"]["time"] == "s"``; a header without a unit
        gets ``""``). Floats are parsed exactly (the CSV holds ``repr`` floats).
        """
        import pandas as pd
        path = self.path / "postProcessing" / f"{name}.csv"
        if not path.is_file():
            raise CaseError(f"{path}: no such series (series of this case: "
                            f"{', '.join(self.series_names) or 'none'})")
        text = series_text(path)
        if not text.strip():
            return pd.DataFrame()
        # pandas 3 parses floats exactly by default; pandas 2 needs the round-trip parser
        exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
        df = pd.read_csv(io.StringIO(text), **exact)
        names, units = zip(*(split_unit(c) for c in df.columns)) if len(df.columns) else ((), ())
        df.columns = list(names)
        df.attrs["units"] = dict(zip(names, units))
        return df

    def units(self, name: str) -> dict[str, str]:
        """Unit of every column of series ``name``, or of every array of ``"particles"`` /
        ``"fluid"`` (as stored in the pieces, else fvdem's known units; ``""`` if unknown)."""
        if name in ("particles", "fluid"):
            if not self._index(name):
                raise CaseError(f"{self.path}: no VTK/{name}.pvd")
            d = read_piece(self._index(name)[-1][1])
            out = {"position": "m"} if name == "particles" else {}
            for sec in ("PointData", "CellData"):
                for k, (_, unit) in d[sec].items():
                    out[k] = unit if unit is not None else KNOWN_UNITS.get(k, "")
            return out
        return dict(self.series(name).attrs.get("units", {}))

    @property
    def config(self) -> dict | None:
        """``case.resolved.toml`` (the case as run, SI) as a dict, or None before a run."""
        return read_config(self.path / "case.resolved.toml")


def particles_piece(path) -> dict[str, np.ndarray]:
    """Grain arrays of one ``particles_*.vtu``.

    Returns
    -------
    dict
        ``position`` (N, 2) m and every point array of the piece: ``radius``
        (N,) m, ``velocity`` (N, 2) m/s, ``force``, ``fluid_force`` (N, 2) N,
        ``id`` (N,), ``fixed`` (N,) bool, ...
    """
    return _particles(read_piece(path))


def fluid_piece(path) -> tuple[dict[str, np.ndarray], StaggeredGrid]:
    """Gas fields of one ``fluid_*.vti`` (or fvdem 0.1 ``.vtu``) and the mesh they live on."""
    return _fluid(read_piece(path))


def _particles(d: dict) -> dict:
    out = {"position": d["Points"]["Points"][0][:, :2]}
    for name, (a, _) in d["PointData"].items():
        out[name] = _planar(a)
    if "fixed" in out:
        out["fixed"] = out["fixed"].astype(bool)
    return out


def _fluid(d: dict) -> tuple[dict, StaggeredGrid]:
    nx, ny = _image_shape(d)
    out = {}
    for sec, (mx, my) in (("CellData", (nx, ny)), ("PointData", (nx + 1, ny + 1))):
        for name, (a, _) in d[sec].items():
            out[name] = _to_grid(_planar(a), mx, my, d["type"])
    if d["type"] == "ImageData":
        x0, y0, _ = (float(v) for v in d["dataset"]["Origin"].split())
        dx, dy, _ = (float(v) for v in d["dataset"]["Spacing"].split())
    else:
        pts = d["Points"]["Points"][0]
        x0, y0 = float(pts[:, 0].min()), float(pts[:, 1].min())
        dx, dy = (pts[:, 0].max() - x0) / nx, (pts[:, 1].max() - y0) / ny
    return out, StaggeredGrid(nx, ny, nx * dx, ny * dy, (x0, y0))


def _planar(a: np.ndarray) -> np.ndarray:
    """Drop the zero z-component fvdem pads 2-vectors with."""
    return a[:, :2] if a.ndim == 2 and a.shape[1] == 3 else a


def _image_shape(d: dict) -> tuple[int, int]:
    """(nx, ny) cells of a gas piece: an ImageData, or a quad .vtu of fvdem 0.1."""
    if d["type"] == "ImageData":
        e = [int(v) for v in d["dataset"]["WholeExtent"].split()]
        return e[1] - e[0], e[3] - e[2]
    pts = d["Points"]["Points"][0]
    return (np.unique(np.round(pts[:, 0], 12)).size - 1,
            np.unique(np.round(pts[:, 1], 12)).size - 1)


def _to_grid(a: np.ndarray, mx: int, my: int, kind: str) -> np.ndarray:
    """VTK order (x fastest for images; ``i * my + j`` for fvdem 0.1 quads) -> [i, j]."""
    if kind == "ImageData":
        return np.swapaxes(a.reshape((my, mx) + a.shape[1:]), 0, 1).copy()
    return a.reshape((mx, my) + a.shape[1:])
