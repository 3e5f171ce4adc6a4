"""Numba kernels of the operators: stencil values, face gradients, Laplacian values.

Arrays and scalars only (docs/architecture.md rule 2); wrapped by :mod:`.arrays` and
:mod:`.assembly`. Boundary kinds are the indices of ``fvdem.grid.operators.KINDS``.
"""

from __future__ import annotations

import numba as nb

from fvdem.jit import JIT


@nb.njit(**JIT)
def mean_c2xf_at(f, i, j):
    """:func:`~fvdem.grid.operators.mean_c2f` (axis 0, no wrap) of a cell field at x-face (i, j)."""
    nx = f.shape[0]
    if i == 0:
        return f[0, j]
    if i == nx:
        return f[nx - 1, j]
    return 0.5 * (f[i, j] + f[i - 1, j])


@nb.njit(**JIT)
def mean_c2yf_at(f, i, j):
    """:func:`~fvdem.grid.operators.mean_c2f` (axis 1, no wrap) of a cell field at y-face (i, j)."""
    ny = f.shape[1]
    if j == 0:
        return f[i, 0]
    if j == ny:
        return f[i, ny - 1]
    return 0.5 * (f[i, j] + f[i, j - 1])


@nb.njit(**JIT)
def stencil_fill(data, pP, pW, pE, pS, pN, aP, aW, aE, aS, aN):
    """Write 5-point coefficients into CSR ``data`` at fixed positions (Patankar's signs).

    Row k reads ``aP[k] x_k - aW[k] x_W - aE[k] x_E - aS[k] x_S - aN[k] x_N``; a
    neighbour position of -1 means no neighbour (its coefficient is dropped). Two
    neighbours sharing one entry (a periodic direction of two cells) add up.
    """
    data[:] = 0.0
    for k in range(pP.size):
        data[pP[k]] += aP[k]
        if pW[k] >= 0:
            data[pW[k]] -= aW[k]
        if pE[k] >= 0:
            data[pE[k]] -= aE[k]
        if pS[k] >= 0:
            data[pS[k]] -= aS[k]
        if pN[k] >= 0:
            data[pN[k]] -= aN[k]


# boundary kinds of the operator kernels (fvdem.grid.operators.KINDS, in that order);
# COMPLETE (conductance_fill only): a boundary face whose conductance needs no change
CLOSED, PRESSURE, FLUX, PERIODIC, COMPLETE = 0, 1, 2, 3, 4


@nb.njit(**JIT)
def face_gradient(p, dx, dy, kinds, kl, kr, kb, kt, vl, vr, vb, vt, cx, cy, gx, gy):
    """Face gradients of the cell field ``p`` with boundary conditions (operators module).

    ``kinds``: left, right, bottom, top codes (for periodic sides); ``kl`` .. ``kt``
    the code of each face along each side; ``vl`` .. ``vt`` the side values (along
    the side); ``cx``/``cy`` the face coefficients that turn a flux side into the
    gradient ``q_in / c`` (empty arrays: flux faces get zero). Writes ``gx`` (nx+1, ny)
    and ``gy`` (nx, ny+1).
    """
    nx, ny = p.shape
    use_c = cx.size > 0
    for j in range(ny):
        for i in range(1, nx):
            gx[i, j] = (p[i, j] - p[i - 1, j]) / dx
        if kinds[0] == PERIODIC:
            gx[0, j] = gx[nx, j] = (p[0, j] - p[nx - 1, j]) / dx
        else:
            gx[0, j] = _side_grad(kl[j], p[0, j], vl[j], -1.0, dx, cx[0, j] if use_c else 0.0)
            gx[nx, j] = _side_grad(kr[j], p[nx - 1, j], vr[j], 1.0, dx,
                                   cx[nx, j] if use_c else 0.0)
    for i in range(nx):
        for j in range(1, ny):
            gy[i, j] = (p[i, j] - p[i, j - 1]) / dy
        if kinds[2] == PERIODIC:
            gy[i, 0] = gy[i, ny] = (p[i, 0] - p[i, ny - 1]) / dy
        else:
            gy[i, 0] = _side_grad(kb[i], p[i, 0], vb[i], -1.0, dy, cy[i, 0] if use_c else 0.0)
            gy[i, ny] = _side_grad(kt[i], p[i, ny - 1], vt[i], 1.0, dy,
                                   cy[i, ny] if use_c else 0.0)


@nb.njit(**JIT)
def _side_grad(kind, cell, value, sign, h, c):
    """Boundary-face gradient: pressure one-sided, flux q_in / c (outward sign), else 0."""
    if kind == PRESSURE:
        return -sign * 2.0 * (cell - value) / h
    if kind == FLUX and c > 0.0:
        return sign * value / c
    return 0.0


