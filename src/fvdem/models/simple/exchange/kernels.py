"""Numba kernels of the SIMPLE grain <-> gas exchange (seed 2.2.2, 3.3.2; architecture rule 2).

Arrays and scalars only; the wrapper is :class:`fvdem.models.simple.exchange.GrainExchange`,
which documents the scheme (docs/simple.md, "Coupling"). Along each axis every
disc-cell overlap of a grain becomes two *half-cell entries*: the lower half of the
cell belongs to the control volume of the cell's lower face (slot 1 of that face: the
half above it), the upper half to that of its upper face (slot 0: the half below it),
each with half of the grain's area fraction in the cell. Per entry the kernels keep the
face, the slot, the weight ``w``, the velocity ratio ``r = eps_f / eps_c`` (the cell's
interstitial velocity from the face's superficial one), ``c = 1 / (1 - phi_c)`` and the
pressure weight ``wp``. Every loop is serial in a fixed order (reproducible bits).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fvdem.jit import JIT
from fvdem.coupling.kernels import gamma_drag


#: face kinds of ``fkind``: interior (solved, two halves), pressure side (solved, one
#: half), any other side (no momentum equation, one half)
INNER, PRESSURE_SIDE, OTHER_SIDE = 0, 1, 2


@nb.njit(**JIT)
def _faces(c, ny, axis):
    """Lower and upper face of cell c (flat i * ny + j) normal to x (axis 0) or y (1)."""
    if axis == 0:
        return c, c + ny
    i = c // ny
    return c + i, c + i + 1


@nb.njit(**JIT)
def cell_sums(indptr, cells, areas, grain_area, grain_volume, ncells):
    """Solid area (m^2) and solid volume (m^3) of the grains in every cell."""
    solid = np.zeros(ncells)
    volume = np.zeros(ncells)
    for p in range(indptr.size - 1):
        vp = grain_volume[p] / grain_area[p]
        for e in range(indptr[p], indptr[p + 1]):
            solid[cells[e]] += areas[e]
            volume[cells[e]] += areas[e] * vp
    return solid, volume


@nb.njit(**JIT)
def grain_means(indptr, cells, areas, grain_area, field):
    """Area-weighted mean of a cell field over every grain's disc, (N,)."""
    out = np.zeros(indptr.size - 1)
    for p in range(indptr.size - 1):
        s = 0.0
        for e in range(indptr[p], indptr[p + 1]):
            s += areas[e] * field[cells[e]]
        out[p] = s / grain_area[p]
    return out


@nb.njit(**JIT)
def half_entries(indptr, cells, areas, grain_area, ny, axis, eps, eps_face, phi, pscale):
    """The half-cell entries of every grain along ``axis`` (module docstring).

    ``indptr, cells, areas``: the grain-major CSR of the exact disc-cell overlaps (cells
    flat ``i * ny + j``); ``eps``, ``phi``, ``pscale``: flat cell fields (closure void
    fraction, clipped solid volume fraction, pressure-weight scale); ``eps_face``: flat
    face void fraction of the continuity equation. Returns ``(ptr, face, slot, w, r, c,
    wp)``, grain-major with ``ptr = 2 indptr``.
    """
    n = indptr.size - 1
    m = areas.size
    ptr = 2 * indptr
    face = np.empty(2 * m, dtype=np.int64)
    slot = np.empty(2 * m, dtype=np.int64)
    w = np.empty(2 * m)
    r = np.empty(2 * m)
    c = np.empty(2 * m)
    wp = np.empty(2 * m)
    for p in range(n):
        inv = 0.5 / grain_area[p]
        for e in range(indptr[p], indptr[p + 1]):
            cell = cells[e]
            lo, hi = _faces(cell, ny, axis)
            a = areas[e] * inv
            for k, f, s in ((2 * e, lo, 1), (2 * e + 1, hi, 0)):
                face[k] = f
                slot[k] = s
                w[k] = a
                r[k] = eps_face[f] / eps[cell]
                c[k] = 1.0 / (1.0 - phi[cell])
                wp[k] = a * pscale[cell]
    return ptr, face, slot, w, r, c, wp


