"""``model = "simple"``: locally averaged gas solved by SIMPLE (seed 2.2.2, 3.3, 3.4.2).

Tsuji, Kawaguchi & Tanaka (1993); Hoomans et al. (1996); Patankar (1980).
Continuity (seed eq. 3.2) and inviscid momentum (eq. 3.3) with the drag of
:mod:`fvdem.coupling.drag`, discretised by :mod:`.momentum` and solved by
:class:`.solver.SimpleGas`. The gas momentum equation is written with the full
pressure gradient and the exact reaction of the force on the grains::

    d(eps rho v)/dt + div(eps rho v v) = -grad P + rho (1 - phi) g - (1/V) sum_p F_p
    F_p = gamma(eps_p, |v_p - u_p|) V_p (v_p - u_p) - V_p grad P_p

(gamma = beta / (1 - eps)), so Newton's third law holds to round-off; when the
grain volume fraction phi equals 1 - eps this is exactly eq. 3.3 with f = beta (U - v).
The exchange is pairwise per half-cell entry (:mod:`.exchange`): the grains see their
cells' interstitial velocity and their half-cells' own pressure gradient, and a fixed
bed carries Ergun x its volume exactly, edges included (docs/simple.md, "Coupling").
Outputs: :mod:`.output`.
"""

from __future__ import annotations

import functools
import types
from time import perf_counter

import numpy as np

from fvdem.grid.mesh import StaggeredGrid
from fvdem.models.base import FluidModel
from fvdem.models.registry import register
from fvdem.models.simple.exchange import GrainExchange
from fvdem.models.simple.exchange.filtered import FilteredExchange
from fvdem.models.simple.options import DEFAULT_WIDTH, SimpleOptions
from fvdem.models.simple.output import SimpleOutput
from fvdem.models.simple.solver import SimpleGas
from fvdem.models.simple.walls import as_closed


#: smoothed coupling: the factorised two-step filter (True) or the per-grain Gaussian
FACTORISED = True