@nb.njit(**JIT)
def laplacian_fill(cx, cy, dx, dy, kinds, kl, kr, kb, kt, vl, vr, vb, vt, b_flux,
                   pP, pW, pE, pS, pN, data, b):
    """Values of ``div(c grad P) = A P + b`` (operators.laplacian) on a Stencil5 pattern.

    Periodic directions use the mean of the two wrap faces' coefficients; a pressure
    face adds ``2 c / h^2`` to the diagonal and ``2 c P_b / h^2`` to ``b``; a flux face's
    inflow is in ``b_flux``. ``kl`` .. ``kt``: the code of each boundary face.
    The one five-point assembly, :func:`conductance_fill`, with conductances ``c / h^2``.
    """
    conductance_fill(cx, cy, 1.0 / (dx * dx), 1.0 / (dy * dy), kinds, kl, kr, kb, kt,
                     vl, vr, vb, vt, b_flux, False, -1.0, pP, pW, pE, pS, pN, data, b)


@nb.njit(**JIT)
def conductance_fill(cx, cy, sx, sy, kinds, kl, kr, kb, kt, vl, vr, vb, vt, b_flux, pin,
                     sign, pP, pW, pE, pS, pN, data, b):
    """The five-point matrix of a flux ``sum_f a_f (P_nb - P)`` on a Stencil5 pattern:
    the one assembly of both gas models' pressure equations (Darcy's Laplacian, SIMPLE's
    pressure correction, seed eq. 3.11).

    A face's conductance is ``a_f = c_f s`` (``s = sx`` on x-faces, ``sy`` on y-faces).
    Row ``r`` gets ``sign * sum_f a_f`` on the diagonal and ``-sign * a_f`` at each
    neighbour (``sign = -1``: ``div(c grad P)``, negative semi-definite; ``+1``: its
    negative, SPD). Boundary faces by kind (``kinds``: the sides', ``kl`` .. ``kt``: each
    face's): periodic sides use the mean of the two wrap faces; a pressure face counts
    twice on the diagonal (half-cell distance) and adds ``2 a_f P_b`` to ``b``; a closed
    or flux face is removed (its inflow is in ``b_flux``); a ``COMPLETE`` face keeps its
    one conductance (the caller's coefficient already holds the distance). ``pin``: the
    reference ``P(0, 0)`` decoupled from its neighbours (a closed box; symmetric).
    """
    nx, ny = b.shape
    data[:] = 0.0
    for i in range(nx):
        for j in range(ny):
            r = i * ny + j
            cw, ce, cs, cn = cx[i, j], cx[i + 1, j], cy[i, j], cy[i, j + 1]
            if kinds[0] == PERIODIC:
                if i == 0:
                    cw = 0.5 * (cx[0, j] + cx[nx, j])
                if i == nx - 1:
                    ce = 0.5 * (cx[0, j] + cx[nx, j])
            if kinds[2] == PERIODIC:
                if j == 0:
                    cs = 0.5 * (cy[i, 0] + cy[i, ny])
                if j == ny - 1:
                    cn = 0.5 * (cy[i, 0] + cy[i, ny])
            aw, ae, as_, an = cw * sx, ce * sx, cs * sy, cn * sy
            diag = ((aw + ae) + as_) + an
            bb = b_flux[i, j]
            if i == 0 and kinds[0] != PERIODIC:
                diag, bb = _side_term(kl[j], aw, vl[j], diag, bb)
            if i == nx - 1 and kinds[1] != PERIODIC:
                diag, bb = _side_term(kr[j], ae, vr[j], diag, bb)
            if j == 0 and kinds[2] != PERIODIC:
                diag, bb = _side_term(kb[i], as_, vb[i], diag, bb)
            if j == ny - 1 and kinds[3] != PERIODIC:
                diag, bb = _side_term(kt[i], an, vt[i], diag, bb)
            if pin and ((i == 0 and j == 0) or (i == 1 and j == 0)):
                aw = 0.0 if i == 1 else aw
                ae = 0.0 if i == 0 else ae
            if pin and ((i == 0 and j == 0) or (i == 0 and j == 1)):
                as_ = 0.0 if j == 1 else as_
                an = 0.0 if j == 0 else an
            b[i, j] = bb
            data[pP[r]] += sign * diag
            if pW[r] >= 0:
                data[pW[r]] -= sign * aw
            if pE[r] >= 0:
                data[pE[r]] -= sign * ae
            if pS[r] >= 0:
                data[pS[r]] -= sign * as_
            if pN[r] >= 0:
                data[pN[r]] -= sign * an


@nb.njit(**JIT)
def _side_term(kind, a, value, diag, bb):
    """A boundary face's share: pressure (one-sided, Dirichlet), as it is (complete) or none
    (closed, flux)."""
    if kind == PRESSURE:
        return diag + a, bb + 2.0 * a * value
    if kind == COMPLETE:
        return diag, bb
    return diag - a, bb