@nb.njit(**JIT)
def gather(ptr, face, w, r, field, out):
    """``out[p] = sum_e w_e r_e field[face_e]``: the interstitial gas velocity at the grains."""
    for p in range(ptr.size - 1):
        s = 0.0
        for e in range(ptr[p], ptr[p + 1]):
            s += w[e] * r[e] * field[face[e]]
        out[p] = s


@nb.njit(**JIT)
def _spread(ptr, face, w, r, c, fkind, phi_face, k, up, kf, sf):
    """Lumped drag on the solved faces: ``kf = sum q w k r``, ``sf = sum q w k u_p`` with
    ``q = (1 - phi_f) c``, the share of a half-cell's drag in its face's balance."""
    kf[:] = 0.0
    sf[:] = 0.0
    for p in range(ptr.size - 1):
        for e in range(ptr[p], ptr[p + 1]):
            f = face[e]
            if fkind[f] != OTHER_SIDE:
                q = (1.0 - phi_face[f]) * c[e] * w[e] * k[p]
                kf[f] += q * r[e]
                sf[f] += q * up[p]


@nb.njit(**JIT)
def viscous_tau(vtab, row, R):
    """The viscous factor ``tau(R)`` of :mod:`fvdem.coupling.selfinduced` from row ``row``
    of its table ``vtab`` (``[log R_0, d log R, tau_0 ..]``): linear in ``log R``, 1 above
    the table (the inviscid limit), proportional to ``R`` below it (Stokes: ``du`` ~ ``F``)."""
    n = vtab.shape[1] - 2
    x = (math.log(R) - vtab[row, 0]) / vtab[row, 1]
    if x >= n - 1:
        return 1.0
    if x <= 0.0:
        return vtab[row, 2] * R / math.exp(vtab[row, 0])
    i = int(x)
    t = x - i
    return (1.0 - t) * vtab[row, 2 + i] + t * vtab[row, 3 + i]


@nb.njit(**JIT)
def undisturbed_slip(code, eps, slip, sx, sy, d, vol, mu, rho, selfc, s2x, s2y, hx2, hy2, lx,
                     ly, cap, vtab):
    """Undisturbed slip of one grain from the slip it sees, and its drag ``k`` (kg/s).

    The gas's linear inviscid response at the grain to the grain's own force ``k s``
    spread with transverse variance ``S^2 = 2 s2 + h^2 / 6`` (deposit and gather; ``s2``
    and ``h`` the kernel's variance and the cell size across the slip, from ``s2x, s2y``,
    ``hx2, hy2`` and the direction ``sx, sy``) is a
    slowdown ``selfc k / S`` (``selfc = 1 / (2 sqrt(2 pi) rho D)``,
    :mod:`fvdem.coupling.smoothing`) less the box's mean mode, a factor ``1 - sqrt(2 pi)
    S / L`` with ``L`` the box's width across the slip (``lx``, ``ly``), so ``s = slip +
    a k(s)``, solved by fixed-point iteration (k grows slower than s) and capped at
    ``cap`` times ``slip``.

    The viscous gas (``vtab`` the table of :func:`fvdem.coupling.selfinduced.factor_table`,
    shape (2, n + 2); an empty one: the inviscid gas): ``a`` is multiplied by the factor
    ``tau(R)``, ``R = rho s S / mu`` (:func:`viscous_tau`, rows blended by the slip's
    direction cosines squared), and ``s - slip - a(s) k(s) = 0`` is solved on ``[slip,
    cap slip]`` by the Illinois variant of regula falsi (``lambda = a k / s`` may be
    close to 1 there, where a fixed-point iteration crawls).
    Returns ``(s, k(s))``.
    """
    k = gamma_drag(code, eps, slip, d, mu, rho) * vol
    if selfc <= 0.0 or slip <= 0.0:
        return slip, k
    ex, ey = sx / slip, sy / slip
    s2 = s2x * ey * ey + s2y * ex * ex
    big_s = math.sqrt(2.0 * s2 + (hx2 * ey * ey + hy2 * ex * ex) / 6.0)
    width = 1.0 / (abs(ey) / lx + abs(ex) / ly)
    a = selfc / big_s * max(1.0 - math.sqrt(2.0 * math.pi) * big_s / width, 0.0)
    if vtab.shape[1] > 0:
        return _viscous_root(code, eps, slip, d, vol, mu, rho, a, big_s, ex * ex, ey * ey,
                             cap, vtab)
    s = slip
    for _ in range(100):
        s_new = min(slip + a * k, cap * slip)
        k = gamma_drag(code, eps, s_new, d, mu, rho) * vol
        if abs(s_new - s) <= 1e-13 * s_new:
            s = s_new
            break
        s = s_new
    return s, k


