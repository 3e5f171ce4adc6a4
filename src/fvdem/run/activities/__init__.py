"""Scheduled activities of a run (docs/architecture.md "The run loop"; docs/running.md).

:meth:`fvdem.Simulation.run` advances the model one step at a time and calls each
activity whose schedule is due: the VTK writer, the CSV series (``dem``, ``fluid``,
``probes``), the reinsertion log, the checkpointer, the blow-up check, the log reporter,
the progress bar, the stop conditions of ``[[time.stop]]``, and whatever a user adds
(:meth:`~fvdem.Simulation.add_activity`, :meth:`~fvdem.Simulation.add_callback`).
:func:`case_activities` builds the ones a case asks for.
"""

from __future__ import annotations

import sys

from fvdem.io.run_output import DEM_UNITS, dem_row, fluid_row, fluid_units
from fvdem.run.activities.base import Activity, Callback
from fvdem.run.activities.blowup import BlowUpCheck
from fvdem.run.activities.checkpointer import Checkpointer
from fvdem.run.activities.probes import probe_columns, probe_row
from fvdem.run.activities.reporter import LogReporter, ProgressBar
from fvdem.run.activities.schedules import (AnyOf, IterationInterval, Never, Schedule,
                                            SpecifiedTimes, TimeInterval,
                        WallTimeInterval)
from fvdem.run.activities.stop import ColumnStop, ReinsertionStop, SteadyStop, stop_from_case
from fvdem.run.activities.writers import ReinsertionLog, SeriesWriter, VTKWriter

__all__ = ["Activity", "AnyOf", "BlowUpCheck", "Callback", "Checkpointer", "ColumnStop",
           "IterationInterval", "LogReporter", "Never", "ProgressBar", "ReinsertionLog",
           "ReinsertionStop", "Schedule", "SeriesWriter", "SpecifiedTimes", "SteadyStop",
           "TimeInterval", "VTKWriter", "WallTimeInterval", "case_activities", "headline",
           "screen_mode"]


def screen_mode(progress) -> tuple[bool, bool]:
    """(progress bar, log lines on stdout) for ``Simulation(progress=...)``.

    ``True``: a bar when stderr is a terminal, else the log lines on stdout (a batch
    job's output, no ``\\r`` frames); ``"bar"``, ``"lines"``; ``False``: nothing.
    """
    if progress is True:
        tty = sys.stderr.isatty()
        return tty, not tty
    if progress in (False, None):
        return False, False
    if progress in ("bar", "lines"):
        return progress == "bar", progress == "lines"
    raise ValueError(f"progress must be True, False, 'bar' or 'lines', got {progress!r}")


def case_activities(sim) -> list[Activity]:
    """The activities the case of ``sim`` asks for (writers only when ``sim.write``)."""
    case, o, t = sim.case, sim.case.output, sim.case.time
    pp = case.path / "postProcessing"
    write = sim.write
    series = TimeInterval(o.series_interval)
    out = []
    if write and o.vtk:
        out.append(VTKWriter(schedule=TimeInterval(o.interval)))
    out.append(SeriesWriter("dem", DEM_UNITS, dem_row, series, pp / "dem.csv" if write else None,
                            needs_stats=True))
    diag = sim.fluid.diagnostics()
    if diag:
        out.append(SeriesWriter("fluid", fluid_units(sim.fluid, diag), fluid_row, series,
                                pp / "fluid.csv" if write else None))
    if case.probes:
        probes = list(case.probes)
        out.append(SeriesWriter("probes", probe_columns(probes),
                                lambda s: probe_row(s, probes), series,
                                pp / "probes.csv" if write else None))
    if write:
        out.append(ReinsertionLog(pp / "reinsertions.csv"))
        from fvdem.run.activities.outlet import OutletLog, has_outlet
        if has_outlet(sim.sides):
            out.append(OutletLog(pp / "outlet.csv"))
        out.append(Checkpointer(TimeInterval(o.checkpoint_interval), o.checkpoint_keep))
    # the check runs every check_every steps and before anything is written
    out.append(BlowUpCheck(AnyOf(IterationInterval(t.check_every),
                                 *[a.schedule for a in out])))
    from fvdem.run.activities.insert import insert_activities
    out += insert_activities(sim)  # [[particles.insert]] (runs before the writers: order 5)
    out += [stop_from_case(s, k) for k, s in enumerate(case.stops)]
    from fvdem.run.activities.averages import average_activities
    out += average_activities(sim)  # [[output.average]]: sums checkpointed, VTK when written
    bar, echo = screen_mode(sim.progress)
    if write or echo:
        out.append(LogReporter(WallTimeInterval(o.log_interval), to_file=write, echo=echo))
    if bar:
        out.append(ProgressBar(schedule=WallTimeInterval(0.5)))
    return out


def headline(sim) -> dict:
    """:meth:`fvdem.Simulation.summary`: time, steps, wall_s, ns_per_particle_step,
    reinsertions, stop_reason, then the last value of every series column ``series.column``."""
    import math
    n = sim._steps_run * sim.particles.n
    out = {"time": sim.time, "steps": sim.step_count, "wall_s": sim.wall_s,
           "ns_per_particle_step": 1e9 * sim.wall_s / n if n else math.nan,
           "reinsertions": sim.reinserter.total, "outlets": sim.outlet.total,
           "stop_reason": sim.stop_reason or ""}
    for name, a in sim.activities.items():
        if hasattr(a, "columns") and hasattr(a, "row"):
            row = a.last if a.last is not None else a.row(sim)
            out.update({f"{name}.{c}": row[c] for c in a.columns if c != "time"})
    return out
