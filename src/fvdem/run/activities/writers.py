"""Writers: VTK pieces for ParaView, CSV time series, the reinsertion log.

Each writer follows the resume protocol of :mod:`fvdem.io`: a fresh run starts new
files; a resumed run opens them for appending and first cuts them back to the
checkpoint time (``sim.output_time``), so a resumed run writes byte-identical files
to an uninterrupted one. Times written are ``sim.output_time`` (step x dt without
float noise: 0.06, not 0.060000000000000005).
"""

from __future__ import annotations

from fvdem.io.run_output import REINSERT_UNITS, particle_arrays
from fvdem.io.series import CSVSeries, check_series, resume_series
from fvdem.io.vtk import VTKSeries
from fvdem.run.activities.base import Activity

__all__ = ["CSVActivity", "ReinsertionLog", "SeriesWriter", "VTKWriter", "open_series",
           "series_key", "series_records"]


def series_key(sim, path) -> str:
    """The name of a series file in a checkpoint's ``meta["series"]``: relative to the case."""
    try:
        return path.relative_to(sim.case.path).as_posix()
    except ValueError:
        return str(path)


def series_records(sim) -> dict:
    """``{file: CSVSeries.record()}`` of every CSV series the activities of ``sim`` write
    (stored in a checkpoint, checked on resume: rows up to a checkpoint are results)."""
    out = {}
    for a in sim.activities.values():
        csv = getattr(a, "csv", None)
        if isinstance(csv, CSVSeries):
            out[series_key(sim, csv.path)] = csv.record()
    return out


def _expect(sim, path):
    return (sim.resumed_series or {}).get(series_key(sim, path))


def open_series(sim, path, columns, units, increasing=True) -> CSVSeries:
    """A writer's CSV series: new for a fresh run; for a resumed one checked against what
    the checkpoint recorded of it, then cut back to the checkpoint."""
    if sim.fresh:
        return CSVSeries(path, columns, fresh=True, units=units)
    return resume_series(path, columns, sim.output_time, expect=_expect(sim, path),
                         units=units, increasing=increasing)


def check_resumed_series(sim, path, columns, units, increasing=True) -> None:
    """Before any writer of a resumed run cuts its files: the rows of ``path`` up to the
    checkpoint are intact and the recorded ones (:func:`fvdem.io.series.check_series`)."""
    if not sim.fresh and path is not None:
        check_series(path, columns, sim.output_time, _expect(sim, path), units, increasing)


class VTKWriter(Activity):
    """``VTK/particles.pvd`` (+ ``VTK/fluid.pvd`` for a gas model with a mesh)."""

    name = "vtk"
    order = 10
    at_end = True

    def at_start(self, sim):
        return sim.fresh

    def start(self, sim):
        vdir = sim.case.path / "VTK"
        prec = sim.case.output.precision
        self.series = {"particles": VTKSeries(vdir, "particles", fresh=sim.fresh,
                                              precision=prec)}
        if sim.fluid.grid is not None:
            self.series["fluid"] = VTKSeries(vdir, "fluid", fresh=sim.fresh, precision=prec)
        if not sim.fresh:
            for s in self.series.values():
                if s.rebuilt:  # a lost, cut or stale .pvd: rebuilt from the pieces
                    sim.note("warning", s.rebuilt)
            self.rewind(sim, sim.output_time)

    def __call__(self, sim):
        t, p = sim.output_time, sim.particles
        self.series["particles"].write_particles(t, p.position, particle_arrays(p))
        if "fluid" in self.series:
            gas = sim.fluid_view  # exact across a resume
            self.series["fluid"].write_fluid(t, sim.fluid.grid, gas.cell_data(),
                                             units=sim.fluid.UNITS)

    def rewind(self, sim, time):
        for s in self.series.values():
            s.truncate_after(time)