@nb.njit(**JIT)
def _viscous_excess(code, eps, slip, s, d, vol, mu, rho, a, big_s, wx, wy, vtab):
    """``(g, k)``: ``g = s - slip - a tau(R(s)) k(s)`` of :func:`undisturbed_slip`."""
    R = rho * s * big_s / mu
    tau = wx * viscous_tau(vtab, 0, R) + wy * viscous_tau(vtab, 1, R)
    k = gamma_drag(code, eps, s, d, mu, rho) * vol
    return s - slip - a * tau * k, k


@nb.njit(**JIT)
def _viscous_root(code, eps, slip, d, vol, mu, rho, a, big_s, wx, wy, cap, vtab):
    """The viscous branch of :func:`undisturbed_slip`: Illinois regula falsi on
    ``[slip, cap slip]``; ``cap slip`` where no root lies below it."""
    lo, hi = slip, cap * slip
    glo, klo = _viscous_excess(code, eps, slip, lo, d, vol, mu, rho, a, big_s, wx, wy, vtab)
    ghi, khi = _viscous_excess(code, eps, slip, hi, d, vol, mu, rho, a, big_s, wx, wy, vtab)
    if ghi <= 0.0:
        return hi, khi
    if glo >= 0.0:
        return lo, klo
    s, k = hi, khi
    for _ in range(200):
        s = hi - ghi * (hi - lo) / (ghi - glo)
        g, k = _viscous_excess(code, eps, slip, s, d, vol, mu, rho, a, big_s, wx, wy, vtab)
        if abs(g) <= 1e-14 * s or abs(hi - lo) <= 1e-14 * s:
            break
        if g * ghi < 0.0:
            lo, glo = hi, ghi
        else:
            glo *= 0.5
        hi, ghi = s, g
    return s, k


@nb.njit(**JIT)
def drag_exchange(x, y, fkx, fky, phix, phiy, u, v, up, eps_p, d_p, vol_p, code, mu, rho, k,
                  vg, kx, sx, ky, sy, selfc, s2, hx2, hy2, lx, ly, cap, vtab):
    """Drag of every grain and its lumped implicit share on the faces (seed 2.2.2).

    ``x``, ``y``: the entry tuples of :func:`half_entries` of both axes; ``fkx``,
    ``fky`` face kinds; ``phix``, ``phiy`` face solid fractions; u, v flat face
    velocities. Gas velocity at the grains ``vg``, slip, the closure's ``k_p = gamma
    V_p`` (kg/s; ``code`` of :func:`gamma_drag`, or -1: ``k`` given), then ``kx``,
    ``sx`` (and y) on the solved faces (:func:`_spread`). With ``selfc > 0`` the slip
    is the undisturbed one (:func:`undisturbed_slip`; ``s2`` (N, 2) the kernel variance
    of every grain along x and y, m^2) and ``k_p`` is scaled by undisturbed / seen slip,
    so that the force ``k_p (vg - up)`` is the closure's at the undisturbed slip, along
    the seen one (``vtab``: the viscous gas's table, :func:`undisturbed_slip`).
    """
    gather(x[0], x[1], x[3], x[4], u, vg[:, 0])
    gather(y[0], y[1], y[3], y[4], v, vg[:, 1])
    if code >= 0:
        grain_drag(vg, up, eps_p, d_p, vol_p, code, mu, rho, selfc, s2, hx2, hy2, lx, ly, cap,
                   vtab, k)
    _spread(x[0], x[1], x[3], x[4], x[5], fkx, phix, k, up[:, 0], kx, sx)
    _spread(y[0], y[1], y[3], y[4], y[5], fky, phiy, k, up[:, 1], ky, sy)


