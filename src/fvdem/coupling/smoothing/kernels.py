"""Numba kernels of the factorised smoothing kernel W = Omega F^T (docs/coupling.md).

Omega: the bilinear (cloud-in-cell) weights of every grain on the cell centres, 4 per
grain, kept as ``cell`` (N, 4) flat cell indices ``i * ny + j`` and ``w`` (N, 4) weights.
F: the separable mirrored Gaussian cell filter, one banded 1-D filter per axis: column
``a`` of an axis' filter (the deposit of cell ``a`` along that axis) has ``cnt[a]``
entries ``wt[a, :cnt[a]]`` on cells ``lo[a], lo[a] + 1, ...``
(:class:`fvdem.coupling.smoothing.CellFilter`). Cell fields are field-major, ``(m,
nx * ny)`` (m fields at once), grain values grain-major ``(N, m)``.

* :func:`to_cells`: ``F Omega^T vals``: grain quantities deposited on the cells;
* :func:`to_grains`: ``Omega F^T f``: cell fields seen by the grains, the exact transpose;
* :func:`drag_carriers`: the cell carriers of the drag, ``F Omega^T k`` and the
  k-weighted mean grain velocity ``F Omega^T (k u_p) / F Omega^T k``.

Every loop is serial in a fixed order: the same bits for any thread count. Kernels take
arrays and scalars only (docs/architecture.md rule 2).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fvdem.jit import JIT


@nb.njit(**JIT)
def _axis_weights(x, o, h, n):
    """Lower and upper cell centre of a coordinate and the upper one's weight t: the
    outer cells take all of a grain beyond the outer cell centres."""
    xi = (x - o) / h - 0.5
    i0 = math.floor(xi)
    t = min(max(xi - i0, 0.0), 1.0)
    lo = min(max(i0, 0), n - 1)
    hi = min(max(i0 + 1, 0), n - 1)
    return int(lo), int(hi), t


@nb.njit(**JIT)
def cic_weights(px, py, ox, oy, dx, dy, nx, ny, cell, w):
    """Bilinear weights of every grain on the cell centres into ``cell``, ``w`` (N, 4):
    (lower x, lower y), (lower x, upper y), (upper x, lower y), (upper x, upper y)."""
    for p in range(px.size):
        ilo, ihi, tx = _axis_weights(px[p], ox, dx, nx)
        jlo, jhi, ty = _axis_weights(py[p], oy, dy, ny)
        cell[p, 0] = ilo * ny + jlo
        cell[p, 1] = ilo * ny + jhi
        cell[p, 2] = ihi * ny + jlo
        cell[p, 3] = ihi * ny + jhi
        w[p, 0] = (1.0 - tx) * (1.0 - ty)
        w[p, 1] = (1.0 - tx) * ty
        w[p, 2] = tx * (1.0 - ty)
        w[p, 3] = tx * ty


@nb.njit(**JIT)
def _axis_variance(x, o, h, n):
    xi = (x - o) / h - 0.5
    if xi < 0.0 or xi > n - 1:
        return 0.0
    t = xi - math.floor(xi)
    return t * (1.0 - t) * (h * h)


@nb.njit(**JIT)
def cic_variance(px, py, ox, oy, dx, dy, nx, ny, out):
    """Variance (N, 2), m^2, of every grain's bilinear weights along x and y into out:
    ``t (1 - t) h^2``, 0 past the outer cell centres (one cell takes it all)."""
    for p in range(px.size):
        out[p, 0] = _axis_variance(px[p], ox, dx, nx)
        out[p, 1] = _axis_variance(py[p], oy, dy, ny)


@nb.njit(**JIT)
def filter_spread(q, lox, cntx, wx, loy, cnty, wy, nx, ny, out):
    """``out = Fx q Fy^T`` of every field of q (m, nx * ny): cell deposits moved."""
    m = q.shape[0]
    t = np.zeros((m, nx, ny))
    qq = q.reshape(m, nx, ny)
    for k in range(m):
        for a in range(nx):
            for r in range(cntx[a]):
                i = lox[a] + r
                c = wx[a, r]
                for j in range(ny):
                    t[k, i, j] += c * qq[k, a, j]
    out[:, :] = 0.0
    oo = out.reshape(m, nx, ny)
    for k in range(m):
        for i in range(nx):
            for b in range(ny):
                s = t[k, i, b]
                for r in range(cnty[b]):
                    oo[k, i, loy[b] + r] += wy[b, r] * s


@nb.njit(**JIT)
def filter_gather(f, lox, cntx, wx, loy, cnty, wy, nx, ny, out):
    """``out = Fx^T f Fy`` of every field of f (m, nx * ny): the transpose of
    :func:`filter_spread`."""
    m = f.shape[0]
    t = np.zeros((m, nx, ny))
    ff = f.reshape(m, nx, ny)
    for k in range(m):
        for a in range(nx):
            for r in range(cntx[a]):
                i = lox[a] + r
                c = wx[a, r]
                for j in range(ny):
                    t[k, a, j] += c * ff[k, i, j]
    oo = out.reshape(m, nx, ny)
    for k in range(m):
        for a in range(nx):
            for b in range(ny):
                s = 0.0
                for r in range(cnty[b]):
                    s += wy[b, r] * t[k, a, loy[b] + r]
                oo[k, a, b] = s


@nb.njit(**JIT)
def to_cells(cell, w, vals, lox, cntx, wx, loy, cnty, wy, nx, ny, out):
    """``out = F Omega^T vals``: the grains' quantities vals (N, m) on the cells, out
    (m, nx * ny). Conserves every column's sum (F's columns and Omega's rows sum to one)."""
    m = vals.shape[1]
    q = np.zeros((m, nx * ny))
    for p in range(cell.shape[0]):
        for c in range(4):
            e, we = cell[p, c], w[p, c]
            for k in range(m):
                q[k, e] += we * vals[p, k]
    filter_spread(q, lox, cntx, wx, loy, cnty, wy, nx, ny, out)


@nb.njit(**JIT)
def to_grains(cell, w, f, lox, cntx, wx, loy, cnty, wy, nx, ny, out):
    """``out = Omega F^T f``: the cell fields f (m, nx * ny) seen by the grains, out (N, m)."""
    m = f.shape[0]
    g = np.empty((m, nx * ny))
    filter_gather(f, lox, cntx, wx, loy, cnty, wy, nx, ny, g)
    for p in range(cell.shape[0]):
        for k in range(m):
            s = 0.0
            for c in range(4):
                s += w[p, c] * g[k, cell[p, c]]
            out[p, k] = s


@nb.njit(**JIT)
def drag_carriers(cell, w, k, up, lox, cntx, wx, loy, cnty, wy, nx, ny, kc, upc):
    """The drag's cell carriers: ``kc = F Omega^T k`` (kg/s, (nx * ny,)) and ``upc`` (2,
    nx * ny) = ``F Omega^T (k u_p) / kc`` (0 where kc = 0), m/s."""
    n = cell.shape[0]
    vals = np.empty((n, 3))
    for p in range(n):
        vals[p, 0] = k[p]
        vals[p, 1] = k[p] * up[p, 0]
        vals[p, 2] = k[p] * up[p, 1]
    q = np.empty((3, nx * ny))
    to_cells(cell, w, vals, lox, cntx, wx, loy, cnty, wy, nx, ny, q)
    for e in range(nx * ny):
        kc[e] = q[0, e]
        if q[0, e] > 0.0:
            upc[0, e] = q[1, e] / q[0, e]
            upc[1, e] = q[2, e] / q[0, e]
        else:
            upc[0, e] = 0.0
            upc[1, e] = 0.0
