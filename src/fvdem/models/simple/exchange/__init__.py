"""Void fraction and the grain <-> gas exchange of the SIMPLE model (seed 3.3.2, 2.2.2).

Every gas step :meth:`GrainExchange.update` computes the exact disc-cell overlap areas
(:class:`fvdem.coupling.voidfraction.ExactAreaDeposition`), and from them, in numba
kernels (:mod:`.kernels`), the solid area and volume of every cell, the 3-D void
fraction of the closures, the void fraction at every grain, and the *half-cell
entries*: along each axis a grain's share of a cell goes half to the cell's lower and
half to its upper half, each half belonging to the momentum control volume of the face
it touches (boundary faces included). The exchange is exact at bed edges
(docs/simple.md, "Coupling"):

* the gas velocity a half-cell's grains see is the cell's interstitial velocity,
  ``eps_f u_f / eps_c`` (superficial flux of the face over the cell's void fraction);
* a half-cell's drag enters its face's momentum balance as ``(1 - phi_f) S_h /
  (1 - phi_c)``: the pressure gradient that balances it lives in that half only;
* the pressure gradient a half-cell's grains feel is the face gradient corrected by
  the drag imbalance of the face's two halves, ``G_f + (X_h - X_o) / V_f`` with ``X =
  S / (1 - phi_c)``; a half next to a side without a momentum equation balances its
  own drag, ``G = rho g + X_h / V_h``, and its reaction goes to that side.

Newton's third law holds pairwise to round-off (:meth:`gas_source`), and in a uniform
bed all three reduce to the plain face-centred scheme (interior gradient unchanged).
"""

from __future__ import annotations

import numpy as np

from fvdem.coupling import drag as dragmod
from fvdem.coupling.kernels import MAPPING_CODES, cell_void_fraction
from fvdem.coupling.voidfraction import ExactAreaDeposition
from fvdem.grid.operators import mean_c2f
from fvdem.models.simple.exchange import kernels as K
from fvdem.coupling import selfinduced, smoothing
from fvdem.coupling.smoothing import KernelDeposition

PHI_MAX = 0.9  # cap of the cell solid fraction (reached only by overlaps or depth < d)


def face_kinds(solved, axis):
    """Face kinds (:data:`.kernels.INNER` ...) of the faces normal to ``axis``, flat."""
    kind = np.full(solved.shape, K.INNER, dtype=np.int64)
    for end in (0, -1):
        idx = (end, slice(None)) if axis == 0 else (slice(None), end)
        kind[idx] = np.where(solved[idx], K.PRESSURE_SIDE, K.OTHER_SIDE)
    return kind.ravel()


def cell_averaged_velocity(indptr, cells, areas, velocity, ncells):
    """The seed's grain velocity of the drag (seed 2.2.2, eq. 2.20's U: "the particle
    velocity vector averaged in a cell"), at every grain, (N, 2).

    Per cell the area-weighted mean velocity of the grains in it, ``U_c = sum_g a_gc v_g /
    sum_g a_gc`` (``a_gc`` the exact disc-cell overlaps, the void fraction's weights), and
    per grain the mean of its cells' ``U_c`` with the same weights. Fixed grains count at
    rest (``velocity`` has them at 0). Momentum stays pairwise: the grain's drag and the
    gas's source use the same value.
    """
    n = len(indptr) - 1
    grain = np.repeat(np.arange(n), np.diff(indptr))
    a = np.asarray(areas, dtype=float)
    wc = np.bincount(cells, weights=a, minlength=ncells)
    wg = np.bincount(grain, weights=a, minlength=n)
    out = np.zeros((n, 2))
    for c in range(2):
        uc = np.bincount(cells, weights=a * velocity[grain, c], minlength=ncells)
        uc = uc / np.where(wc > 0, wc, 1.0)
        s = np.bincount(grain, weights=a * uc[cells], minlength=n)
        out[:, c] = np.where(wg > 0, s / np.where(wg > 0, wg, 1.0), velocity[:, c])
    return out


