"""``[[particles.insert]]`` as an activity: grains added during the run (issue 20 item 5).

One :class:`Insertion` runs every insertion table of a case
(:class:`fvdem.case.sections.Insert`; the placing and the sizes are
:mod:`fvdem.particles.insert`). At each insertion time of table k (a
:class:`~fvdem.run.activities.schedules.TimeInterval` of its ``every``, exact on the
step counter) it places the grains owed, appends them to the particles, the DEM engine
and the reinsertion counts, and writes one row per grain to
``postProcessing/inserted.csv`` (time s, id, insert, x, y m, vx, vy m/s, diameter m)
through the project's series writer (atomic appends, cut back on a resume or a blow-up
rewind). Its state, the count placed of each table, is in every checkpoint and snapshot
(:meth:`checkpoint_state`), so a resumed run places the same grains at the same places
as the uninterrupted one; the first shortfall of a table (a full box) is a warning in the
log; ``sim.activities["insert"].total`` is the count placed and ``.last_owed`` the count
owed but not placed at its last call.
"""

from __future__ import annotations

import math

import numpy as np

from fvdem.particles import insert as ins
from fvdem.run.activities.schedules import AnyOf, TimeInterval
from fvdem.run.activities.writers import CSVActivity, check_resumed_series, open_series

__all__ = ["INSERT_UNITS", "Insertion", "insert_activities"]

INSERT_UNITS = {"time": "s", "id": "1", "insert": "1", "x": "m", "y": "m", "vx": "m/s",
                "vy": "m/s", "diameter": "m"}


class Insertion(CSVActivity):
    """Every ``[[particles.insert]]`` table of the case of ``sim`` (module docstring)."""

    name = "insert"
    increasing = False  # the grains of one insertion share its time
    order = 5  # after the blow-up check (0), before the writers (10): outputs see them

    def __init__(self, sim):
        case = sim.case
        self.specs = list(case.inserts)
        self.every = [s.every if s.every is not None else 1.0 / s.rate for s in self.specs]
        self.scheds = [TimeInterval(e) for e in self.every]
        super().__init__(None, AnyOf(*self.scheds))
        self.seed = int(case.seed)
        self.n0 = len(case.initial["radius"])  # ids of inserted grains start here
        self.dspecs = [ins.spec_diameter(s, case.particles.diameter) for s in self.specs]
        rmin = ins.insert_radii(self.specs, case.particles.diameter)[0::2]
        #: the most grains of the smallest size a box can hold (discs of area pi r^2)
        self.fit = [int(math.ceil((s.box[2] - s.box[0]) * (s.box[3] - s.box[1])
                                  / (math.pi * r * r))) for s, r in zip(self.specs, rmin)]
        self.path = case.path / "postProcessing" / "inserted.csv" if sim.write else None
        self.csv = None
        self.placed = [0] * len(self.specs)
        self.warned = [False] * len(self.specs)
        self.last_owed = 0

    # -- restarts -----------------------------------------------------------------
    def checkpoint_state(self) -> dict:
        return {"placed": np.array(self.placed, dtype=np.int64),
                "warned": np.array(self.warned, dtype=bool)}

    def restore_state(self, state) -> None:
        self.placed = [0] * len(self.specs)
        self.warned = [False] * len(self.specs)
        if state:
            self.placed = [int(v) for v in np.asarray(state["placed"]).ravel()]
            self.warned = [bool(v) for v in np.asarray(state["warned"]).ravel()]

    # -- files ----------------------------------------------------------------------
    def check_resume(self, sim):
        check_resumed_series(sim, self.path, INSERT_UNITS, INSERT_UNITS,
                             increasing=self.increasing)

    def start(self, sim):
        if self.path is not None:
            self.csv = open_series(sim, self.path, INSERT_UNITS, INSERT_UNITS,
                                   increasing=self.increasing)

    # -- the work ---------------------------------------------------------------------
    def owed(self, t) -> list[int]:
        """Grains each table owes by time ``t`` (s) and has not placed."""
        return [ins.target(s, t, s.end if s.end is not None else math.inf) - n
                for s, n in zip(self.specs, self.placed)]

    def __call__(self, sim):
        t = sim.time
        for k, s in enumerate(self.specs):
            if self.scheds[k].due(sim):
                self._event(sim, k, s, t)
        self.last_owed = sum(self.owed(t))

    def _event(self, sim, k, s, t):
        end = s.end if s.end is not None else math.inf
        want = ins.target(s, t, end) - self.placed[k]
        if want <= 0:
            return
        want = min(want, self.fit[k])  # more than the box can hold is never tried at once
        i0 = self.placed[k]
        d = ins.diameters(self.dspecs[k], self.seed, k, i0, i0 + want)
        p = sim.particles
        pos = ins.place(s.box, 0.5 * d, ins.place_rng(self.seed, k, sim.step_count),
                        p.position, p.radius)
        m = len(pos)
        if m < want and not self.warned[k]:
            self.warned[k] = True
            sim.note("warning", f"particles.insert[{k}]: at t = {sim.output_time:g} s only "
                     f"{m} of the {want} grains owed found a free place in box "
                     f"{list(s.box)!r} m (the box is full): the rest wait for the next "
                     "insertion times, and the count falls behind rate x time")
        if m == 0:
            return
        K = len(self.specs)
        ids = self.n0 + K * np.arange(i0, i0 + m, dtype=np.int64) + k
        vel = np.tile(np.asarray(s.velocity, float), (m, 1))
        first = p.n
        ins.grow(sim, pos, vel, 0.5 * d[:m], ids)
        sim.fluid.on_insert(first, sim.particles)  # the gas model's per-grain state grows
        self.placed[k] += m
        if self.csv is not None:
            ot = sim.output_time
            for q in range(m):
                self.csv.append(dict(time=ot, id=int(ids[q]), insert=k, x=pos[q, 0],
                                     y=pos[q, 1], vx=vel[q, 0], vy=vel[q, 1], diameter=d[q]))

    @property
    def total(self) -> int:
        """Grains placed by every table since the run began."""
        return int(sum(self.placed))


def insert_activities(sim) -> list:
    """The :class:`Insertion` of the case of ``sim``, if it has ``[[particles.insert]]``."""
    return [Insertion(sim)] if getattr(sim.case, "inserts", None) else []
