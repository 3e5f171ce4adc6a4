"""The smoothed exchange in factorised form: W = Omega F^T (docs/coupling.md, "Cost").

A grain's weights on the cells are its bilinear (cloud-in-cell) weights onto the cell
centres, Omega (N x cells, 4 per grain, rows summing to one, centroid exact), filtered by
the separable Gaussian F of :func:`fvdem.coupling.smoothing.cell_filter` (cells x cells,
mirrored in the sides, columns summing to one): the two-step filter of Capecelatro &
Desjardins (2013). Every exchange term of :class:`.GrainExchange` is linear in the
weights with factors that live on cells or faces, so the exchange is run on *cell
carriers* (one per cell, holding ``K_c = F Omega^T k``, ``F Omega^T (k u_p)`` and ``F
Omega^T V_p``) with the same kernels, and the grains see the gathered cell fields
``Omega F^T f``. The work is per cell x filter length plus 4 entries per grain, not per
grain x kernel size, and Newton's third law stays pairwise (the spread is the gather's
exact transpose): sum of the grain forces = minus the gas source to round-off.
"""

from __future__ import annotations

import numpy as np

from fvdem.coupling import smoothing
from fvdem.coupling.smoothing import kernels as SK
from fvdem.models.simple.exchange import PHI_MAX, GrainExchange
from fvdem.models.simple.exchange import kernels as K
from fvdem.grid.operators import mean_c2f