class GrainExchange:
    """Exact-area deposition and exchange terms on ``grid`` (module docstring).

    Parameters
    ----------
    grid : StaggeredGrid.  depth : slab depth, m.
    xsolved, ysolved : bool face masks of the solved momentum equations.
    mapping, mean_diameter : the 2-D -> 3-D void fraction mapping.
    min_void : lower clip of the 3-D void fraction.
    drag : closure name; mu, rho : gas viscosity (Pa s) and density (kg/m^3).
    gravity : (2,) m/s^2 on the gas (zeros without gas weight).
    pressures : (p_left, p_right, p_bottom, p_top), Pa, each a number or an array of the
        faces along the side, NaN where not a pressure face.
    width : None (the seed's exact disc-cell areas) or the bandwidth of the Gaussian
        kernel, m (:class:`fvdem.coupling.smoothing.KernelDeposition`).
    slip : "cell" (the slip seen) or "undisturbed" (:mod:`fvdem.coupling.smoothing`).
    grain_velocity : "own" (each grain's velocity in its slip and source) or
        "cell-average" (the seed's: :func:`cell_averaged_velocity`).
    viscous : the gas is viscous: the undisturbed slip from the viscous response
        (:mod:`fvdem.coupling.selfinduced`) instead of the inviscid one.
    """

    def __init__(self, grid, depth, xsolved, ysolved, mapping, mean_diameter, min_void, drag,
                 mu, rho, gravity=(0.0, 0.0), pressures=(np.nan,) * 4, width=None,
                 slip="cell", grain_velocity="own", viscous=False):
        self.grid, self.depth = grid, float(depth)
        self.mapping, self.mean_diameter, self.min_void = mapping, mean_diameter, min_void
        self.closure, self.code = dragmod.get_closure(drag), dragmod.closure_code(drag)
        self.mu, self.rho = float(mu), float(rho)
        self.rho_g = self.rho * np.asarray(gravity, dtype=float)
        n = (grid.ny, grid.ny, grid.nx, grid.nx)
        self.pressures = tuple(np.broadcast_to(np.asarray(p, dtype=float), (k,)).copy()
                               for p, k in zip(pressures, n))
        self.dep = ExactAreaDeposition(grid) if width is None else KernelDeposition(grid, width)
        if slip not in ("cell", "undisturbed"):
            raise ValueError(f"slip {slip!r} not in ('cell', 'undisturbed')")
        if slip == "undisturbed" and self.code < 0:
            raise ValueError("slip = 'undisturbed' needs a built-in drag closure")
        if grain_velocity not in ("own", "cell-average"):
            raise ValueError(f"grain_velocity {grain_velocity!r} not in ('own', 'cell-average')")
        self.grain_velocity = grain_velocity
        self.selfc = smoothing.self_coefficient(rho, depth) if slip == "undisturbed" else 0.0
        self.s2 = np.zeros((0, 2))
        self.viscous = bool(viscous) and slip == "undisturbed"
        self.cap = selfinduced.VISCOUS_SLIP_CAP if self.viscous else smoothing.SLIP_CAP
        self._vtab = None
        self.kind_x, self.kind_y = face_kinds(xsolved, 0), face_kinds(ysolved, 1)
        self.vface = grid.cell_area * self.depth
        self.k = None
        self._map_code = MAPPING_CODES[mapping]
        self._slab = 2.0 * mean_diameter / (3.0 * self.depth)

    def own_velocity(self):
        """The grains' own velocities of the last :meth:`update` (fixed grains at rest),
        (N, 2): :attr:`up` unless ``grain_velocity = "cell-average"`` replaced it."""
        return getattr(self, "up_own", self.up)

    def eps3(self, solid2):
        """3-D void fraction of the closures from the 2-D solid area per cell (m^2),
        mapped (:func:`fvdem.coupling.mapping.void_fraction_3d`) and clipped below."""
        out = np.empty(self.grid.shape)
        cell_void_fraction(np.ascontiguousarray(solid2, dtype=float), self.grid.cell_area,
                           self._map_code, self._slab, self.min_void, out)
        return out

    @property
    def vtab(self):
        """The viscous self-induced factor's table
        (:func:`fvdem.coupling.selfinduced.factor_table`) for the kernel's mean variance
        on this mesh, built once; an empty (2, 0) array for the inviscid estimate."""
        if self._vtab is None:
            g = self.grid
            if not self.viscous:
                self._vtab = np.zeros((2, 0))
            else:
                filt = getattr(self, "filt", None)   # the factorised kernel: + CIC's h^2/6
                sig = getattr(self.dep, "sigma", None) if filt is None else filt.sigma
                if sig is None:                      # the disc with the cell void fraction
                    s2x = s2y = (0.5 * self.mean_diameter) ** 2 / 4.0
                else:
                    s2x = sig**2 + (g.dx**2 / 6.0 if filt is not None else 0.0)
                    s2y = sig**2 + (g.dy**2 / 6.0 if filt is not None else 0.0)
                self._vtab = selfinduced.factor_table(s2x, s2y, g.dx, g.dy, g.lx, g.ly)
        return self._vtab

    def overlaps(self, position, radius):
        """Grain-major CSR ``(indptr, cells, areas)`` of the discs' exact cell overlaps."""
        return self.dep.overlaps(position, radius)

    def solid_area(self, position, radius):
        """Solid area per cell (nx, ny), m^2, of the grains given."""
        indptr, cells, areas = self.overlaps(position, radius)
        return np.bincount(cells, weights=areas, minlength=self.grid.ncells).reshape(
            self.grid.shape)

    def update(self, particles):
        """Deposit the grains where they are now: void fraction, entries (module docstring)."""
        g = self.grid
        indptr, cells, areas = self.overlaps(particles.position, particles.radius)
        ap, vp = particles.area, particles.volume
        solid, volume = K.cell_sums(indptr, cells, areas, ap, vp, g.ncells)
        self.solid2 = solid.reshape(g.shape)
        eps = self.void_fraction = self.eps3(self.solid2)
        self.eps_p = K.grain_means(indptr, cells, areas, ap, eps.ravel())
        phic = np.minimum(volume / self.vface, PHI_MAX)
        # grains' volume in an over-full cell (phi clipped) scaled to the clipped phi V
        pscale = np.where(volume > 0, phic * self.vface / np.where(volume > 0, volume, 1.0), 1.0)
        self.phic = phic.reshape(g.shape)
        self.phix, self.phiy = mean_c2f(self.phic, 0), mean_c2f(self.phic, 1)
        ex, ey = mean_c2f(eps, 0).ravel(), mean_c2f(eps, 1).ravel()
        flat = eps.ravel()
        self.x = K.half_entries(indptr, cells, areas, ap, g.ny, 0, flat, ex, phic, pscale)
        self.y = K.half_entries(indptr, cells, areas, ap, g.ny, 1, flat, ey, phic, pscale)
        self.up = self.up_own = np.where(particles.fixed[:, None], 0.0, particles.velocity)
        if self.grain_velocity == "cell-average":
            self.up = cell_averaged_velocity(indptr, cells, areas, self.up, g.ncells)
        self.d_p = 2.0 * np.asarray(particles.radius, dtype=float)
        self.vol_p = vp
        self.k = np.zeros(particles.n)
        self.vg = np.zeros((particles.n, 2))
        if self.selfc > 0:  # kernel variance of every grain (smoothing module docstring)
            sig = getattr(self.dep, "sigma", None)
            s2 = (np.full(particles.n, sig**2) if sig is not None
                  else np.asarray(particles.radius, dtype=float) ** 2 / 4.0)
            self.s2 = np.column_stack([s2, s2])

    def coupling(self, u, v, P=None, keep_k=False):
        """Lumped drag on the faces for gas velocities u, v: ``(kx, sx, ky, sy, phix, phiy)``.

        kx, ky (kg/s) go into the momentum diagonals (implicit in the gas velocity), sx, sy
        (N) = the grains' velocity times their drag, explicit; phix, phiy the faces' solid
        volume fraction (the pressure exchange, implicit through ``(1 - phi) grad P``).
        ``keep_k`` keeps the drag coefficients of the last call.
        """
        g = self.grid
        kx, sx = np.empty(g.xface_shape), np.empty(g.xface_shape)
        ky, sy = np.empty(g.yface_shape), np.empty(g.yface_shape)
        u, v = np.ascontiguousarray(u).ravel(), np.ascontiguousarray(v).ravel()
        code = -1 if keep_k else self.code
        if code < 0 and not keep_k:  # a closure added in Python
            K.gather(self.x[0], self.x[1], self.x[3], self.x[4], u, self.vg[:, 0])
            K.gather(self.y[0], self.y[1], self.y[3], self.y[4], v, self.vg[:, 1])
            slip = np.hypot(*(self.vg - self.up).T)
            self.k = self.closure(self.eps_p, slip, self.d_p, self.mu, self.rho) * self.vol_p
        K.drag_exchange(self.x, self.y, self.kind_x, self.kind_y, self.phix.ravel(),
                        self.phiy.ravel(), u, v, self.up, self.eps_p, self.d_p, self.vol_p,
                        code, self.mu, self.rho, self.k, self.vg, kx.ravel(), sx.ravel(),
                        ky.ravel(), sy.ravel(), self.selfc, self.s2, g.dx**2, g.dy**2,
                        g.lx, g.ly, self.cap, self.vtab)
        return kx, sx, ky, sy, self.phix, self.phiy, self.phic

    def pressure_gradients(self, P):
        """Face pressure gradients, Pa/m: ``(P_E - P_C) / dx`` on x-faces and ``(P_N - P_C)
        / dy`` on y-faces; on a pressure side one-sided over the half cell; 0 elsewhere."""
        g = self.grid
        gx = np.zeros(g.xface_shape)
        gy = np.zeros(g.yface_shape)
        gx[1:-1] = (P[1:] - P[:-1]) / g.dx
        gy[:, 1:-1] = (P[:, 1:] - P[:, :-1]) / g.dy
        pl, pr, pb, pt = self.pressures
        for arr, sl, grad, p in ((gx, (0,), lambda q: (P[0] - q) / (0.5 * g.dx), pl),
                                 (gx, (-1,), lambda q: (q - P[-1]) / (0.5 * g.dx), pr),
                                 (gy, (slice(None), 0), lambda q: (P[:, 0] - q) / (0.5 * g.dy),
                                  pb),
                                 (gy, (slice(None), -1),
                                  lambda q: (q - P[:, -1]) / (0.5 * g.dy), pt)):
            on = ~np.isnan(p)
            if on.all():
                arr[sl] = grad(p)
            elif on.any():
                arr[sl] = np.where(on, grad(np.where(on, p, 0.0)), 0.0)
        return gx, gy

    def forces(self, u, v, P, inertia=None):
        """Gas force on every grain: drag + pressure gradient, (N, 2), N (docs/simple.md).

        ``inertia``: the gas's upwind momentum change along each axis of every face's two
        halves (:meth:`fvdem.models.simple.solver.SimpleGas.inertia`), or None (at rest).
        Also keeps the pairwise reaction on the faces (:meth:`gas_source`) and the pressure
        gradient of the boundary halves of the sides without a momentum equation
        (:attr:`side_gradient`, Pa/m, 0 elsewhere).
        """
        self.coupling(u, v, P)
        g = self.grid
        gx, gy = self.pressure_gradients(P)
        out = np.empty_like(self.vg)
        fields = (np.ascontiguousarray(u).ravel(), np.ascontiguousarray(v).ravel())
        self.source, self.side_gradient = [], []
        for ax, (e, kind, grad) in enumerate(((self.x, self.kind_x, gx),
                                              (self.y, self.kind_y, gy))):
            Y = K.half_drag(e[0], e[1], e[2], e[3], e[4], e[5], fields[ax], self.up[:, ax],
                            self.k, kind.size)
            if inertia is not None:
                Y -= self._inertia_terms(inertia[ax], ax)
            gside, src = np.empty(kind.size), np.empty(kind.size)
            pf = np.empty(self.vol_p.size)
            K.pressure_force(e[0], e[1], e[2], e[3], e[4], e[6], kind, grad.ravel(), Y,
                             fields[ax], self.up[:, ax], self.k, self.vface,
                             float(self.rho_g[ax]), self.vol_p, pf, gside, src)
            out[:, ax] = self.k * (self.vg[:, ax] - self.up[:, ax]) + pf
            shape = g.xface_shape if ax == 0 else g.yface_shape
            self.source.append(src.reshape(shape))
            self.side_gradient.append(gside.reshape(shape))
        return out

    def _inertia_terms(self, inertia, axis):
        """``Z[f, s] = I_h / (1 - phi_c)`` of the inner faces' halves, (nfaces, 2)."""
        one = 1.0 - (self.phic if axis == 0 else self.phic.T)
        inner = inertia if axis == 0 else inertia.transpose(1, 0, 2)
        Z = np.zeros(inner.shape)
        Z[1:-1, :, 0] = inner[1:-1, :, 0] / one[:-1]
        Z[1:-1, :, 1] = inner[1:-1, :, 1] / one[1:]
        if axis == 1:
            Z = Z.transpose(1, 0, 2)
        return np.ascontiguousarray(Z).reshape(-1, 2)

    def gas_source(self):
        """Force of the grains on the gas on every x- and y-face, N: the pairwise reaction
        of the last :meth:`forces`, face by face (on the sides without a momentum equation
        the reaction of their boundary halves, which the side takes up)."""
        return tuple(s.copy() for s in self.source)
