"""DEM engine: neighbour list, contact and wall forces, integrators (seed chapter 3.1).

:class:`DEMEngine` owns the work arrays and calls the kernels in
:mod:`fvdem.particles.kernels`. Contacts come from a Verlet neighbour list built
from a cell list (seed 3.1.1) and rebuilt when a grain has moved a quarter of
the skin (0.2 largest diameters). Two integrators (``[time] integrator``):

``"verlet"`` (default), velocity Verlet::

    v += a dt/2;  x += v dt;  a = F(x, v + a_old dt/2) / m + g;  v += a dt/2

  The damping force is evaluated with the velocity predicted to the end of the
  step, which keeps the scheme second order with a velocity-dependent force.

``"seed"``, the seed's scheme (3.1.2-3.1.3)::

    a = F(x, v) / m + g;  v_new = v + a dt;  x += dt (v_new + v_old) / 2

  first order in dt (its velocity update is forward Euler).

With friction (``law.frictional``, docs/dem.md section 12) the grains also turn:
velocity Verlet advances the angular velocities with the contact torques, the
frictional kernels of :mod:`fvdem.particles.friction.kernels` replace the contact
pass, and :class:`~fvdem.particles.friction.ContactHistory` keeps every contact's
tangential spring across list rebuilds (:meth:`DEMEngine.state` /
:meth:`DEMEngine.set_state` for checkpoints). Frictionless cases run exactly the
kernels they ran before.
"""

from __future__ import annotations

import contextlib
import math

import numba
import numpy as np

from fvdem.particles import kernels as K
from fvdem.particles.friction import ContactHistory, frictional_forces
from fvdem.particles.friction import kernels as FK
from fvdem.particles.pairs import HalfList

SIDE_CODES = {"wall": K.WALL, "reflect": K.REFLECT, "periodic": K.PERIODIC,
              "reinsert": K.REINSERT, "grains": K.OPEN, "open": K.OPEN, "outlet": K.OUTLET}
SIDES = ("left", "right", "bottom", "top")


def side_tables(bounds, sides):
    """``(kinds (4,) int, bounds (>= 8,) float)`` for the kernels from ``sides``.

    A side is a kind string, or an object with ``patches`` (each ``span``, ``kind``; a
    :class:`fvdem.case.boundaries.SideSpec`): one patch is its kind; several are ``PATCHED``, with
    the table :func:`fvdem.particles.kernels.side_code` reads appended to ``bounds``
    (after the four offsets, -1 for a whole side).
    """
    kinds, extra, offsets = [], [], []
    for s in SIDES:
        b = sides[s]
        patches = getattr(b, "patches", None)
        if patches is None or len(patches) == 1:
            kinds.append(SIDE_CODES[b if patches is None else patches[0].kind])
            offsets.append(-1.0)
            continue
        kinds.append(K.PATCHED)
        offsets.append(8.0 + len(extra))
        extra.append(float(len(patches)))
        for p in patches:
            extra += [float(p.span[1]), float(SIDE_CODES[p.kind])]
    table = np.array(list(bounds)[:4] + offsets + extra, dtype=np.float64)
    return np.array(kinds, dtype=np.int64), table


