"""Numba kernels of the SIMPLE model (seed 3.3, eqs. 3.5-3.11; docs/architecture.md rule 2).

Arrays and scalars only; the wrappers are :mod:`.momentum` (eq. 3.6) and :mod:`.solver`
(mass imbalance, eq. 3.11, pressure correction and velocity correction, eqs. 3.7-3.10);
the grain <-> gas exchange has its own kernels (:mod:`.exchange.kernels`). Every loop is
serial in a fixed order (reproducible bits). x-face fields are (nx+1, ny), y-face
fields (nx, ny+1); the y-momentum kernel call passes transposed views, so the same
code serves both directions (the face index runs along the first axis).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fvdem.grid.operators.kernels import (COMPLETE, conductance_fill, mean_c2xf_at,
                                          mean_c2yf_at)
from fvdem.jit import JIT


# -- momentum (seed eq. 3.6, Patankar's upwind coefficients) ------------------------------
@nb.njit(**JIT)
def momentum(u, v, eps, eps0, u_old, P, k, s, phi, phic, solved, rho, dx, dy, depth, dt,
             grav, alpha, tang_lo, tang_hi, drop_lo, drop_hi, p_lo, p_hi, simplec,
             visc, va, vexp, pP, pW, pE, pS, pN, data, b, d):
    """Assemble one momentum system on the faces along the first axis (seed 3.3.3).

    Fully implicit upwind control volumes of the x-faces (the y-faces with transposed
    arrays): ``aP u = sum a_nb u_nb + aP0 u_old - (1 - phi) (P_E - P_C) dy D + s + bnd
    + rho (1 - phi) g V``, with the lumped drag ``k`` in aP, under-relaxed by ``alpha``
    with the current ``u`` (seed 3.3.3), known faces as identity rows. The mass fluxes
    through the control volume's sides are means of the continuity equation's face
    fluxes (:func:`_flux_axial`, :func:`_flux_node`). The convection along the axis is
    the momentum change of the control volume's upwind half and enters scaled by
    ``(1 - phi_f) / (1 - phi_c)`` of that half's cell ``phic`` (docs/simple.md: its
    pressure gradient acts on that half's gas). Writes the CSR ``data`` (positions pP..
    of :class:`fvdem.grid.operators.Stencil5`), ``b`` and ``d = (1 - phi) dy D / aP``
    (SIMPLE) or ``/ (aP - sum a_nb)`` (``simplec``), the velocity change per unit
    pressure difference (eq. 3.10). ``visc``: add the coefficients ``va`` (6, n1, n2) of
    :func:`fvdem.grid.operators.diffusion_f2f` (the viscous stress) implicitly; ``vexp``
    (n1, n2, or empty): explicit forces added to the right-hand side (the rest of the
    stress, :func:`fvdem.grid.operators.stress_transpose_f2f`; :func:`convection_correction`).
    ``p_lo``/``p_hi``: boundary pressures of each face
    along the two sides the faces end on (NaN: not a pressure face); ``drop_lo``/
    ``drop_hi``: per node along the two other sides, the tangential velocity has zero
    normal gradient there (pressure and outflow faces) instead of the carried-in value.
    """
    n1, n2 = u.shape
    nx = n1 - 1
    a = np.empty((6, n1, n2))  # aP, aW, aE, aS, aN, rhs
    ssum, cnt = 0.0, 0
    for i in range(n1):
        vol = dx * dy * depth * (0.5 if i == 0 or i == nx else 1.0)
        dxcv = dx * (0.5 if i == 0 or i == nx else 1.0)
        for j in range(n2):
            aw = 0.0
            ae = 0.0
            if i < nx:
                fc = rho * _flux_axial(u, eps, i, j) * dy * depth
                ae = max(-fc, 0.0) * (1.0 - phi[i, j]) / (1.0 - phic[i, j])
            if i > 0:
                fc = rho * _flux_axial(u, eps, i - 1, j) * dy * depth
                aw = max(fc, 0.0) * (1.0 - phi[i, j]) / (1.0 - phic[i - 1, j])
            fs = rho * _flux_node(v, eps, i, j) * dxcv * depth
            fn = rho * _flux_node(v, eps, i, j + 1) * dxcv * depth
            an = max(-fn, 0.0)
            as_ = max(fs, 0.0)
            e0 = eps0[min(max(i - 1, 0), nx - 1), j] if i == nx else (
                eps0[i, j] if i == 0 else 0.5 * (eps0[i, j] + eps0[i - 1, j]))
            ap0 = rho * e0 * vol / dt
            bnd = 0.0
            ap = ap0 + aw + ae
            if j == n2 - 1:  # no north neighbour: the inflow carries the side's tangential u
                if not drop_hi[i]:
                    bnd += an * tang_hi[i]
                    ap += an
                an = 0.0
            else:
                ap += an
            if j == 0:
                if not drop_lo[i]:
                    bnd += as_ * tang_lo[i]
                    ap += as_
                as_ = 0.0
            else:
                ap += as_
            ap += k[i, j]
            if i == 0:
                pf = -(P[0, j] - p_lo[j]) * dy * depth if not math.isnan(p_lo[j]) else 0.0
            elif i == nx:
                pf = -(p_hi[j] - P[nx - 1, j]) * dy * depth if not math.isnan(p_hi[j]) else 0.0
            else:
                pf = -(P[i, j] - P[i - 1, j]) * dy * depth
            rhs = (ap0 * u_old[i, j] + (1.0 - phi[i, j]) * pf + s[i, j] + bnd
                   + rho * (1.0 - phi[i, j]) * grav * vol)
            if visc:
                ap += va[0, i, j]
                aw += va[1, i, j]
                ae += va[2, i, j]
                as_ += va[3, i, j]
                an += va[4, i, j]
                rhs += va[5, i, j]
            if vexp.shape[0] > 0:
                rhs += vexp[i, j]
            apr = ap / alpha
            rhs += (apr - ap) * u[i, j]
            a[0, i, j], a[1, i, j], a[2, i, j], a[3, i, j], a[4, i, j] = apr, aw, ae, as_, an
            a[5, i, j] = rhs
            if solved[i, j]:
                ssum += apr
                cnt += 1
    scale = ssum / cnt if cnt > 0 else 1.0  # keeps the residual norms of known rows in N
    data[:] = 0.0
    for i in range(n1):
        for j in range(n2):
            r = i * n2 + j
            if solved[i, j]:
                apr = a[0, i, j]
                data[pP[r]] += apr
                nb_sum = 0.0
                for q, pos in ((1, pW[r]), (2, pE[r]), (3, pS[r]), (4, pN[r])):
                    if pos >= 0:
                        data[pos] -= a[q, i, j]
                        nb_sum += a[q, i, j]
                b[r] = a[5, i, j]
                d[i, j] = (1.0 - phi[i, j]) * dy * depth / (apr - nb_sum if simplec else apr)
            else:
                data[pP[r]] += scale
                b[r] = scale * u[i, j]
                d[i, j] = 0.0


@nb.njit(**JIT)
def convection_correction(u, v, eps, phi, phic, solved, rho, dx, dy, depth, out):
    """Deferred correction of the upwind convection to van Leer's limited scheme, N.

    For every solved control volume of :func:`momentum` (same fluxes F, the axial ones
    scaled the same way) ``out += -sum_faces F_out (u_face^VL - u_face^UD)``, with the
    face value ``u_U + psi(r) (u_D - u_U) / 2``, ``psi = (r + |r|) / (1 + |r|)``,
    ``r = (u_U - u_UU) / (u_D - u_U)`` (second order where smooth, bounded); faces without
    a far-upwind neighbour or on the sides stay upwind.
    """
    n1, n2 = u.shape
    nx = n1 - 1
    for i in range(n1):
        if i == 0 or i == nx:
            continue
        dxcv = dx
        for j in range(n2):
            if not solved[i, j]:
                continue
            f = 0.0
            for side in range(4):  # east, west, north, south
                if side < 2:
                    c = i if side == 0 else i - 1
                    flux = rho * _flux_axial(u, eps, c, j) * dy * depth
                    flux *= (1.0 - phi[i, j]) / (1.0 - phic[c, j])
                    lo, hi = u[c, j], u[c + 1, j]
                    uu_lo = u[c - 1, j] if c >= 1 else np.nan
                    uu_hi = u[c + 2, j] if c + 2 <= nx else np.nan
                else:
                    jn = j + 1 if side == 2 else j
                    if jn == 0 or jn == n2:
                        continue
                    flux = rho * _flux_node(v, eps, i, jn) * dxcv * depth
                    lo, hi = u[i, jn - 1], u[i, jn]
                    uu_lo = u[i, jn - 2] if jn >= 2 else np.nan
                    uu_hi = u[i, jn + 1] if jn + 1 < n2 else np.nan
                up, dn, far = (lo, hi, uu_lo) if flux > 0.0 else (hi, lo, uu_hi)
                if math.isnan(far) or dn == up:
                    continue
                r = (up - far) / (dn - up)
                corr = 0.5 * (r + abs(r)) / (1.0 + abs(r)) * (dn - up)
                out_flux = flux if (side == 0 or side == 2) else -flux  # positive out of the volume
                f -= out_flux * corr
            out[i, j] += f


@nb.njit(**JIT)
def axial_inertia(u, eps, rho, dy, depth, out):
    """Upwind momentum change along the axis of each face's two halves, N (unscaled).

    ``out[i, j, 0] = aW (u_f - u_W)`` (the half towards lower i), ``out[i, j, 1] = aE
    (u_f - u_E)``, with the coefficients of :func:`momentum` before their scaling.
    """
    n1, n2 = u.shape
    nx = n1 - 1
    for i in range(n1):
        for j in range(n2):
            w = 0.0
            e = 0.0
            if i > 0:
                fc = rho * _flux_axial(u, eps, i - 1, j) * dy * depth
                w = max(fc, 0.0) * (u[i, j] - u[i - 1, j])
            if i < nx:
                fc = rho * _flux_axial(u, eps, i, j) * dy * depth
                e = max(-fc, 0.0) * (u[i, j] - u[i + 1, j])
            out[i, j, 0] = w
            out[i, j, 1] = e


@nb.njit(**JIT)
def _flux_axial(u, eps, i, j):
    """Superficial velocity at the centre of cell (i, j) along the first axis: the mean of
    its two faces' ``eps_f u_f``, the fluxes of the continuity equation (so that the
    momentum control volumes conserve mass as the cells do)."""
    return 0.5 * (mean_c2xf_at(eps, i, j) * u[i, j] + mean_c2xf_at(eps, i + 1, j) * u[i + 1, j])


@nb.njit(**JIT)
def _flux_node(v, eps, i, j):
    """Superficial velocity across the second axis at node (i, j): the mean of the
    (one or two) faces ``eps_f v_f`` (i-1, j), (i, j) of the continuity equation."""
    nx = v.shape[0]
    if i == 0:
        return mean_c2yf_at(eps, 0, j) * v[0, j]
    if i == nx:
        return mean_c2yf_at(eps, nx - 1, j) * v[nx - 1, j]
    return 0.5 * (mean_c2yf_at(eps, i - 1, j) * v[i - 1, j] + mean_c2yf_at(eps, i, j) * v[i, j])


# -- continuity and pressure correction (seed eqs. 3.7-3.11) --------------------------
@nb.njit(**JIT)
def mass_imbalance(u, v, eps, eps0, dx, dy, depth, dt, m):
    """Net volume outflow of gas of every cell, m^3/s, into ``m``; returns the flux scale.

    ``m = (eps - eps0) V / dt + sum_faces eps_f u_f A_f`` (eq. 3.11's b with sign -1);
    the scale is the largest face volume flux or volume change rate (residual norm).
    """
    nx, ny = eps.shape
    vol = dx * dy * depth
    big = 0.0
    for i in range(nx):
        for j in range(ny):
            qw = mean_c2xf_at(eps, i, j) * u[i, j] * dy * depth
            qe = mean_c2xf_at(eps, i + 1, j) * u[i + 1, j] * dy * depth
            qs = mean_c2yf_at(eps, i, j) * v[i, j] * dx * depth
            qn = mean_c2yf_at(eps, i, j + 1) * v[i, j + 1] * dx * depth
            dv = (eps[i, j] - eps0[i, j]) * vol / dt
            m[i, j] = dv + qe - qw + qn - qs
            big = max(big, abs(qw), abs(qe), abs(qs), abs(qn), abs(dv))
    return big


@nb.njit(**JIT)
def pressure_matrix(eps, dxc, dyc, dx, dy, depth, closed, pP, pW, pE, pS, pN, data):
    """Pressure-correction matrix (eq. 3.11, SPD) into the CSR ``data`` of a Stencil5.

    Face conductances ``eps_f A_f d_f`` (``d_f`` of the momentum solve: 0 on a closed
    face), assembled by the gas models' one five-point kernel
    (:func:`fvdem.grid.operators.kernels.conductance_fill`, ``sign = +1``): a boundary
    face with ``d > 0`` (a pressure side) keeps its term on the diagonal (P' = 0
    outside). ``closed``: the reference P'(0, 0) = 0, cell 0 decoupled (symmetric).
    """
    nx, ny = eps.shape
    gx = np.empty((nx + 1, ny))
    gy = np.empty((nx, ny + 1))
    for i in range(nx + 1):
        for j in range(ny):
            gx[i, j] = mean_c2xf_at(eps, i, j) * dy * depth * dxc[i, j]
    for i in range(nx):
        for j in range(ny + 1):
            gy[i, j] = mean_c2yf_at(eps, i, j) * dx * depth * dyc[i, j]
    complete = np.full(4, COMPLETE, dtype=np.int64)
    kx, ky = np.full(ny, COMPLETE, dtype=np.int64), np.full(nx, COMPLETE, dtype=np.int64)
    zx, zy = np.zeros(ny), np.zeros(nx)
    b = np.empty((nx, ny))
    conductance_fill(gx, gy, 1.0, 1.0, complete, kx, kx, ky, ky, zx, zx, zy, zy,
                     np.zeros((nx, ny)), closed, 1.0, pP, pW, pE, pS, pN, data, b)


@nb.njit(**JIT)
def correct(us, vs, dxc, dyc, pp, u, v):
    """Velocity correction (eq. 3.10): ``u = u* - d (P'_E - P'_C)`` on every face (P' = 0
    outside the mesh)."""
    nx, ny = pp.shape
    for i in range(nx + 1):
        for j in range(ny):
            hi = pp[i, j] if i < nx else 0.0
            lo = pp[i - 1, j] if i > 0 else 0.0
            u[i, j] = us[i, j] - dxc[i, j] * (hi - lo)
    for i in range(nx):
        for j in range(ny + 1):
            hi = pp[i, j] if j < ny else 0.0
            lo = pp[i, j - 1] if j > 0 else 0.0
            v[i, j] = vs[i, j] - dyc[i, j] * (hi - lo)