# -- viscous stress of a face field (the SIMPLE model's momentum, docs/simple.md) ----------
@nb.njit(**JIT)
def diffusion_f2f(cc, cn, h1, h2, depth, wall_lo, val_lo, cw_lo, wall_hi, val_hi, cw_hi,
                  out):
    """Finite-volume coefficients of ``div(c grad u)`` for a face field u along axis 0.

    ``u`` lives on the faces normal to the first axis, shape (n1, n2) (the x-faces; the
    y-faces with transposed arrays). The control volume of face i spans the halves of
    cells i-1 and i (half a cell at i = 0 and n1-1). Central differences: through the
    cell centres ``c_cell h2 D / h1`` (``cc`` (n1-1, n2)), through the nodes
    ``c_node L D / h2`` (``cn`` (n1, n2+1); L = h1, or h1/2 at the ends). No flux
    through the ends i = 0, n1-1 (zero normal gradient). Along the walls j = 0 and
    j = n2 each of the side's boundary faces b (n1-1 of them) is half of the control
    volumes i = b and b+1; where ``wall_lo[b]`` is true it adds the wall stress
    ``cw_lo[b] (u - val_lo[b]) / (h2/2)`` over its half (length h1/2), else nothing
    (free slip). Writes ``out`` (6, n1, n2): aP, aW, aE, aS, aN (Patankar's signs:
    ``aP u_P - sum a_nb u_nb = b``) and b, in N per (m/s).
    """
    n1, n2 = out.shape[1], out.shape[2]
    for i in range(n1):
        ln = h1 * (0.5 if i == 0 or i == n1 - 1 else 1.0)
        for j in range(n2):
            aw = cc[i - 1, j] * h2 * depth / h1 if i > 0 else 0.0
            ae = cc[i, j] * h2 * depth / h1 if i < n1 - 1 else 0.0
            as_ = cn[i, j] * ln * depth / h2 if j > 0 else 0.0
            an = cn[i, j + 1] * ln * depth / h2 if j < n2 - 1 else 0.0
            ap = ((aw + ae) + as_) + an
            b = 0.0
            if j == 0 or j == n2 - 1:
                for hb in (i - 1, i):
                    if hb < 0 or hb > n1 - 2:
                        continue
                    if j == 0 and wall_lo[hb]:
                        a = cw_lo[hb] * 0.5 * h1 * depth / (0.5 * h2)
                        ap += a
                        b += a * val_lo[hb]
                    if j == n2 - 1 and wall_hi[hb]:
                        a = cw_hi[hb] * 0.5 * h1 * depth / (0.5 * h2)
                        ap += a
                        b += a * val_hi[hb]
            out[0, i, j], out[1, i, j], out[2, i, j] = ap, aw, ae
            out[3, i, j], out[4, i, j], out[5, i, j] = as_, an, b


@nb.njit(**JIT)
def stress_transpose_f2f(u, v, cc, cn, h1, h2, depth, out):
    """Force of ``div(c (grad u)^T - (2/3) c (div u) I)`` on the control volumes of u, N.

    The part of the stress ``c (grad u + grad u^T - (2/3) div u I)`` that
    :func:`diffusion_f2f` leaves out, for u on the faces along axis 0 (n1, n2) and v on
    the faces along axis 1 (n1-1, n2+1), with the same control volumes: through the cell
    centres ``c_cell (du/dx1 - (2/3) div)``, through the nodes ``c_node dv/dx1`` from the
    faces v on either side of the node, on the sides j = 0, n2 too (zero along a wall,
    whose v is uniform; an open side's own v there); none through the ends i = 0, n1-1
    (zero gradient). Writes ``out`` (n1, n2).
    """
    n1, n2 = u.shape
    for i in range(n1):
        ln = h1 * (0.5 if i == 0 or i == n1 - 1 else 1.0)
        for j in range(n2):
            f = 0.0
            if i < n1 - 1:
                dudx = (u[i + 1, j] - u[i, j]) / h1
                div = dudx + (v[i, j + 1] - v[i, j]) / h2
                f += cc[i, j] * (dudx - 2.0 / 3.0 * div) * h2 * depth
            if i > 0:
                dudx = (u[i, j] - u[i - 1, j]) / h1
                div = dudx + (v[i - 1, j + 1] - v[i - 1, j]) / h2
                f -= cc[i - 1, j] * (dudx - 2.0 / 3.0 * div) * h2 * depth
            if 0 < i < n1 - 1:
                f += cn[i, j + 1] * (v[i, j + 1] - v[i - 1, j + 1]) / h1 * ln * depth
                f -= cn[i, j] * (v[i, j] - v[i - 1, j]) / h1 * ln * depth
            out[i, j] = f
