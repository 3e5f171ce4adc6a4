"""``model = "darcy"``: the gas as a pressure field (seed 2.2.1, 3.2; McNamara et al. 2000).

In SI, with gauge pressure ``P'`` relative to the background ``P0`` (eq. 2.11)::

    phi dP'/dt = div(P0 kappa/mu grad P') - P0 div u,   kappa = kappa0 Phi(phi),
    Phi = phi^3 / (1 - phi)^2,  kappa0 = a^2 / (9 K)  (Carman-Kozeny, a^2/45 for K = 5)

which is eq. 2.12 in the units of :mod:`fvdem.schema.units`. Grains feel (eq. 2.13 in SI)::

    F_i = -D A_i [grad P' / max(rho_s, rho_min)](x_i)

with ``A_i = pi r_i^2``, ``D`` the slab depth and ``rho_s`` the deposited *2-D*
area fraction, so that the summed force on a uniform block is exactly
``-dP Lx D`` (seed eq. 4.1). The 3-D void fraction of the chosen mapping
(``[fluid] void_mapping``) enters Carman-Kozeny and the storage term ``phi``.
``grad P' / rho_s`` is formed on the nodes (face gradients averaged to nodes)
and interpolated with the halo weights, so the total force equals
``-D sum_nodes A_node grad P'`` wherever ``rho_s >= rho_min``.

Pressure at cell centres, grain fields on nodes, coefficients on faces
(seed 3.2.3). Schemes: ``explicit`` (the seed's update, stability limit
enforced), ``implicit`` (backward Euler, default) and ``crank-nicolson``; the
implicit systems go to one :class:`fvdem.linsolve.LinearSolver` (band LU with
reuse on small meshes, AMG-CG on large ones). Outputs: :mod:`.output`.
"""

from __future__ import annotations

import math
from time import perf_counter

import numpy as np

from fvdem.coupling.deposition import Deposition
from fvdem.errors import ConvergenceError, StabilityError
from fvdem.linsolve import LinearSolver, SolveInfo, solve
from fvdem.grid.mesh import StaggeredGrid
from fvdem.grid.operators import FaceGradient, LaplacianAssembler
from fvdem.models.base import FluidModel
from fvdem.models.registry import register
from fvdem.models.darcy import checks
from fvdem.models.darcy.fields import explicit_limit, fill_fields, new_fields
from fvdem.models.darcy.kernels import node_force
from fvdem.models.darcy.options import DarcyOptions, _get, physical_parameters, pressure_boundaries
from fvdem.models.darcy.output import DarcyOutput


ADVICE = ("The keys: the gas step time.fluid_every and time.dt, fluid.darcy.tol and .solver, "
          "and the drive in [fluid.boundaries].")


