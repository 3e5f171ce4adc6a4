"""Simulation: the time loop of a case (docs/architecture.md "Public API" and "The run loop").

One DEM step of ``dt`` at a time (:mod:`fvdem.particles.engine`); every
``time.fluid_every`` steps the gas model advances by ``fluid_every * dt`` and its force
on each grain is held over the next sub-steps (docs/architecture.md, coupling); grains that reach
a reinsertion top re-enter at the bottom (seed 3.4, :mod:`fvdem.particles.reinsert`).
After each step the activities whose schedule is due run (:mod:`fvdem.run.activities`):
outputs, checkpoints, blow-up check, log, probes, stop conditions, user callbacks.
``run()`` after ``Simulation(case, resume=True)`` continues bit for bit from the newest
good checkpoint. A run that writes holds the case lock, refuses to start beside an
earlier run's outputs unless ``overwrite=True``, and turns Ctrl-C, SIGTERM and SIGUSR1
into a checkpoint and :class:`~fvdem.errors.Interrupted` (:mod:`fvdem.run.activities.guard`,
docs/reliability.md).
"""

from __future__ import annotations

import itertools
import logging
import math
import time as _time

import numpy as np

from fvdem.run.activities import Callback, case_activities, headline
from fvdem.run.activities.base import check_activity
from fvdem.run.activities.blowup import blowup_message, health
from fvdem.run.activities.guard import RunGuard, check_arguments, check_steps
from fvdem.run.activities.plan import Plan
from fvdem.run.activities.resume import case_time, resume_command
from fvdem.errors import Interrupted, OutputError, StabilityError
from fvdem.models.base import get_model
from fvdem.io.casedir import write_resolved
from fvdem.particles.contact import ContactLaw
from fvdem.particles.engine import DEMEngine
from fvdem.particles.outlet import Outlet
from fvdem.particles.reinsert import Reinserter
from fvdem.particles.set import ParticleSet

_EMPTY = np.zeros(0, dtype=np.int64)  # no grain

__all__ = ["Interrupted", "Simulation"]

_RUNS = itertools.count(1)  # names the Simulations' loggers


