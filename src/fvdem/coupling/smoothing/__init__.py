"""A grain's void fraction and force spread over a kernel of physical width (issue 18.3).

The seed's SIMPLE coupling (seed 3.3.2, Fig. 3.8) puts a grain's solid area into the
cells its disc overlaps, exactly, and lets the grain see its own cells' gas. Both then
depend on the cell size: on cells of one grain diameter a lone grain fills most of its
cell and the gas there stalls and goes round through the next cells (docs/coupling.md).

``coupling.void_fraction = "smoothed"`` replaces the disc by a Gaussian of standard
deviation ``sigma = width / sqrt(2)`` centred on the grain. That is the kernel the
diffusion-based coarse graining of Sun & Xiao (2015, Int. J. Multiphase Flow 72, 233)
reaches after a diffusion time ``width^2 / 4`` in an unbounded domain (their bandwidth
``b`` = ``width`` here), written in closed form: the kernel's integral over every cell is
a product of two erf differences (:func:`fvdem.coupling.kernels.gaussian_cell_weights`),
with the kernel's mirror images in the sides (the no-flux condition of the diffusion:
a uniform packing stays uniform up to the walls), normalised per grain over the cells
the mesh holds, so the total solid area, volume and momentum source are conserved to
round-off, sides included. The same weights make
the void fraction, the momentum source on the gas faces and the gas velocity a grain
sees (its kernel-weighted mean), so Newton's third law stays pairwise (the exchange of
:mod:`fvdem.models.simple.exchange` is unchanged: it is handed these weights instead of
the disc's overlaps). That per-grain form (:class:`KernelDeposition`) touches (6 sigma / h
+ 1)^2 cells per grain; the model's default is the factorised form of nearly the same
kernel (:class:`CellFilter`, :func:`cic_matrix`, used by
:mod:`fvdem.models.simple.exchange.filtered`): bilinear weights on the cell centres
filtered by the same mirrored Gaussian on the cells (Capecelatro & Desjardins 2013,
J. Comput. Phys. 238: mollify, then filter), W = Omega F^T.

``coupling.slip = "undisturbed"`` estimates the gas velocity the grain would see
without its own force (self-induced velocity correction; Ireland & Desjardins 2017,
J. Comput. Phys. 338; Balachandar, Liu & Lakhote 2019, J. Comput. Phys.).
Here the estimate is for the seed's inviscid gas (seed 2.3), linearised about the
undisturbed slip ``s``: a force ``F`` spread with a Gaussian of transverse variance
``S^2`` in a slab of depth ``D`` slows the gas at its centre by exactly
``F / (2 sqrt(2 pi) rho s S D)`` (the streamwise momentum deficit ``F / (rho s)`` builds
up along the streamline through the kernel; half of it is reached at the centre; the
pressure part of the response vanishes there). With ``F = k(s) s`` and the closure's
``k = gamma V_p`` (kg/s) the slip seen is ``s - k(s) / (2 sqrt(2 pi) rho S D)``, and the
undisturbed slip is solved from it
(:func:`fvdem.models.simple.exchange.kernels.undisturbed_slip`).
``S^2 = 2 s_k^2 + h^2 / 6``: the kernel's variance ``s_k^2`` (``sigma^2``, or ``r^2 / 4``
of the disc with the cell void fraction) twice (deposit and gather) and the cell's
box ``h^2 / 12`` twice. In a box of width ``L`` across the slip the mean of that
deficit over the width cannot change (continuity: the box's flux is prescribed), which
takes a fraction ``sqrt(2 pi) S / L`` off the slowdown (measured: without it, a lone
grain on a 6 d kernel in a 36 d wide box got 1.15 of its drag at Re = 1). The linear
estimate holds while the slowdown is a fraction of ``s``, ``lambda = k / (2 sqrt(2 pi)
rho s S D) < 1/2`` (low Reynolds numbers on narrow kernels break it: docs/coupling.md
gives the measured range); the undisturbed slip is capped at twice the seen one.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from fvdem.coupling.kernels import gaussian_cell_weights
from fvdem.coupling.smoothing import kernels as K
from fvdem.coupling.voidfraction import grain_columns

CUT = 3.0          # kernel truncated at CUT sigma along each axis (then normalised)
SLIP_CAP = 2.0     # undisturbed slip at most SLIP_CAP x the slip seen


def sigma_of(width):
    """Gaussian standard deviation (m) of a Sun & Xiao bandwidth ``width`` (m)."""
    return float(width) / math.sqrt(2.0)


def self_coefficient(rho, depth):
    """``1 / (2 sqrt(2 pi) rho D)``, m^2/kg: the inviscid self-induced slowdown per unit
    ``k / S`` (module docstring)."""
    return 1.0 / (2.0 * math.sqrt(2.0 * math.pi) * float(rho) * float(depth))


def self_induced_lambda(k, slip, rho, depth, s_eff):
    """``lambda = k / (2 sqrt(2 pi) rho s S D)``: the slowdown over the slip (module
    docstring); the linear estimate holds for lambda < 1/2."""
    return self_coefficient(rho, depth) * np.asarray(k) / (np.asarray(slip) * s_eff)


class KernelDeposition:
    """Gaussian-kernel "overlaps" of grains on a :class:`~fvdem.grid.mesh.StaggeredGrid`.

    Drop-in for :class:`fvdem.coupling.voidfraction.ExactAreaDeposition`'s
    :meth:`overlaps`: the grain-major CSR ``(indptr, cells, areas)``, each grain's areas
    summing to ``pi r^2`` to round-off.

    Parameters
    ----------
    grid : StaggeredGrid.  width : Sun & Xiao bandwidth, m (sigma = width / sqrt 2).
    """

    def __init__(self, grid, width):
        if not width > 0:
            raise ValueError(f"kernel width must be > 0 m, got {width!r}")
        self.grid, self.width, self.sigma = grid, float(width), sigma_of(width)

    def overlaps(self, position, radius):
        """CSR triplet (indptr, cells, areas) of the grains' kernel weights, m^2."""
        x, y, radius = grain_columns(position, radius)
        g = self.grid
        return gaussian_cell_weights(x, y, np.pi * radius**2,
                                     self.sigma, CUT, float(g.origin[0]), float(g.origin[1]),
                                     g.dx, g.dy, int(g.nx), int(g.ny))