class FilteredExchange(GrainExchange):
    """:class:`.GrainExchange` with the factorised smoothing kernel of bandwidth ``width``.

    The grains' bilinear weights are computed once per :meth:`update`
    (:func:`fvdem.coupling.smoothing.cic`); every gather and spread is one kernel call of
    :mod:`fvdem.coupling.smoothing.kernels` over all its fields at once."""

    def __init__(self, *args, width, **kw):
        super().__init__(*args, **kw)
        g = self.grid
        self.filt = smoothing.CellFilter(g, width)
        n = g.ncells
        self._cptr = np.arange(n + 1, dtype=np.int64)
        self._ccells = np.arange(n, dtype=np.int64)
        self._ones = np.ones(n)
        self._ut = np.empty((2, n))     # the cells' interstitial gas velocity, x and y
        self.kc = np.zeros(n)           # the drag carriers: F Omega^T k, kg/s
        self.upc = np.zeros((2, n))     # and their k-weighted grain velocity, m/s

    def overlaps(self, position, radius):
        raise NotImplementedError("FilteredExchange has no per-grain overlaps")

    def solid_area(self, position, radius):
        """Smoothed solid area per cell (nx, ny), m^2, of the grains given."""
        area = np.pi * np.asarray(radius, dtype=float).reshape(-1, 1) ** 2
        return self.filt.to_cells(self.filt.cic(position), area).reshape(self.grid.shape)

    def update(self, particles):
        """Deposit the grains where they are now: fields, carriers (module docstring)."""
        g = self.grid
        self.om = self.filt.cic(particles.position)
        ap, vp = np.asarray(particles.area, float), np.asarray(particles.volume, float)
        sv = self.filt.to_cells(self.om, np.column_stack([ap, vp]))
        self.solid2 = sv[0].reshape(g.shape)
        volume = sv[1]
        eps = self.void_fraction = self.eps3(self.solid2)
        self.eps_p = self.gather(eps)
        phic = np.minimum(volume / self.vface, PHI_MAX)
        pscale = np.where(volume > 0, phic * self.vface / np.where(volume > 0, volume, 1.0), 1.0)
        self.phic = phic.reshape(g.shape)
        self.phix, self.phiy = mean_c2f(self.phic, 0), mean_c2f(self.phic, 1)
        ex, ey = mean_c2f(eps, 0).ravel(), mean_c2f(eps, 1).ravel()
        ones = self._ones
        flat = eps.ravel()
        self.x = K.half_entries(self._cptr, self._ccells, ones, ones, g.ny, 0, flat, ex, phic,
                                pscale)
        self.y = K.half_entries(self._cptr, self._ccells, ones, ones, g.ny, 1, flat, ey, phic,
                                pscale)
        self.vol_c = volume
        self.up = np.where(particles.fixed[:, None], 0.0, particles.velocity)
        self.d_p = 2.0 * np.asarray(particles.radius, dtype=float)
        self.vol_p = vp
        self.k = np.zeros(particles.n)
        self.vg = np.zeros((particles.n, 2))
        if self.selfc > 0:  # kernel variance along x, y: the Gaussian's and the CIC's
            self.s2 = self.filt.sigma**2 + smoothing.cic_variance(g, particles.position)

    def gather(self, field):
        """``Omega F^T field``: a cell field at the grains, (N,)."""
        return self.filt.to_grains(self.om, field)[:, 0]

    def spread(self, q):
        """``F Omega^T q``: grain quantities (N,) summed onto the cells, flat (ncells,)."""
        return self.filt.to_cells(self.om, np.reshape(q, (-1, 1)))[0]

    def coupling(self, u, v, P=None, keep_k=False):
        """As :meth:`.GrainExchange.coupling`, on the cell carriers."""
        g = self.grid
        u, v = np.ascontiguousarray(u).ravel(), np.ascontiguousarray(v).ravel()
        ut = self._ut
        for e, field, out in ((self.x, u, ut[0]), (self.y, v, ut[1])):
            K.gather(e[0], e[1], e[3], e[4], field, out)   # the cells' interstitial velocity
        self.filt.to_grains(self.om, ut, self.vg)
        if not keep_k:
            if self.code >= 0:
                K.grain_drag(self.vg, self.up, self.eps_p, self.d_p, self.vol_p, self.code,
                             self.mu, self.rho, self.selfc, self.s2, g.dx**2, g.dy**2, g.lx,
                             g.ly, self.cap, self.vtab, self.k)
            else:
                slip = np.hypot(*(self.vg - self.up).T)
                self.k = self.closure(self.eps_p, slip, self.d_p, self.mu, self.rho) * self.vol_p
        SK.drag_carriers(*self.om, self.k, self.up, *self.filt.bands, self.kc, self.upc)
        kx, sx = np.empty(g.xface_shape), np.empty(g.xface_shape)
        ky, sy = np.empty(g.yface_shape), np.empty(g.yface_shape)
        for e, kind, phif, upc, kf, sf in ((self.x, self.kind_x, self.phix, self.upc[0], kx,
                                            sx), (self.y, self.kind_y, self.phiy,
                                                  self.upc[1], ky, sy)):
            K._spread(e[0], e[1], e[3], e[4], e[5], kind, phif.ravel(), self.kc, upc,
                      kf.ravel(), sf.ravel())
        return kx, sx, ky, sy, self.phix, self.phiy, self.phic

    def forces(self, u, v, P, inertia=None):
        """As :meth:`.GrainExchange.forces`, on the cell carriers, gathered to the grains."""
        self.coupling(u, v, P)
        g = self.grid
        gx, gy = self.pressure_gradients(P)
        fields = (np.ascontiguousarray(u).ravel(), np.ascontiguousarray(v).ravel())
        ones = self._ones
        gc = np.empty((2, g.ncells))     # per unit carrier volume, along x and y
        self.source, self.side_gradient = [], []
        for ax, (e, kind, grad) in enumerate(((self.x, self.kind_x, gx),
                                              (self.y, self.kind_y, gy))):
            upc = self.upc[ax]
            Y = K.half_drag(e[0], e[1], e[2], e[3], e[4], e[5], fields[ax], upc, self.kc,
                            kind.size)
            if inertia is not None:
                Y -= self._inertia_terms(inertia[ax], ax)
            gside, src = np.empty(kind.size), np.empty(kind.size)
            scratch = np.empty(kind.size)
            # per unit carrier volume: -pscale_c (G_lo + G_hi) / 2, gathered to the grains
            K.pressure_force(e[0], e[1], e[2], e[3], e[4], e[6], kind, grad.ravel(), Y,
                             fields[ax], upc, self.kc, self.vface, float(self.rho_g[ax]),
                             ones, gc[ax], gside, scratch)
            pc = np.empty(g.ncells)
            K.pressure_force(e[0], e[1], e[2], e[3], e[4], e[6], kind, grad.ravel(), Y,
                             fields[ax], upc, self.kc, self.vface, float(self.rho_g[ax]),
                             self.vol_c, pc, gside, src)
            shape = g.xface_shape if ax == 0 else g.yface_shape
            self.source.append(src.reshape(shape))
            self.side_gradient.append(gside.reshape(shape))
        return self.k[:, None] * (self.vg - self.up) + self.vol_p[:, None] * \
            self.filt.to_grains(self.om, gc)