@nb.njit(**JIT)
def grain_drag(vg, up, eps_p, d_p, vol_p, code, mu, rho, selfc, s2, hx2, hy2, lx, ly, cap, vtab,
               k):
    """The closure's ``k_p`` (kg/s) of every grain from its gas velocity ``vg`` (the drag
    part of :func:`drag_exchange`, for the factorised smoothed exchange)."""
    for p in range(up.shape[0]):
        rx, ry = vg[p, 0] - up[p, 0], vg[p, 1] - up[p, 1]
        slip = math.hypot(rx, ry)
        if selfc > 0.0:
            s, kp = undisturbed_slip(code, eps_p[p], slip, rx, ry, d_p[p], vol_p[p], mu,
                                     rho, selfc, s2[p, 0], s2[p, 1], hx2, hy2, lx, ly,
                                     cap, vtab)
            k[p] = kp * s / slip if slip > 0.0 else kp
        else:
            k[p] = gamma_drag(code, eps_p[p], slip, d_p[p], mu, rho) * vol_p[p]


@nb.njit(**JIT)
def half_drag(ptr, face, slot, w, r, c, field, up, k, nfaces):
    """``X[f, s] = S_h / (1 - phi_c)`` of every half-cell h (face f, slot s), with ``S_h``
    the drag force of the half's grains on the gas along this axis, N."""
    X = np.zeros((nfaces, 2))
    for p in range(ptr.size - 1):
        for e in range(ptr[p], ptr[p + 1]):
            f = face[e]
            X[f, slot[e]] -= w[e] * k[p] * (r[e] * field[f] - up[p]) * c[e]
    return X


@nb.njit(**JIT)
def pressure_force(ptr, face, slot, w, r, wp, fkind, grad, Y, field, up, k, vface, rho_g,
                   vol_p, out, gside, src):
    """Pressure-gradient force ``-V_p sum_e wp_e G_e`` of every grain along one axis, N,
    and the pairwise reaction of drag and pressure force on the faces, ``src`` (N).

    The gradient of a half-cell (docs/simple.md): inside the mesh ``G_f + (Y_h -
    Y_other) / V_f`` with ``Y = X - Z`` (drag minus upwind inertia of the half, over
    ``1 - phi_c``): the face gradient corrected so that each half carries its own
    forces; on a pressure side ``G_f``; on any other side the half's own balance
    ``rho g + Y_h / (V_f / 2)``, also written into ``gside`` (0 elsewhere).
    """
    gside[:] = 0.0
    src[:] = 0.0
    for f in range(fkind.size):
        if fkind[f] == OTHER_SIDE:
            gside[f] = rho_g + (Y[f, 0] + Y[f, 1]) / (0.5 * vface)
    for p in range(ptr.size - 1):
        s = 0.0
        for e in range(ptr[p], ptr[p + 1]):
            f = face[e]
            kind = fkind[f]
            if kind == INNER:
                g = grad[f] + (Y[f, slot[e]] - Y[f, 1 - slot[e]]) / vface
            elif kind == PRESSURE_SIDE:
                g = grad[f]
            else:
                g = gside[f]
            s += wp[e] * g
            src[f] += wp[e] * vol_p[p] * g - w[e] * k[p] * (r[e] * field[f] - up[p])
        out[p] = -vol_p[p] * s