class Simulation:
    """A case being run.

    Parameters
    ----------
    case : fvdem.Case (from :func:`fvdem.load_case`)
    resume : bool, continue from the newest good checkpoint in ``case.path / "checkpoints"``
        (with ``write``, the case lock is taken now and held until :meth:`run` ends)
    progress : True (a progress bar on a terminal, else the log lines on stdout),
        ``"bar"``, ``"lines"`` or False (nothing on screen)
    write : bool, write outputs, checkpoints and log.fvdem during :meth:`run`
    command : list of str, the command line for the log banner (default: ``sys.argv``)
    overwrite : bool, let :meth:`run` delete an earlier run's outputs (``RUN_OUTPUTS``);
        without it, run() on a case with outputs raises ``OutputsExistError``
    changed : bool, with ``resume``: continue from the checkpoint although the case's
        physics changed (e.g. a smaller ``time.dt`` after a blow-up); logged, and no
        longer an exact continuation (:mod:`fvdem.run.activities.resume`)
    """

    def __init__(self, case, resume=False, progress=False, write=True, command=None,
                 overwrite=False, changed=False):
        from fvdem.case.load import Case
        if not isinstance(case, Case):
            raise TypeError(f"Simulation(case): case must be a fvdem.Case from "
                            f"fvdem.load_case(...), got {type(case).__name__}")
        resume, write, overwrite, changed = check_arguments(progress, resume, write, command,
                                                            overwrite, changed)
        self.case = case
        init, c, d = case.initial, case.contact, case.domain
        self.particles = ParticleSet(init["position"], init["velocity"], init["radius"],
                                     case.particles.density, init["fixed"],
                                     angular_velocity=init.get("angular_velocity"))
        self.law = ContactLaw.from_section(c)
        x0, y0 = d.origin
        self.bounds = (x0, x0 + d.size[0], y0, y0 + d.size[1])
        specs = getattr(d.boundaries, "specs", None)  # fvdem.case.boundaries.SideSpec per side
        self.sides = {s: specs[s] if specs else getattr(d.boundaries, s)
                      for s in ("left", "right", "bottom", "top")}
        self.engine = DEMEngine(self.particles, self.bounds, self.sides, self.law, d.gravity,
                                case.time.integrator, c.edge_correction)
        if getattr(case, "inserts", None):  # [[particles.insert]]: cells for its grains
            from fvdem.particles.insert import insert_radii
            self.engine.reserve(float(insert_radii(case.inserts, case.particles.diameter).max()))
        self.fluid = get_model(case.fluid.model)(case, self.particles)
        self._gas = self.fluid.name != "none"
        self.rng = np.random.default_rng([case.seed, 1])
        self.reinserter = Reinserter(self.particles, self.bounds, self.engine.per_x, self.rng)
        self.outlet = Outlet()  # grains leaving through "outlet" sides (postProcessing/outlet.csv)
        self.dt = float(case.time.dt)
        self.fluid_every = case.time.fluid_every
        self.step_count = 0
        self.progress, self.write, self.command = progress, write, command
        self.overwrite = overwrite
        self.fresh = True  # the next run() starts new outputs
        self.fluid_view = self.fluid  # what outputs read of the gas (activities.gasview)
        self.notes = []  # (level, message) for log.fvdem, written when it opens
        self.resumed_from = None  # the checkpoint a resume started from (activities.resume)
        self.resumed_series = None  # its CSV series' state, what the writers check against
        if getattr(case.particles, "state", None):  # fvdem new --from --at: the source's gas
            from fvdem.io.state import apply_gas_state
            line = apply_gas_state(self.fluid, case, self.particles)
            if line:
                self.notes.append(("info", line))
        self.running = False  # inside the loop of run()
        self.stop_reason = None
        self.timers = {"dem": 0.0, "gas": 0.0, "output": 0.0}  # cumulative wall s
        self.wall_s, self._steps_run = 0.0, 0
        self._started = self._in_call = False
        self._interrupt = 0  # the signal that asked the run to stop
        self._guard = RunGuard(self)
        # a logger of its own, outside logging's registry: never shared with an earlier
        # Simulation (whose id() this one may reuse) nor given handlers by others, and
        # collected with it; messages go to log.fvdem (and stdout), errors are raised
        self.log = logging.Logger(f"fvdem.run.{next(_RUNS)}", logging.INFO)
        self.log.propagate = False
        self.log.addHandler(logging.NullHandler())
        self.activities, self._plan = {}, None
        for a in case_activities(self):
            self.add_activity(a)
        if resume:
            self._guard.resume(changed)
            self._started, self.fresh = True, False

    # -- public state --------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time, s (step count x dt, so it never drifts)."""
        return self.step_count * self.dt

    @property
    def output_time(self) -> float:
        """The time written to outputs, s: step x dt without float noise (12 digits)."""
        return float(f"{self.step_count * self.dt:.12g}")

    @property
    def end_time(self) -> float:
        """``time.end``, s."""
        return float(self.case.time.end)

    @property
    def n_end(self) -> int:
        """The step at which :meth:`run` ends (the first at or after ``time.end``)."""
        return max(int(math.ceil(self.case.time.end / self.dt - 1e-9)), 1)

    @property
    def reinsertions(self) -> int:
        """Reinsertions since the run began (seed 3.4)."""
        return self.reinserter.total

    # -- activities ------------------------------------------------------------
    def add_activity(self, activity):
        """Add an activity (:class:`fvdem.run.activities.Activity`); its name must be new."""
        self.activities[check_activity(activity, self.activities)] = activity
        self._plan = None
        return activity

    def add_callback(self, name, func, schedule):
        """Call ``func(sim)`` on ``schedule`` (e.g. ``TimeInterval(0.01)``) during run()."""
        return self.add_activity(Callback(name, func, schedule))

    def stop(self, reason: str) -> None:
        """End :meth:`run` after the current step (outputs and a checkpoint are written)."""
        if self.stop_reason is None:
            self.stop_reason = str(reason)

    def note(self, level: str, message: str) -> None:
        """A message for ``log.fvdem`` (``level`` "info" or "warning"); a warning is also
        issued as a :class:`~fvdem.errors.FvdemWarning` (``fvdem run`` prints it)."""
        self._guard.note(level, message)

    def close(self) -> None:
        """Let go of the case lock (held from ``Simulation(case, resume=True)`` until
        :meth:`run` ends; for a resumed simulation that is inspected and not run)."""
        self._guard.release()

    def summary(self) -> dict:
        """Headline numbers: time, steps, wall_s, ns_per_particle_step, reinsertions,
        stop_reason, and the last value of every CSV series column as ``series.column``."""
        return headline(self)

    # -- stepping --------------------------------------------------------------
    def _start(self):
        if not self._started:
            self.engine.start(self.dt)
            self._started = True

    def _advance(self, want_stats):
        """One DEM step (with the gas step when due), timed as "gas" and "dem"."""
        p = self.particles
        t0 = _time.perf_counter()
        if self._gas and self.step_count % self.fluid_every == 0:
            self.fluid.advance(p, self.dt * self.fluid_every, self.time)
            p.fluid_force[...] = self.fluid.grain_forces(p)
            self.fluid_view = self.fluid
            t1 = _time.perf_counter()
            self.timers["gas"] += t1 - t0
            t0 = t1
        out = self.engine.step(self.dt, want_stats)
        self.step_count += 1
        gone = _EMPTY
        if out.size:
            codes = self.engine.flags[out]
            if (codes == 2).any():  # an outlet's grains: removed below
                gone, out = out[codes == 2], out[codes == 1]
        if out.size:
            old = self.reinserter(out, self.time)
            self.engine.reset_contacts(out)  # their tangential springs and torque; new list
            self.fluid.on_reinsert(out, old, p)
        if gone.size:
            keep = self.outlet.leave(p, gone, self.output_time)
            self.fluid.on_remove(keep, p)
            self.engine.remove(keep)
            self.reinserter.remove(keep)
        self.timers["dem"] += _time.perf_counter() - t0

    def step(self, n: int = 1):
        """Advance ``n`` DEM steps (no activities; blow-ups are still detected)."""
        check_steps(n, self.running)
        self._start()
        ce = self.case.time.check_every
        with self.engine.pinned():
            for _ in range(int(n)):
                check = (self.step_count + 1) % ce == 0
                self._advance(check)
                what = health(self) if check else None
                if what is not None:
                    msg = blowup_message(self, what)
                    self.log.error(msg)
                    raise StabilityError(msg)
        return self

    # -- the run -----------------------------------------------------------------
    def _call(self, a):
        outer = not self._in_call
        t0, self._in_call = _time.perf_counter(), True
        try:
            a(self)
        finally:
            self._in_call = not outer
            a.last_step = self.step_count
            getattr(a.schedule, "fired", lambda _: None)(self)
            if outer:
                self.timers["output"] += _time.perf_counter() - t0

    def finalize(self):
        """Run every ``at_end`` activity that has not run at this step (the end of a run)."""
        for a in sorted(self.activities.values(), key=lambda a: a.order):
            if a.at_end and a.last_step != self.step_count:
                self._call(a)

    def run(self):
        """Run to ``time.end`` (or a stop) with the case's activities and the user's.

        With ``write`` it holds the case lock and refuses an earlier run's outputs unless
        ``overwrite``; SIGINT, SIGTERM, SIGUSR1 write a checkpoint and raise
        :class:`~fvdem.errors.Interrupted`; an OS failure is an ``OutputError``."""
        if self.running:
            raise RuntimeError("run() inside run() (from an activity or callback)")
        self._start()
        self.stop_reason, self._interrupt, self._plan = None, 0, None
        acts = sorted(self.activities.values(), key=lambda a: a.order)
        for a in acts if not self.fresh else ():  # the outputs of this step exist already
            a.last_step = self.step_count if a.last_step is None else a.last_step
        try:
            self._guard.begin()  # lock, temporaries, earlier outputs, case.resolved.toml
        except (OSError, OutputError) as exc:  # e.g. a read-only case: the command that works
            raise self._guard.output_failure(exc) from exc
        started, error = [], None
        self._guard.catch_signals()
        t0, s0 = _time.perf_counter(), self.step_count
        try:
            for a in acts if not self.fresh else ():  # damaged rows: refused before any cut
                getattr(a, "check_resume", lambda _: None)(self)
            for a in acts:
                a.start(self)
                started.append(a)
            for a in acts:
                getattr(a.schedule, "reset", lambda _: None)(self)
            for a in acts:
                if getattr(a, "at_start", lambda _: False)(self):
                    self._call(a)
            self.fresh, self.running = False, True
            self._loop()
            if self.stop_reason is None:
                end = case_time(self.case, self.end_time)  # in tau too for darcy units
                self.stop_reason = (f"reached time.end = {end}"
                                    if self.step_count <= self.n_end else
                                    f"already past time.end = {end} "
                                    "(a resumed run is not shortened)")
            self.finalize()
        except (OSError, OutputError) as exc:
            error = self._guard.output_failure(exc)
            raise error from exc
        except BaseException as exc:
            error = exc
            raise
        finally:
            self.running = False
            self._guard.restore_signals()
            self.wall_s += _time.perf_counter() - t0
            self._steps_run += self.step_count - s0
            try:
                self._guard.finish(started, error)  # log the error, finish activities
            finally:
                self._guard.release()
        return self

    def _loop(self):
        with self.engine.pinned():
            self._steps()

    def _steps(self):
        n_end, plan = self.n_end, None
        while self.step_count < n_end and self.stop_reason is None:
            if self._interrupt:  # a signal: checkpoint this step, raise Interrupted
                self._guard.stop_on_signal()
            if plan is None or self._plan is None:  # the first step, or activities added
                plan = self._plan = Plan(self, sorted(self.activities.values(),
                                                      key=lambda a: a.order))
            nxt = self.step_count + 1
            stats = nxt == n_end or ((nxt >= plan.stats_wake or plan.every_stats is not None)
                                     and plan.stats_due(self, nxt))
            self._advance(stats)
            if nxt >= plan.wake or plan.every_step is not None:
                due = plan.due(self, nxt)
                if due:
                    with self.engine.released():  # activities see the caller's threads
                        for a in due:
                            self._call(a)

    def resume_command(self) -> str:
        """The shell command that continues this run (its ``--set`` overrides included)."""
        return resume_command(self.case)

    def write_resolved(self):
        """Write ``case.resolved.toml`` next to case.toml (every default explicit)."""
        write_resolved(self.case)