@register("darcy")
class DarcyModel(DarcyOutput, FluidModel):
    """Darcy gas: pressure diffusion driven by grain motion (module docstring)."""

    Options = DarcyOptions

    def __init__(self, case, particles=None):
        super().__init__(case, particles)
        o = self.options = case.fluid.options or DarcyOptions()
        nx, ny = case.fluid.cells
        self.grid = g = StaggeredGrid(int(nx), int(ny), *map(float, case.domain.size),
                                      tuple(_get(case.domain, "origin", (0.0, 0.0))))
        phys = physical_parameters(case, o)
        self.P0, self.kappa0, self.scales = phys["P0"], phys["kappa0"], phys["scales"]
        self.diameter, self.depth, self.viscosity = phys["d"], phys["depth"], o.viscosity
        self.mapping = _get(case.fluid, "void_mapping", "slab") or "slab"
        self.bcs = pressure_boundaries(case, g, self.P0)
        self.periodic = (self.bcs["left"].kind == "periodic",
                         self.bcs["bottom"].kind == "periodic")
        self.dep = Deposition(g, self.periodic)
        self.assembler = LaplacianAssembler(g, self.bcs)
        self.gradient = FaceGradient(g, self.bcs)
        # grains never cross a non-periodic side (whatever the gas condition there), so
        # their normal velocity on boundary faces is zero in div u (eq. 2.11)
        self.wall_x = np.zeros(g.xface_shape, bool)
        self.wall_y = np.zeros(g.yface_shape, bool)
        self.wall_x[[0, -1]] = not self.periodic[0]
        self.wall_y[:, [0, -1]] = not self.periodic[1]
        self.pressure = np.full(g.shape, float(o.initial_pressure))
        method = o.solver
        if method == "auto":
            method = "direct" if g.ncells < o.direct_below else "amg"
        reuse = o.factor_reuse if method == "direct" else o.amg_reuse
        self.solver = LinearSolver(method, o.tol, 5000 if method == "cg" else 500, True, reuse,
                                   cycle=o.amg_cycle, **({"smooth": o.amg_smooth}
                                                         if method == "amg" else {}))
        # DarcyFields of the last gas step, rewritten in place at the next one (keep a
        # copy to compare steps; the public outputs, void_fraction, cell_data(), are new
        # arrays)
        self.fields = None
        self._field_arrays = self._sums = self._grain_buf = None
        self.force_n = None
        self.last_info = None
        self._limit = math.inf
        self.time = 0.0
        self._M = None
        self._forces_sum = np.zeros(2)
        self._grains = self._saved_grains = None
        self.factor = 1.0 if o.ramp_time <= 0 else 0.0  # ramp of the boundary values
        # an inflow that varies in time (fvdem.case.schedule): boundary values at the end of
        # each gas step (the time of the implicit step's boundary values)
        self.varying = any(getattr(b, "varying", False) for b in
                           (_get(case.fluid, "boundaries", {}) or {}).values())
        self.boundary_time = 0.0
        if particles is not None:
            self.update_fields(particles)

    # -- fields ---------------------------------------------------------------
    def update_fields(self, particles):
        """Deposit the grains and rebuild coefficients and the Laplacian."""
        self._build(particles.position, particles.velocity, particles.area, particles.fixed)

    def _build(self, position, velocity, area, fixed=None):
        """:meth:`update_fields` of grains given as arrays (also a restart's saved grains,
        whose velocities are zero for fixed grains already): one deposition kernel
        (:meth:`Deposition.deposit_grains`) into buffers reused every gas step."""
        t0 = perf_counter()
        n = position.shape[0]
        if self._grain_buf is None or self._grain_buf[0].shape[0] != n:
            self._grain_buf = (np.empty((n, 2)), np.empty((n, 2)))
        pos, vel = self._grain_buf
        fixed = np.zeros(n, dtype=bool) if fixed is None else fixed
        self._sums = self.dep.deposit_grains(position, velocity, fixed, area, pos, vel,
                                             self._sums)
        self._fields_from_sums(pos, vel, t0)

    def _fields_from_sums(self, position, velocity, t0):
        self._grains = (position, velocity)  # what the fields were built from (restarts)
        if self.fields is None:
            self._field_arrays, self.fields = new_fields(self.grid)
        fill_fields(self, self._sums, self._field_arrays)
        t1 = perf_counter()
        self.A, self.b = self.assembler.assemble(self.fields.cx, self.fields.cy)
        self._limit = None  # the explicit limit of these fields, computed when asked
        self.timings["deposition"] += t1 - t0
        self.timings["assembly"] += perf_counter() - t1

    @property
    def last_limit(self) -> float:
        """Explicit stability limit of the current grain fields, s (seed 3.2.3)."""
        if self._limit is None:
            self._limit = explicit_limit(self.A, self.fields.phi_c, self.assembler.diag_pos)
        return self._limit

    # -- time stepping ----------------------------------------------------------
    def ramp(self, t):
        """Factor of the prescribed boundary values at time ``t`` (s): ``t / ramp_time``
        up to 1 (``[fluid.darcy] ramp_time``; 1 without a ramp). The boundary part ``b``
        of the Laplacian is linear in them, so it is scaled as a whole."""
        r = self.options.ramp_time
        return 1.0 if r <= 0 else min(1.0, max(t, 0.0) / r)

    def set_boundary_time(self, t):
        """Boundary values of an inflow that varies in time, at ``t`` (s), for the next
        assembly and face gradients (a no-op for constant values)."""
        if not self.varying:
            return
        self.boundary_time = float(t)
        self.bcs = pressure_boundaries(self.case, self.grid, self.P0, t)
        self.assembler.set_boundaries(self.bcs)
        self.gradient.set_boundaries(self.bcs)

    def advance(self, particles, dt, time=0.0):
        """Bring the pressure from ``time`` to ``time + dt`` (s) with the current grains."""
        self.set_boundary_time(time + dt)
        self.update_fields(particles)
        f, o = self.fields, self.options
        t0 = perf_counter()
        p = self.pressure.ravel()
        self.factor = self.ramp(time + dt)
        rhs = self.factor * self.b + f.source
        phi = f.phi_c.ravel()
        if o.scheme == "explicit":
            h = dt / o.substeps
            if h > self.last_limit * (1 + 1e-9):
                need = int(np.ceil(dt / self.last_limit))
                raise StabilityError(
                    f"darcy explicit at t = {time:.6g} s: the gas sub-step dt_gas / substeps = "
                    f"{dt:.6g} / {o.substeps} = {h:.6g} s exceeds the stability limit of the "
                    f"current grains, {self.last_limit:.6g} s; use fluid.darcy.substeps >= "
                    f"{need}, a smaller time.dt * time.fluid_every, or scheme = \"implicit\"")
            for k in range(o.substeps):
                r_k = rhs if o.ramp_time <= 0 else \
                    self.ramp(time + (k + 1) * h) * self.b + f.source
                p = p + (h / phi) * (self.A @ p + r_k)
            self.timings["solve"] += perf_counter() - t0
        else:
            theta = 1.0 if o.scheme == "implicit" else 0.5
            if self._M is None:
                self._M = self.A.copy()
            M = self._M
            np.multiply(self.A.data, -theta, out=M.data)
            M.data[self.assembler.diag_pos] += phi / dt
            r = phi / dt * p + rhs
            if theta < 1:  # the boundary values at both ends of the step
                r = r + (1 - theta) * (self.A @ p + (self.ramp(time) - self.factor) * self.b)
            t1 = perf_counter()
            self.timings["assembly"] += t1 - t0
            try:
                p, self.last_info = self.solver.solve(M, r, p)
            except ConvergenceError as exc:
                raise ConvergenceError(f"darcy failed at t = {time:.6g} s: {exc}. {ADVICE}") \
                    from exc
            self.timings["solve"] += perf_counter() - t1
        if not np.all(np.isfinite(p)):
            raise ConvergenceError(f"darcy failed at t = {time:.6g} s: the gas pressure is not "
                                   f"finite after the gas step (has the gas state blown up?); "
                                   f"try a smaller gas step. {ADVICE}")
        self.pressure = p.reshape(self.grid.shape)
        self.time = time + dt
        self._update_force()

    def solve_steady(self, particles):
        """Steady pressure with the grains frozen (``div(c grad P) = 0``, needs a pressure side)."""
        self.update_fields(particles)
        x, self.last_info = solve(-self.A, self.b, method="direct", tol=1e-12)
        self.pressure = x.reshape(self.grid.shape)
        self._update_force()
        return self.pressure

    # -- grain force --------------------------------------------------------
    def face_gradients(self):
        """``(dP/dx on x-faces (nx+1, ny), dP/dy on y-faces (nx, ny+1))``, Pa/m, with the
        boundary values of the last gas step (ramped, :meth:`ramp`)."""
        return self.gradient(self.pressure, self.fields.cx, self.fields.cy, self.factor)

    def _update_force(self):
        t0 = perf_counter()
        gx, gy = self.face_gradients()
        self.force_n = np.empty(self.grid.node_shape + (2,))
        node_force(gx, gy, self.fields.rho_n, self.options.rho_min, self.depth,
                   self.periodic[0], self.periodic[1], self.force_n)
        self.timings["coupling"] += perf_counter() - t0

    def grain_forces(self, particles):
        """Force of the gas on every grain, (N, 2), N (module docstring)."""
        if self.force_n is None:
            self.update_fields(particles)
            self._update_force()
        t0 = perf_counter()
        F, self._forces_sum = self.dep.gather_area(particles.position, particles.area,
                                                   self.force_n)  # area x N/m^2
        self.timings["coupling"] += perf_counter() - t0
        return F

    # -- restarts ---------------------------------------------------------------
    def state(self):
        """Pressure, the solver's preconditioner and counters, the last diagnostics."""
        i = self.last_info
        last = [i.iterations, i.residual] if i is not None else [-1.0, 0.0]
        out = {"pressure": self.pressure.copy(), **self.solver.state(),
               "last_solve": np.array(last, dtype=float), "forces_sum": self._forces_sum.copy(),
               "ramp_factor": np.array(self.factor),
               "boundary_time": np.array(self.boundary_time)}
        if getattr(self, "_grains", None) is not None:
            out["grains_position"], out["grains_velocity"] = (a.copy() for a in self._grains)
        return out

    def refresh(self, particles):
        """Fields of the grains after a restart: those of the last gas step when the state
        carried them (so outputs between gas steps match the uninterrupted run), else the
        grains as they are now; and the force."""
        saved, self._saved_grains = getattr(self, "_saved_grains", None), None
        if saved is not None and saved[0].shape == particles.position.shape:
            self._build(saved[0], saved[1], particles.area)
        else:
            self.update_fields(particles)
        self._update_force()

    def on_reinsert(self, indices, old_positions, particles):
        """Grains moved by the reinsertion side feel the gas at their new place at once:
        the force per unit area of the last gas step interpolated there (eq. 2.13), as
        :meth:`grain_forces` gives it (the next gas step deposits them there)."""
        idx = np.asarray(indices, dtype=np.int64)
        if idx.size == 0 or self.force_n is None:
            return
        F, _ = self.dep.gather_area(particles.position[idx], particles.area[idx], self.force_n)
        particles.fluid_force[idx] = F
        self._forces_sum = particles.fluid_force.sum(axis=0)

    def on_remove(self, keep, particles):
        """Grains leaving through an outlet: the grains the fields were built from shrink
        (restarts; the next gas step deposits the others only)."""
        keep = np.asarray(keep, dtype=bool)
        if self._grains is not None and self._grains[0].shape[0] == keep.size:
            self._grains = tuple(a[keep] for a in self._grains)
        self._grain_buf = None

    def on_insert(self, first, particles):
        """Grains ``first`` .. appended by an insertion: the fields are rebuilt at once from
        the grains of the last gas step plus the new ones where they are inserted (so a
        restart's :meth:`refresh` rebuilds the same fields from the saved grains), the
        force per unit area follows from them, and the new grains feel it at once (eq.
        2.13, as :meth:`on_reinsert` gives it). The pressure is not changed: the gas their
        volume displaces leaves the gas (``phi P`` of their cells drops by their volume
        fraction x P), as an outlet's grains give theirs back; the next gas step deposits
        every grain where it is then."""
        m = particles.n - int(first)
        if m <= 0:
            return
        if self._grains is None or self._grains[0].shape[0] != first:
            self._grain_buf = None  # the next gas step deposits every grain
            return
        pos = np.concatenate([self._grains[0], particles.position[first:]])
        vel = np.concatenate([self._grains[1], particles.velocity[first:]])
        self._build(pos, vel, particles.area)
        self._update_force()
        F, _ = self.dep.gather_area(particles.position[first:], particles.area[first:],
                                    self.force_n)
        particles.fluid_force[first:] = F
        self._forces_sum = particles.fluid_force.sum(axis=0)

    def set_state(self, state):
        if "pressure" in state:
            self.pressure = np.array(state["pressure"], dtype=float).reshape(self.grid.shape)
        self.solver.set_state(state)
        self.force_n = None  # recomputed from the restored pressure at the next use
        if "last_solve" in state:
            its, res = (float(v) for v in state["last_solve"])
            self.last_info = None if its < 0 else SolveInfo("restored", int(its), res, True)
        if "forces_sum" in state:
            self._forces_sum = np.array(state["forces_sum"], dtype=float)
        if "ramp_factor" in state:
            self.factor = float(state["ramp_factor"])
        if "boundary_time" in state:
            self.set_boundary_time(float(state["boundary_time"]))
        if "grains_position" in state:
            self._saved_grains = (np.array(state["grains_position"], dtype=float),
                                  np.array(state["grains_velocity"], dtype=float))

    # -- checks before a run (fvdem.models.darcy.checks) -------------------------------
    @classmethod
    def max_dt(cls, case):
        """Largest stable explicit gas step, s (inf if implicit): :func:`.checks.max_dt`."""
        return checks.max_dt(cls, case)

    @classmethod
    def validate(cls, case, problems):
        checks.validate(cls, case, problems)