class CSVActivity(Activity):
    """An activity that writes one CSV series, ``self.csv`` (None while nothing is
    written): flushed, cut back after a time on a rewind, and closed at the end.
    ``increasing``: the series' times strictly increase; False for event logs, whose
    rows of one event share its time (the file is opened and rewound alike)."""

    csv = None
    increasing = True

    def flush(self, fsync=False):
        if self.csv is not None:
            self.csv.flush(fsync=fsync)

    def rewind(self, sim, time):
        if self.csv is not None:
            self.csv.truncate_after(time, increasing=self.increasing)

    def finish(self, sim):
        if self.csv is not None:
            self.csv.close()


class SeriesWriter(CSVActivity):
    """A CSV time series ``postProcessing/<name>.csv`` of rows ``row(sim) -> dict``.

    Parameters
    ----------
    name : str, the series (``"dem"``, ``"fluid"``, ``"probes"``)
    units : dict column -> unit, in column order (the first column is ``time``)
    row : callable ``row(sim) -> dict`` with exactly these columns
    schedule : Schedule
    path : Path or None; None keeps the rows in memory only (``write=False``): the last
        row still feeds :meth:`fvdem.Simulation.summary` and the stop conditions
    needs_stats : bool, the row reads the contact statistics

    Attributes
    ----------
    last : dict or None, the newest row
    listeners : list of ``f(row)``, called with every new row (stop conditions)
    """

    order = 10
    at_end = True

    def __init__(self, name, units, row, schedule, path=None, needs_stats=False):
        super().__init__(name, schedule)
        self.units = dict(units)
        self.columns = list(self.units)
        self.row = row
        self.path = path
        self.needs_stats = bool(needs_stats)
        self.last = None
        self.listeners = []
        self.csv = None

    def at_start(self, sim):
        return sim.fresh

    def check_resume(self, sim):
        check_resumed_series(sim, self.path, self.columns, self.units)

    def start(self, sim):
        if self.path is not None:
            self.csv = open_series(sim, self.path, self.columns, self.units)

    def __call__(self, sim):
        row = self.row(sim)
        if self.csv is not None:
            self.csv.append(row)
        self.last = row
        for f in self.listeners:
            f(row)

    def history(self) -> dict[str, list]:
        """Every row written so far, ``{column: [values]}`` (empty without a file)."""
        if self.csv is None:
            return {c: [] for c in self.columns}
        return self.csv.read()


class EventLog(CSVActivity):
    """A CSV of events (one row each) fed by a listener list of the simulation: the
    subclass names its ``units`` (columns), its ``source`` (the attribute of the
    simulation that holds ``listeners``) and turns one event into rows (``_event``)."""

    name = "events"
    order = 10
    units: dict = {}
    source = ""
    increasing = False  # several grains of one event share its time

    def __init__(self, path):
        super().__init__()
        self.path = path
        self.csv = None

    def check_resume(self, sim):
        check_resumed_series(sim, self.path, self.units, self.units,
                             increasing=self.increasing)

    def start(self, sim):
        # several grains of one event share its time: times need only not decrease
        self.csv = open_series(sim, self.path, self.units, self.units,
                               increasing=self.increasing)
        self._sim = sim
        getattr(sim, self.source).listeners.append(self._event)

    def finish(self, sim):
        listeners = getattr(sim, self.source).listeners
        if self._event in listeners:
            listeners.remove(self._event)
        super().finish(sim)


class ReinsertionLog(EventLog):
    """``postProcessing/reinsertions.csv``: one row per reinsertion event (seed 3.4)."""

    name = "reinsertions"
    units = REINSERT_UNITS
    source = "reinserter"

    def _event(self, time, idx, old, new):
        ids = self._sim.particles.id[idx]
        t = self._sim.output_time
        for k, i in enumerate(ids):
            self.csv.append(dict(time=t, id=int(i), x_out=old[k, 0], y_out=old[k, 1],
                                 x_in=new[k, 0], y_in=new[k, 1]))