class DEMEngine:
    """Forces and time integration of a :class:`~fvdem.particles.set.ParticleSet`.

    Parameters
    ----------
    particles : ParticleSet
    bounds : (xmin, xmax, ymin, ymax), m
    sides : dict side -> "wall" | "reflect" | "periodic" | "reinsert" | "grains" |
        "outlet", or a SideSpec of patches (:func:`side_tables`)
    law : ContactLaw
    gravity : (gx, gy), m/s^2
    integrator : "verlet" or "seed"
    edge_correction : weight contact forces by the active fraction of the step at the
        onset and end of contacts (see :func:`kernels.edge_weight`)
    """

    def __init__(self, particles, bounds, sides, law, gravity, integrator="verlet",
                 edge_correction=True):
        self.p = particles
        # below this many grains a step is shorter than the cost of waking threads
        self.serial = particles.n < PARALLEL_MIN
        self._pinned = False  # inside pinned(): numba already at one thread
        self._outer_threads = 1  # the thread count pinned() will give back
        self.edge_correction = bool(edge_correction)
        self.dt_edge = 0.0
        self.kinds, self.bounds = side_tables(bounds, sides)
        self.law = law
        self.gx, self.gy = float(gravity[0]), float(gravity[1])
        if integrator not in ("verlet", "seed"):
            raise ValueError(f"integrator must be 'verlet' or 'seed', got {integrator!r}")
        self.integrator = integrator
        self._wall_rows = law.wall_rows()  # frictionless kernel: k_w, eta_w, c_zeta_w per side
        # friction (of grains or of a spring wall) or Hertz: the general contact kernels
        # (half list, history, rotation)
        rough = any(law.wall_mu[s] > 0.0 and self.kinds[s] in (K.WALL, K.PATCHED)
                    for s in range(4))
        self.frictional = bool(law.general or rough)
        if self.frictional and integrator != "verlet":
            raise ValueError("friction and Hertz need integrator 'verlet' (the seed's scheme "
                             "is kept for the frictionless seed model)")
        self.per_x = bool(self.kinds[0] == K.PERIODIC)
        self.per_y = bool(self.kinds[2] == K.PERIODIC)
        self.lx = float(self.bounds[1] - self.bounds[0])
        self.ly = float(self.bounds[3] - self.bounds[2])
        self._setup_cells()
        self._allocate(particles.n)

    def _allocate(self, n):
        """The per-grain work arrays for ``n`` grains (a new list is built at next use)."""
        self.serial = n < PARALLEL_MIN
        self.cell_of = np.zeros(n, dtype=np.int64)
        self.order = np.zeros(n, dtype=np.int64)
        self.ps = np.zeros((n, 2))
        self.rs = np.zeros(n)
        self.ims = np.zeros(n)
        self.sc = np.zeros(n, dtype=np.int64)
        self.rows = np.zeros((n, 5))  # [x, y, vx, vy, r] per grain: the contact pass's input
        self.stats = np.zeros((n, 3))
        self.flags = np.zeros(n, dtype=np.int8)  # 1 byte a grain: written every step
        self.ga = self.gb = np.zeros(0, dtype=np.int32)  # grains of each pair (frictionless)
        self.pos0 = np.zeros((n, 2))
        self.builds = 0
        self._valid = False
        self._disp2 = 0.0
        self.last_stats = {"contacts": 0, "max_overlap": 0.0}
        self.history = ContactHistory(n) if self.frictional else None
        # the half list (each pair once, grains sorted in space); the frictionless kernels
        # need no packed slot rows and two force columns
        self.half = HalfList(n) if self.frictional else HalfList(n, cols=2, rows=False)

    # -- cell list and neighbour list ------------------------------------------
    def _setup_cells(self, dmax=None):
        """Cell grid: one largest diameter (or ``dmax``, m) plus the list skin per cell
        (seed 3.1.1).

        A non-periodic axis is padded by two diameters on each side (grains of
        walls sit on the boundary, spring walls are penetrated slightly); a
        periodic axis is tiled exactly by its period, with at least three cells
        so that the nearest image is always among the nine neighbours.
        """
        if dmax is None:
            dmax = 2.0 * float(self.p.radius.max()) if self.p.n else 1.0
        self.skin = SKIN * dmax
        #: the contact-edge weight looks at most this far beyond contact; the list
        #: holds every pair within half the skin of contact until the next build
        self.reach = 0.5 * self.skin
        width = dmax + self.skin
        axes = []
        for lo, length, per, name in ((self.bounds[0], self.lx, self.per_x, "wide"),
                                      (self.bounds[2], self.ly, self.per_y, "tall")):
            if per:
                nc = int(math.floor(length / width * (1.0 + 1e-12)))
                if nc < 3:
                    raise ValueError("a periodic side needs the domain to be at least three "
                                     f"largest diameters plus skin {name} ({3 * width:g} m)")
                axes.append((lo, nc, length / nc))
            else:
                margin = 2.0 * dmax
                span = length + 2.0 * margin
                nc = max(int(math.floor(span / width)), 1)
                axes.append((lo - margin, nc, span / nc))
        (self.cx0, self.ncx, self.wx), (self.cy0, self.ncy, self.wy) = axes
        self.cell_start = np.zeros(self.ncx * self.ncy + 1, dtype=np.int64)
        self.rowmajor = None  # the cell numbering, chosen at the first build (K.row_major)

    def invalidate(self):
        """Grains were moved by hand (restart, reinsertion): rebuild the list before use."""
        self._valid = False

    def _build_list(self):
        p = self.p
        if self.history is not None:
            self.history.before_build(self.half, self.order, self.builds > 0)
        if self.rowmajor is None:
            self.rowmajor = K.row_major(p.position, self.cx0, self.cy0, self.wx, self.wy)
        K.build_cells(p.position, self.cx0, self.cy0, 1.0 / self.wx, 1.0 / self.wy, self.ncx,
                      self.ncy, self.rowmajor, self.cell_of, self.cell_start, self.order)
        K.gather(self.order, self.cell_of, p.position, p.radius, p.mass, p.fixed, self.ps,
                 self.rs, self.ims, self.sc)
        self.half.build(self, self.law)
        if self.frictional:
            self.history.after_build(self.half, self.order)
        else:  # the pairs' grains (N < 2^31), for the frictionless kernels
            self.ga = self.order[self.half.pa].astype(np.int32)
            self.gb = self.order[self.half.pb].astype(np.int32)
        self.pos0[...] = p.position
        self._valid = True
        self._disp2 = 0.0
        self.builds += 1

    def _ensure_list(self, disp2):
        if not self._valid or disp2 > (0.25 * self.skin) ** 2:
            self._build_list()

    # -- forces -------------------------------------------------------------
    def _forces(self, vel, want_stats, h, dt_spring=0.0):
        p = self.p
        if self.frictional:
            frictional_forces(self, vel, want_stats, h, dt_spring)
        else:
            if vel is not None:  # a force evaluation at fixed time (else verlet_first's rows)
                K.pack_rows(p.position, vel, p.radius, self.rows)
            self._hooke(want_stats, h)
        if want_stats:
            st = self.stats
            pairs = int(st[:, 0].sum()) // 2
            self.last_stats = {"contacts": pairs + int(st[:, 2].sum()),
                               "max_overlap": float(st[:, 1].max()) if p.n else 0.0}

    def _hooke(self, want_stats, h):
        """The frictionless contact pass on the grains' packed rows (``self.rows``)."""
        p, law, half = self.p, self.law, self.half
        K.hooke_pairs(self.rows, self.ga, self.gb, half.etp, law.k, law.mode_code, self.per_x,
                      self.per_y, self.lx, self.ly, self.dt_edge, self.reach, half.pf, half.pov,
                      want_stats)
        K.hooke_sums(self.rows, p.mass, p.fixed, self.order, half.gstart, half.gent, half.pf,
                     half.pov, self._wall_rows, law.mode_code, self.dt_edge, self.reach,
                     self.bounds, self.kinds, p.force, self.stats, want_stats, p.velocity,
                     p.fluid_force, self.gx, self.gy, h)

    def compute_forces(self, vel=None, want_stats=False):
        """Contact + wall forces at the current positions into ``particles.force``.

        Parameters
        ----------
        vel : (N, 2) velocities for the damping force (default: particles.velocity)
        want_stats : also fill ``last_stats`` (contact count, largest overlap / radius)
        """
        p = self.p
        self._ensure_list(K.max_disp2(p.position, self.pos0, p.fixed, self.per_x, self.per_y,
                                      self.lx, self.ly) if self._valid else 0.0)
        self._forces(p.velocity if vel is None else vel, want_stats, 0.0)

    # -- time step ----------------------------------------------------------
    def start(self, dt):
        """Forces of the initial state (velocity Verlet needs a(t=0)) for steps of ``dt`` s."""
        if self.edge_correction:
            self.dt_edge = dt
        self._valid = False
        self.compute_forces(want_stats=True)

    @contextlib.contextmanager
    def pinned(self):
        """Hold numba at one thread while a small system takes many steps (the drivers'
        loops): :meth:`step` then skips switching the thread count twice per step
        (~5 us, a tenth of a step of 1300 grains). A no-op for large systems; the run
        loop gives the caller's count back while activities run (:meth:`released`)."""
        nt = numba.get_num_threads()
        if not self.serial or nt == 1 or self._pinned:
            yield
            return
        numba.set_num_threads(1)
        self._pinned, self._outer_threads = True, nt
        try:
            yield
        finally:
            self._pinned = False
            numba.set_num_threads(nt)

    @contextlib.contextmanager
    def released(self):
        """Inside :meth:`pinned`: the caller's thread count back for a while (the run's
        activities and callbacks, which may step other, larger systems)."""
        if not self._pinned:
            yield
            return
        numba.set_num_threads(self._outer_threads)
        self._pinned = False
        try:
            yield
        finally:
            self._pinned = True
            numba.set_num_threads(1)

    def step(self, dt, want_stats=False):
        """Advance one DEM step of ``dt`` s (the same ``dt`` every step).

        Returns the indices of grains that crossed a reinsertion side (possibly empty).
        Small systems run on one thread (inside :meth:`pinned`, or switched here for the
        step): the kernels give the same bits either way.
        """
        if self.serial and not self._pinned:
            nt = numba.get_num_threads()
            if nt > 1:
                numba.set_num_threads(1)
                try:
                    return self._step(dt, want_stats)
                finally:
                    numba.set_num_threads(nt)
        return self._step(dt, want_stats)

    def _step(self, dt, want_stats):
        p = self.p
        if self.edge_correction:
            self.dt_edge = dt
        geo = (self.per_x, self.per_y, self.lx, self.ly)
        if self.frictional:
            disp2, nflag = FK.verlet_first(p.position, p.velocity, p.angular_velocity, p.force,
                                           p.torque, p.fluid_force, p.mass, p.inertia, p.radius,
                                           p.fixed, self.gx, self.gy, dt, self.half.sp,
                                           self.half.rank, self.bounds, self.kinds, self.flags,
                                           self.pos0, *geo, self.law.mu)
            self._ensure_list(disp2)
            self._forces(None, want_stats, 0.5 * dt, dt)
        elif self.integrator == "verlet":
            disp2, nflag = K.verlet_first(p.position, p.velocity, p.force, p.fluid_force, p.mass,
                                          p.radius, p.fixed, self.gx, self.gy, dt, self.rows,
                                          self.bounds, self.kinds, self.flags, self.pos0, *geo)
            self._ensure_list(disp2)
            self._forces(None, want_stats, 0.5 * dt)
        else:
            self._ensure_list(self._disp2)
            self._forces(p.velocity, want_stats, 0.0)
            self._disp2, nflag = K.seed_update(p.position, p.velocity, p.force, p.fluid_force,
                                               p.mass, p.radius, p.fixed, self.gx, self.gy, dt,
                                               self.bounds, self.kinds, self.flags, self.pos0,
                                               *geo)
        if nflag:
            return np.flatnonzero(self.flags)
        return _EMPTY

    # -- contact history (checkpointed under "engine") -------------------------
    def state(self) -> dict:
        """The contacts' spring history as arrays (``{}`` when frictionless).

        Keys: ``pair_i`` < ``pair_j`` (M,) grain indices (each pair once),
        ``pair_history`` (M, 2) [tangential spring m, rolling spring rad],
        ``wall_history`` (N, 4, 2) per spring-wall side (left, right, bottom, top).
        With :meth:`ParticleSet.state` it restores a run exactly (:meth:`set_state`).
        """
        if self.history is None:
            return {}
        return self.history.state(self.half, self.order, self.builds > 0)

    def set_state(self, d: dict) -> None:
        """Restore what :meth:`state` returned, after the particles were restored.

        The neighbour list is rebuilt at the next step and each contact finds its
        spring again; the results are the same bits as a run never interrupted.
        """
        self.invalidate()
        if self.history is not None and d:
            self.history.set_state(d)

    def remove(self, keep):
        """Drop the grains where ``keep`` (N,) is False (an outlet): the particles and the
        per-grain arrays shrink, the contacts between kept grains keep their springs (as
        a restart from a checkpoint of the kept grains would), a new list is built."""
        keep = np.asarray(keep, dtype=bool)
        st = self.state() if self.history is not None else {}
        self.p.remove(keep)
        self.resize()
        if st:
            new = np.cumsum(keep) - 1
            ok = keep[st["pair_i"]] & keep[st["pair_j"]]
            self.history.set_state({"pair_i": new[st["pair_i"][ok]],
                                    "pair_j": new[st["pair_j"][ok]],
                                    "pair_history": st["pair_history"][ok],
                                    "wall_history": st["wall_history"][keep]})

    def resize(self):
        """Work arrays for the particles' current number (after :meth:`remove`, or a
        restart of a run that removed grains); the contact history starts empty."""
        builds, stats = self.builds, self.last_stats
        self._allocate(self.p.n)
        self.builds, self.last_stats = builds, stats

    # -- insertion hook ([[particles.insert]], fvdem.particles.insert) ----------------
    def reserve(self, radius):
        """Size the cell grid and the list skin for grains up to ``radius`` m that are
        added later (an insertion; call before the first step). A no-op when a grain
        present is as large: the cases without insertion keep their grid."""
        have = float(self.p.radius.max()) if self.p.n else 0.0
        if float(radius) > have:
            self._setup_cells(2.0 * float(radius))

    def reset_contacts(self, idx):
        """Grains ``idx`` were moved by hand (reinsertion): forget their springs and torque."""
        self.invalidate()
        self.p.torque[np.asarray(idx, np.int64)] = 0.0
        if self.history is not None:
            self.history.reset(idx, self.half, self.order, self.builds > 0)

    def health(self, margin):
        """(index, code) of the first broken grain (see kernels.health), or (-1, 0)."""
        i, code = K.health(self.p.position, self.p.velocity, self.p.fixed, self.bounds,
                           self.kinds, margin)
        return int(i), int(code)


_EMPTY = np.zeros(0, dtype=np.int64)
SKIN = 0.2  # neighbour-list skin, fraction of the largest diameter
PARALLEL_MIN = 4000  # grains below which a step runs on one thread