def _filter_1d(n, h, sigma, cut=CUT):
    """1-D filter of n cells, banded: column j = the Gaussian centred on cell centre j
    integrated over every cell within ``cut sigma``, with its mirror images in the two
    ends, normalised to sum to one (the deposit of cell j conserved). Returns ``(lo, cnt,
    wt)``: column j's entries ``wt[j, :cnt[j]]`` on cells ``lo[j] ...`` (the layout of
    :mod:`fvdem.coupling.smoothing.kernels`)."""
    from scipy.special import erf
    xc = (np.arange(n) + 0.5) * h
    edges = np.arange(n + 1) * h
    reach = int(math.ceil(cut * sigma / h))
    lo = np.empty(n, dtype=np.int64)
    cnt = np.empty(n, dtype=np.int64)
    wt = np.zeros((n, min(2 * reach + 1, n)))
    s = 1.0 / (math.sqrt(2.0) * sigma)
    for j in range(n):
        a, b = max(j - reach, 0), min(j + reach, n - 1)
        e = edges[a:b + 2]
        c = xc[j]
        cdf = erf((e - c) * s) + erf((e + c) * s) + erf((e - (2 * n * h - c)) * s)
        w = 0.5 * np.diff(cdf)
        lo[j], cnt[j] = a, b - a + 1
        wt[j, :b - a + 1] = w / w.sum()
    return lo, cnt, wt