@register("simple")
class SimpleFluid(SimpleOutput, FluidModel):
    """The SIMPLE gas model. See the module docstring and docs/simple.md."""

    Options = SimpleOptions

    def __init__(self, case, particles):
        super().__init__(case, particles)
        dom, fl = case.domain, case.fluid
        o = fl.options if fl.options is not None else SimpleOptions()
        self.opts = o
        origin = tuple(getattr(dom, "origin", (0.0, 0.0)) or (0.0, 0.0))
        self.grid = StaggeredGrid(int(fl.cells[0]), int(fl.cells[1]), float(dom.size[0]),
                                  float(dom.size[1]), origin)
        self.depth = float(dom.depth)
        self.mapping = getattr(fl, "void_mapping", "slab")
        self.mean_diameter = float(getattr(case, "mean_diameter", self.depth))
        sides = {s: (b.kind, b.value) for s, b in fl.boundaries.items()}
        self.bcs = as_closed(sides)
        viscous = bool(getattr(o, "viscous", False))
        grav = np.asarray(dom.gravity, float) if o.gas_gravity else np.zeros(2)
        self.algorithm = self.choose_algorithm(o.algorithm, self.grid, self.mean_diameter,
                                               viscous)
        self.gas = SimpleGas(self.grid, self.depth, o.density, dict(fl.boundaries),
                             o.relax_velocity,
                             o.relax_pressure, o.tolerance, o.max_iterations, o.solver_tol,
                             grav, o.pressure_tol, self.algorithm, o.pressure_solver,
                             o.direct_below, self.timings,
                             viscosity=o.viscosity if viscous else None,
                             convection=getattr(o, "convection", "upwind"))
        pside = tuple(self.gas.pressure_faces(s) for s in ("left", "right", "bottom", "top"))
        width = self.kernel_width()
        exchange = (GrainExchange if width is None or not FACTORISED
                    else functools.partial(FilteredExchange, width=width))
        self.ex = exchange(self.grid, self.depth, self.gas.xsolved, self.gas.ysolved,
                           self.mapping, self.mean_diameter, o.min_void_fraction, o.drag,
                           o.viscosity, o.density, grav, pside,
                           width if not FACTORISED else None, o.coupling.slip,
                           grain_velocity=getattr(o.coupling, "grain_velocity", "own"),
                           viscous=viscous)
        self._deposit(particles)
        self._solid_prev = self.solid2.copy()
        self._pos_prev = particles.position.copy()
        self._radius_prev = particles.radius.copy()
        self.eps0 = self.void_fraction.copy()
        self._forces = np.zeros((particles.n, 2))
        self.last = {}

    def kernel_width(self):
        """Bandwidth of the smoothing kernel, m, or None for the seed's cell void fraction."""
        c = self.opts.coupling
        if c.void_fraction != "smoothed":
            return None
        return float(c.width) if c.width is not None else DEFAULT_WIDTH * self.mean_diameter

    @staticmethod
    def choose_algorithm(name, grid, diameter, viscous=False):
        """``algorithm = "auto"``: SIMPLEC where a cell is at least one grain diameter wide,
        and always for the viscous gas.

        Measured (benchmarks/simple.py): with cells of 1.5-5 grain diameters SIMPLEC needs
        half of SIMPLE's outer iterations; with cells of 1.2 diameters both need the same;
        with cells smaller than a grain (0.6 d) SIMPLEC needs 1.5 times more. The viscous
        gas with SIMPLE diverged on cells of 0.8 d (the random array of
        cases/permeability-simple: residual 0.57 -> 1.6 in its first gas step), SIMPLEC
        converges there (tests/physics/test_coupling_viscous.py).
        """
        if name != "auto":
            return name
        if viscous:
            return "simplec"
        return "simplec" if min(grid.dx, grid.dy) >= diameter else "simple"

    # -- void fraction (seed 3.3.2) ---------------------------------------------
    def eps3(self, solid2):
        """3-D void fraction of the closures from the 2-D solid area per cell (m^2)."""
        return self.ex.eps3(solid2)

    def _deposit(self, particles):
        t0 = perf_counter()
        self.ex.update(particles)
        self.solid2 = self.ex.solid2
        self.void_fraction = self.ex.void_fraction
        self.timings["deposition"] += perf_counter() - t0

    @property
    def eps_p(self):
        """3-D void fraction at every grain (area-weighted over its disc), (N,)."""
        return self.ex.eps_p

    # -- time stepping -------------------------------------------------------------
    def advance(self, particles, dt, time):
        """SIMPLE step from ``time`` to ``time + dt`` with the grains where they are now."""
        if particles.n != self._pos_prev.shape[0]:
            self._solid_prev = None
        self._deposit(particles)
        solid_prev = self.solid2 if self._solid_prev is None else self._solid_prev
        self.eps0 = self.eps3(solid_prev)
        ramp = self.opts.ramp_time
        factor = 1.0 if ramp <= 0 else min(1.0, (time + dt) / ramp)
        self.last = self.gas.step(self.void_fraction, self.eps0, dt, self.ex.coupling, time,
                                  factor)
        t0 = perf_counter()
        self._forces = self.ex.forces(self.gas.u, self.gas.v, self.gas.P,
                                      self.gas.inertia(self.void_fraction))
        self.timings["coupling"] += perf_counter() - t0
        self._solid_prev = self.solid2.copy()
        self._pos_prev = particles.position.copy()
        self._radius_prev = particles.radius.copy()

    @property
    def gas_source(self):
        """Force of the grains on the gas on every x- and y-face, N (pairwise reactions)."""
        return self.ex.gas_source()

    def refresh(self, particles):
        """Void fraction and weights after a restart: of the grains where the last gas
        step saw them (``pos_prev``, so outputs between gas steps match the uninterrupted
        run), with their velocities now."""
        if self._pos_prev.shape == particles.position.shape:
            self._deposit(self._grains_prev(particles, particles.velocity))
        else:
            self._deposit(particles)

    def grain_forces(self, particles):
        """Gas force on every grain (drag + pressure gradient), (N, 2), N."""
        if self._forces.shape[0] != particles.n:
            return np.zeros((particles.n, 2))
        return self._forces.copy()

    def on_reinsert(self, indices, old_positions, particles):
        """Seed 3.4.2: move the reinserted grains' share of the previous void fraction, and
        give them the gas force at their new place at once.

        The grains' exact contribution at the last gas step is removed from the stored
        previous solid area and added back at the new place shifted by the same
        displacement the grain had made since, so that ``eps - eps0`` sees only the
        grains' smooth motion and the continuity equation no jump. The exchange is then
        rebuilt with every grain where the last gas step saw it (the moved ones at those
        shifted places, with their velocities of that step) and the forces recomputed on
        the last gas state: the moved grains feel the gas at their new place, the grains
        sharing their old and new cells the changed void fraction, and
        :attr:`gas_source` is the exact reaction of the forces now held
        (``particles.fluid_force``, all written).
        """
        idx = np.asarray(indices, dtype=np.int64)
        if idx.size == 0 or self._solid_prev is None or self._pos_prev.shape[0] != particles.n:
            return
        old = np.asarray(old_positions, float).reshape(-1, 2)
        r = self._radius_prev[idx]
        removed = self.ex.solid_area(self._pos_prev[idx], r)
        virtual = particles.position[idx] - (old - self._pos_prev[idx])
        self._solid_prev = self._solid_prev - removed + self.ex.solid_area(virtual, r)
        self._pos_prev[idx] = virtual
        if not self.last:  # no gas step yet: the first one sees them
            return
        self._deposit(self._grains_prev(particles, self.ex.own_velocity().copy()))
        t0 = perf_counter()
        self._forces = self.ex.forces(self.gas.u, self.gas.v, self.gas.P,
                                      self.gas.inertia(self.void_fraction))
        self.timings["coupling"] += perf_counter() - t0
        particles.fluid_force[...] = self._forces

    def on_remove(self, keep, particles):
        """Grains leaving through an outlet: their share of the previous solid area goes
        with them (so ``eps - eps0`` sees no jump where they were), and the per-grain
        arrays of the last gas step shrink."""
        keep = np.asarray(keep, dtype=bool)
        if self._pos_prev.shape[0] == keep.size:
            gone = ~keep
            if self._solid_prev is not None and gone.any():
                self._solid_prev = self._solid_prev - self.ex.solid_area(
                    self._pos_prev[gone], self._radius_prev[gone])
            self._pos_prev = self._pos_prev[keep]
            self._radius_prev = self._radius_prev[keep]
        if self._forces.shape[0] == keep.size:
            self._forces = self._forces[keep]

    def on_insert(self, first, particles):
        """Grains ``first`` .. appended by an insertion: their share of the solid area is
        added to the stored previous solid area at the places they are inserted, as if they
        had been there at the last gas step, so that ``eps - eps0`` (the continuity
        equation's source, seed eq. 3.2) sees only their motion since, not their
        appearance (the gas their volume displaces leaves the balance, as an outlet's grains
        give theirs back in :meth:`on_remove`). The per-grain arrays of the last gas step
        grow; the new grains feel the gas, and enter the void fraction and the exchange,
        from the next gas step on."""
        m = particles.n - int(first)
        if m <= 0:
            return
        pos = np.array(particles.position[first:], dtype=float)
        r = np.array(particles.radius[first:], dtype=float)
        if self._pos_prev.shape[0] == first:
            if self._solid_prev is not None:
                self._solid_prev = self._solid_prev + self.ex.solid_area(pos, r)
            self._pos_prev = np.concatenate([self._pos_prev, pos])
            self._radius_prev = np.concatenate([self._radius_prev, r])
        if self._forces.shape[0] == first:
            self._forces = np.concatenate([self._forces, np.zeros((m, 2))])

    def _grains_prev(self, particles, velocity):
        """The grains as the last gas step saw them (positions, radii), with ``velocity``."""
        r = self._radius_prev
        return types.SimpleNamespace(position=self._pos_prev, radius=r, area=np.pi * r**2,
                                     volume=4.0 / 3.0 * np.pi * r**3, fixed=particles.fixed,
                                     velocity=velocity, n=particles.n)

    # -- restarts ---------------------------------------------------------------------
    def state(self):
        """Gas fields, the previous step's grains, the pressure solver, the last diagnostics."""
        last = self.last
        diag = [last.get("iterations", -1), last.get("residual", 0.0),
                sum(last.get("pressure_iterations", [])), self.gas.factor]
        return {"u": self.gas.u.copy(), "v": self.gas.v.copy(), "P": self.gas.P.copy(),
                "solid_prev": self._solid_prev.copy(), "pos_prev": self._pos_prev.copy(),
                "radius_prev": self._radius_prev.copy(), "forces": self._forces.copy(),
                "last": np.array(diag, dtype=float), **self.gas.psolver.state(),
                **self._momentum_solver_state()}

    def _momentum_solver_state(self):
        """The viscous gas's reused momentum preconditioners (none for the inviscid gas)."""
        out = {}
        for name, sysm in zip(("momx_", "momy_"), self.gas.mom):
            if sysm.slow_solver is not None:
                out.update(sysm.slow_solver.state(prefix=name))
        return out

    def set_state(self, state):
        """Restore :meth:`state`; the next :meth:`advance` is then bit for bit the same."""
        self.gas.u[...] = state["u"]
        self.gas.v[...] = state["v"]
        self.gas.P[...] = state["P"]
        self._solid_prev = np.array(state["solid_prev"])
        self._pos_prev = np.array(state["pos_prev"])
        self._radius_prev = np.array(state["radius_prev"])
        self._forces = np.array(state["forces"])
        self.gas.psolver.set_state(state)
        for name, sysm in zip(("momx_", "momy_"), self.gas.mom):
            if sysm.slow_solver is not None:
                sysm.slow_solver.set_state(state, prefix=name)
        if "last" in state:
            its, res, p_its, factor = (float(v) for v in state["last"])
            self.last = {} if its < 0 else {"iterations": int(its), "residual": res,
                                            "pressure_iterations": [int(p_its)]}
            self.gas.factor = factor

    # -- checks before a run ---------------------------------------------------------
    @classmethod
    def validate(cls, case, problems):
        fl = case.fluid
        if int(fl.cells[0]) < 2 or int(fl.cells[1]) < 2:
            problems.append(f"{case.file}: 'fluid.cells' = {list(fl.cells)}: the SIMPLE model "
                            "needs at least 2 cells along x and y")
        from fvdem.models.simple.sides import as_side
        from fvdem.grid.operators.faces import inflow_rate
        g = StaggeredGrid(int(fl.cells[0]), int(fl.cells[1]), *map(float, case.domain.size),
                          tuple(getattr(case.domain, "origin", (0.0, 0.0)) or (0.0, 0.0)))
        net, scale = 0.0, 0.0
        for side, b in fl.boundaries.items():
            if b.kind == "periodic" or getattr(b, "varying", False):
                continue
            q = inflow_rate(as_side(side, b), g)
            net += q
            scale += abs(q)
        kinds = set().union(*(getattr(b, "kinds", {b.kind}) for b in fl.boundaries.values()))
        if not kinds & {"pressure", "outflow"} and abs(net) > 1e-9 * max(scale, 1e-300):
            problems.append(f"{case.file}: [fluid.boundaries] let a net {net:.4g} m^2/s of gas "
                            "into a domain with no pressure side; an incompressible gas needs "
                             "the inflows and outflows to balance, or a side = {pressure = Pa} "
                             "or \"outflow\"")
        if not kinds & {"pressure", "outflow"} and any(getattr(b, "varying", False) for b in
                                                        fl.boundaries.values()):
            problems.append(f"{case.file}: [fluid.boundaries] an inflow that varies in time "
                            "needs a pressure or \"outflow\" face for the SIMPLE model (an "
                            "incompressible gas in a closed box cannot take a changing inflow)")
        viscous = bool(getattr(fl.options, "viscous", False))
        coupling = getattr(fl.options, "coupling", None)
        if (getattr(coupling, "grain_velocity", "own") == "cell-average"
                and getattr(coupling, "void_fraction", "cell") != "cell"):
            problems.append(f"{case.file}: 'fluid.simple.coupling.grain_velocity' = "
                            "\"cell-average\" (the seed's cell-averaged grain velocity) needs "
                            "'fluid.simple.coupling.void_fraction' = \"cell\" (allowed with "
                            "\"smoothed\": \"own\")")
        for side, b in fl.boundaries.items():
            walls = {p.kind for p in getattr(b, "patches", ())} & {"no-slip", "wall_velocity"}
            if walls and not viscous:
                problems.append(f"{case.file}: 'fluid.boundaries.{side}' = "
                                f"{'no-slip' if 'no-slip' in walls else '{wall_velocity}'} "
                                "needs 'fluid.simple.viscous' = true (the inviscid gas slips "
                                "at every wall: use \"closed\")")
            if b.kind == "periodic":
                problems.append(f"{case.file}: 'fluid.boundaries.{side}' = periodic is not "
                                "supported by the SIMPLE model (allowed there: \"closed\", "
                                "\"no-slip\", \"outflow\", {wall_velocity}, {velocity}, "
                                "{flux}, {pressure}; the Darcy model has periodic sides)")