class CellFilter:
    """The separable Gaussian cell filter F (cells x cells) of bandwidth ``width`` (m):
    ``spread(q) = Fx q Fy^T`` (a cell field's mass moved, conserved), ``gather(f) = Fx^T f
    Fy`` (its transpose), q and f (nx, ny) or flat; both return (nx, ny). The two banded
    1-D filters are built once (:attr:`bands`, the kernels' arguments
    ``lox, cntx, wx, loy, cnty, wy``); :meth:`to_cells` and :meth:`to_grains` apply
    ``F Omega^T`` and ``Omega F^T`` with the grains' bilinear weights of :meth:`cic`."""

    def __init__(self, grid, width):
        self.grid, self.sigma = grid, sigma_of(width)
        self.bands = (*_filter_1d(grid.nx, grid.dx, self.sigma),
                      *_filter_1d(grid.ny, grid.dy, self.sigma), int(grid.nx), int(grid.ny))

    def _fields(self, q):
        q = np.asarray(q, dtype=float)
        return np.ascontiguousarray(q.reshape(-1, self.grid.ncells))

    def spread(self, q):
        out = np.empty((1, self.grid.ncells))
        K.filter_spread(self._fields(q), *self.bands, out)
        return out.reshape(self.grid.shape)

    def gather(self, f):
        out = np.empty((1, self.grid.ncells))
        K.filter_gather(self._fields(f), *self.bands, out)
        return out.reshape(self.grid.shape)

    def cic(self, position):
        """:func:`cic` of the grains at ``position`` on this filter's grid."""
        return cic(self.grid, position)

    def to_cells(self, omega, vals):
        """``F Omega^T vals``: grain values vals (N, m) on the cells, (m, ncells)."""
        vals = np.ascontiguousarray(vals, dtype=float)
        out = np.empty((vals.shape[1], self.grid.ncells))
        K.to_cells(*omega, vals, *self.bands, out)
        return out

    def to_grains(self, omega, f, out=None):
        """``Omega F^T f``: cell fields f (m, ncells) at the grains, (N, m) (into out)."""
        f = np.ascontiguousarray(f, dtype=float).reshape(-1, self.grid.ncells)
        if out is None:
            out = np.empty((omega[0].shape[0], f.shape[0]))
        K.to_grains(*omega, f, *self.bands, out)
        return out


def cic(grid, position):
    """Bilinear (cloud-in-cell) weights ``(cell, w)``, (N, 4) each, of the grains at
    ``position`` (N, 2) on the cell centres (:func:`.kernels.cic_weights`): flat cell
    indices and weights, rows summing to one; grains beyond the outer cell centres go to
    the outer cells."""
    pos = np.asarray(position, dtype=float).reshape(-1, 2)
    cell = np.empty((pos.shape[0], 4), dtype=np.int64)
    w = np.empty((pos.shape[0], 4))
    K.cic_weights(np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1]),
                  float(grid.origin[0]), float(grid.origin[1]), grid.dx, grid.dy,
                  int(grid.nx), int(grid.ny), cell, w)
    return cell, w


def cic_matrix(grid, position):
    """:func:`cic` as a CSR matrix Omega (N x cells) (tests, analysis)."""
    cell, w = cic(grid, position)
    n = cell.shape[0]
    return sp.csr_matrix((w.ravel(), (np.repeat(np.arange(n), 4), cell.ravel())),
                         shape=(n, grid.ncells))


def cic_variance(grid, position):
    """Variance (N, 2), m^2, of every grain's bilinear weights about the grain along x and
    y: ``t (1 - t) h^2`` (t the grain's place between two cell centres; 0 past the
    outer centres, where one cell takes it all; :func:`.kernels.cic_variance`)."""
    pos = np.asarray(position, dtype=float).reshape(-1, 2)
    out = np.empty_like(pos)
    K.cic_variance(np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1]),
                   float(grid.origin[0]), float(grid.origin[1]), grid.dx, grid.dy,
                   int(grid.nx), int(grid.ny), out)
    return out
