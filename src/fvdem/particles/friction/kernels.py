"""Numba kernels of frictional contacts and rotation (docs/dem.md section 12).

Beyond the seed (which has neither, section 2.1): a Cundall-Strack tangential spring
with a Coulomb limit, an optional rolling-resistance spring, and rotation of every
grain, a sphere of moment of inertia I = (2/5) m r^2 turning about the axis normal
to the plane. For grains i, j with n = (x_i - x_j) / |x_i - x_j| and t = z x n =
(-n_y, n_x), the tangential velocity of i's surface relative to j's at the contact is

    v_t = (v_i - v_j) . t - (r_i w_i + r_j w_j)

(full radii as lever arms, as Cundall & Strack 1979 and LAMMPS: no granular
ratcheting, McNamara et al. 2008). In 2-D the tangent plane of a contact is the line
along t, so the spring history is one signed length xi per contact, measured along
the current t: it turns with the contact normal by construction (no projection
needed). Per contact and step:

    xi  <- xi + w_s v_t(t - dt/2) dt        (mid-step velocities, as the drift)
    F_t  = -k_t xi - eta_t v_t(t + dt)       (predicted end-of-step velocities)
    if |F_t| > mu max(F_n, 0):  F_t = mu max(F_n, 0) sign(F_t),  xi = -(F_t + eta_t v_t) / k_t

so that while a contact slides the spring plus dashpot equal the Coulomb force exactly
(Luding 2008; LAMMPS gran/hooke/history does the same). The normal force is the linear
spring-dashpot with normal damping, F_n = k delta - eta_ij (v_i - v_j) . n; no
friction acts while it is attractive (the end of a damped contact). Rolling resistance
(EPSD2: Iwashita & Oda 1998; Ai et al. 2011): theta <- theta + w_s (w_i - w_j) dt,
M_r = -k_r theta with k_r = k_t R*^2, R* = r_i r_j / (r_i + r_j), limited to
mu_r R* max(F_n, 0) in the same way. Force on i: w (F_n n + F_t t); torque on i:
w (M_r - r_i F_t). Walls use r_j w_j = 0, R* = r_i. The force weight w is the
contact-edge weight of the frictionless kernels; the spring weight w_s
(:func:`spring_weight`) continues the springs from the contact's onset in the same way.

Each pair is evaluated once (:func:`pair_forces`, the half list of
:mod:`fvdem.particles.pairs`) into a per-pair buffer, its history stored once; each grain
then sums its pairs' contributions in the order of its neighbours' grain indices
(:func:`grain_sums`). Both loops write only their own rows, so they are race-free, and
the sums' order does not depend on the thread count, the spatial sort or the list
rebuild schedule: the bits do not either. They are the bits of the earlier full-list
kernel, which evaluated every pair from both sides with exactly negated differences.

These kernels call ``edge_weight``, ``min_image`` and ``_boundary`` of
:mod:`fvdem.particles.kernels`; numba's on-disk cache does not notice changes in
functions of another file, so after editing those, delete
``src/fvdem/particles/friction/__pycache__``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from fvdem.jit import JIT
from fvdem.particles.kernels import _boundary, edge_weight, min_image, wall_contact
from fvdem.particles.submodels.kernels import CE, CK, CMUR, HOOKE, MODEL, WCZ, WETA, contact


@nb.njit(inline="always", **JIT)
def spring_weight(delta, rate, dt):
    """Part of the step ``dt`` by which a contact's springs grow at this evaluation.

    The forces are weighted by :func:`fvdem.particles.kernels.edge_weight`, which
    continues the overlap linearly, delta(s) = delta + rate (s - t), around the edges
    of a contact. The springs follow the same continuation: at the first evaluation
    that sees a contact (approaching, delta <= rate dt / 2; the previous one had w = 0)
    the spring is the continued xi = v_t (t - t_onset) = v_t delta / rate, i.e. the
    increment's weight is delta / (rate dt) (negative when the onset still lies ahead);
    afterwards, and while a contact ends, the weight is 1. Then F_t / F_n is the same
    as in the continuous contact from its first evaluation on.
    """
    if dt <= 0.0 or rate <= 0.0:
        return 1.0
    a = rate * dt
    if delta <= 0.5 * a:
        return delta / a
    return 1.0


#: columns of the packed per-slot rows ``sp`` (grains in the list's spatial order)
X, Y, VX, VY, W, R, HX, HY, HW = range(9)
SP_COLS = 9
#: pair parameters ``cp`` and per-side wall rows ``wp`` (4, NWALL): the contact model's
#: rows, index names in :mod:`fvdem.particles.submodels.kernels`
#: run parameters ``geo``: periodic x, y (0/1), periods lx, ly (m), dt of the edge weight,
#: dt of the spring growth, reach (m), gravity gx, gy (m/s^2), closing kick h (s)
GPX, GPY, GLX, GLY, GDTE, GDTS, GREACH, GGX, GGY, GH = range(10)


@nb.njit(parallel=True, **JIT)
def pair_forces(sp, pa, pb, etp, hist, cp, geo, pf, pov, want_stats):
    """Each listed pair's force, evaluated once (Newton's third law), into the buffer ``pf``.

    Parameters
    ----------
    sp : (N, 9) packed slot rows [x, y (m), v_x, v_y (m/s), w (rad/s), r (m), and the
        mid-step v_x, v_y, w]: positions, the velocities for the dashpots (predicted to the
        end of the step) and those for the spring increments
    pa, pb : (P,) the pair's first and second slot; etp : (P,) normal dashpots eta_ij, kg/s
    hist : (P, 2) in/out, per pair [xi (m), theta (rad)] in the (pa, pb) orientation
    cp, geo : pair and run parameters (the index names above)
    pf : (P, 4) out [F_x, F_y on the first (N; the second gets -F), torque on the first,
        torque on the second (N m)]; pov : (P,) out when ``want_stats``: overlap /
        smaller radius (0 when not touching)

    The arithmetic is that of a grain evaluating its neighbour: evaluated from the other
    side every difference is exactly negated, so the contribution to the second grain is
    exactly the one it would compute itself (xi is even, theta odd under the swap).
    """
    need_rstar = cp[MODEL] != HOOKE or cp[CMUR] > 0.0
    per_x, per_y, lx, ly = geo[GPX] != 0.0, geo[GPY] != 0.0, geo[GLX], geo[GLY]
    dt_edge, dt_spring, reach = geo[GDTE], geo[GDTS], geo[GREACH]
    grow = dt_spring > 0.0
    for p in nb.prange(pa.shape[0]):
        i = pa[p]
        t = pb[p]
        ri = sp[i, R]
        rt = sp[t, R]
        dx = min_image(sp[i, X] - sp[t, X], per_x, lx)
        dy = min_image(sp[i, Y] - sp[t, Y], per_y, ly)
        rsum = ri + rt
        d2 = dx * dx + dy * dy
        dvx = sp[i, VX] - sp[t, VX]
        dvy = sp[i, VY] - sp[t, VY]
        apart = d2 >= rsum * rsum
        if apart and dt_edge > 0.0:
            lim = rsum + min(0.5 * dt_edge * np.sqrt(dvx * dvx + dvy * dvy), reach)
            apart = d2 >= lim * lim
        w = 0.0
        delta = vn = nx = ny = 0.0
        if not (apart or d2 == 0.0):
            d = np.sqrt(d2)
            inv = 1.0 / d
            nx = dx * inv
            ny = dy * inv
            delta = rsum - d
            vn = dvx * nx + dvy * ny
            w = edge_weight(delta, vn, dt_edge)
        if w == 0.0:
            if hist[p, 0] != 0.0 or hist[p, 1] != 0.0:  # written only when it changes
                hist[p, 0] = 0.0
                hist[p, 1] = 0.0
            for c in range(4):
                pf[p, c] = 0.0
            if want_stats:
                pov[p] = 0.0
            continue
        tx = -ny
        ty = nx
        vt = dvx * tx + dvy * ty - (ri * sp[i, W] + rt * sp[t, W])
        ws = spring_weight(delta, -vn, dt_edge) * dt_spring
        hvt = 0.0
        hdw = 0.0
        if grow:
            hvx = sp[i, HX] - sp[t, HX]
            hvy = sp[i, HY] - sp[t, HY]
            hvt = hvx * tx + hvy * ty - (ri * sp[i, HW] + rt * sp[t, HW])
            hdw = sp[i, HW] - sp[t, HW]
        rstar = ri * rt / rsum if need_rstar else 0.0
        fn, ft, mr, xs, th = contact(cp, delta, -vn, vt, hvt, hdw, ws, grow, etp[p], rstar,
                                     hist[p, 0], hist[p, 1])
        hist[p, 0] = xs
        hist[p, 1] = th
        mrt = -mr if cp[CMUR] > 0.0 else 0.0
        pf[p, 0] = w * (fn * nx + ft * tx)
        pf[p, 1] = w * (fn * ny + ft * ty)
        pf[p, 2] = w * (mr - ri * ft)
        pf[p, 3] = w * (mrt - rt * ft)
        if want_stats:
            pov[p] = delta / min(ri, rt) if delta > 0.0 else 0.0


@nb.njit(parallel=True, **JIT)
def grain_sums(sp, order, gstart, gent, pf, pov, mass, fixed, inertia, wp, kinds, bounds, geo,
               whist, force, torque, stats, want_stats, vel, omega, ext):
    """Each grain's pair forces in its fixed order, its spring walls, then (h > 0) the kick.

    Parameters
    ----------
    sp, order : packed slot rows (see :func:`pair_forces`) and the grain of each slot
    gstart, gent : CSR of each slot's pair entries 2 p + side, sorted by neighbour grain
    pf, pov : the pair buffer of :func:`pair_forces`
    mass, fixed, inertia : (N,) grain data; wp : (4, NWALL) per-side wall rows;
    kinds, bounds : side codes and the domain (xmin, xmax, ymin, ymax), m; geo : run
        parameters (edge and spring steps, reach, gravity, kick h)
    whist : (N, 4, 2) in/out, spring-wall history per grain and side
    force, torque : (N, 2) N, (N,) N m out; stats : (N, 3) out [grain contacts, largest
        overlap / radius, wall contacts]
    vel, omega, ext : v += h ((force + ext) / m + g), w += h tau / I for free grains

    The sums read only the pair buffer and the slot rows, so the loop is race-free;
    the order of each sum is that of the grain's sorted entries, the same for any thread
    count, spatial order or rebuild schedule.
    """
    dt_edge, dt_spring, reach = geo[GDTE], geo[GDTS], geo[GREACH]
    gx, gy, h = geo[GGX], geo[GGY], geo[GH]
    grow = dt_spring > 0.0
    for s in nb.prange(sp.shape[0]):
        i = order[s]
        fx = 0.0
        fy = 0.0
        tq = 0.0
        nct = 0
        ovmax = 0.0
        for u in range(gstart[s], gstart[s + 1]):
            e = gent[u]
            p = e >> 1
            if e & 1:
                fx -= pf[p, 0]
                fy -= pf[p, 1]
                tq += pf[p, 3]
            else:
                fx += pf[p, 0]
                fy += pf[p, 1]
                tq += pf[p, 2]
            if want_stats and pov[p] > 0.0:
                nct += 1
                ovmax = max(ovmax, pov[p])
        nwall = 0
        if not fixed[i]:
            xi = sp[s, X]
            yi = sp[s, Y]
            vxi = sp[s, VX]
            vyi = sp[s, VY]
            wi = sp[s, W]
            ri = sp[s, R]
            for side in range(4):
                is_wall, delta, nx, ny = wall_contact(kinds, bounds, side, xi, yi, ri)
                if not is_wall:
                    continue
                vr = -(vxi * nx + vyi * ny)  # overlap rate
                w = 0.0 if delta < -reach else edge_weight(delta, vr, dt_edge)
                if w == 0.0:
                    if whist[i, side, 0] != 0.0 or whist[i, side, 1] != 0.0:
                        whist[i, side, 0] = 0.0  # a write only when it changes: most grains
                        whist[i, side, 1] = 0.0  # are far from every wall
                    continue
                c = wp[side]
                kk = c[CK] if c[MODEL] == HOOKE else (4.0 / 3.0) * c[CE] * np.sqrt(ri)
                etw = c[WETA] + c[WCZ] * np.sqrt(kk * mass[i])
                tx = -ny
                ty = nx
                vt = vxi * tx + vyi * ty - ri * wi
                ws = spring_weight(delta, vr, dt_edge) * dt_spring
                hvt = sp[s, HX] * tx + sp[s, HY] * ty - ri * sp[s, HW] if grow else 0.0
                fn, ft, mr, xs, th = contact(c, delta, vr, vt, hvt, sp[s, HW], ws, grow, etw,
                                             ri, whist[i, side, 0], whist[i, side, 1])
                whist[i, side, 0] = xs
                whist[i, side, 1] = th
                fx += w * (fn * nx + ft * tx)
                fy += w * (fn * ny + ft * ty)
                tq += w * (mr - ri * ft)
                if want_stats and delta > 0.0:
                    nwall += 1
                    if delta / ri > ovmax:
                        ovmax = delta / ri
        force[i, 0] = fx
        force[i, 1] = fy
        torque[i] = tq
        if want_stats:
            stats[i, 0] = nct
            stats[i, 1] = ovmax
            stats[i, 2] = nwall
        if h > 0.0 and not fixed[i]:
            vel[i, 0] += h * ((fx + ext[i, 0]) / mass[i] + gx)
            vel[i, 1] += h * ((fy + ext[i, 1]) / mass[i] + gy)
            omega[i] += h * tq / inertia[i]


@nb.njit(parallel=True, **JIT)
def pack(pos, vel, omega, radius, fixed, rank, sp):
    """Slot rows for a force evaluation at fixed time with velocities ``vel``, ``omega``
    (fixed grains at rest); the mid-step columns are zero (no spring growth)."""
    for i in nb.prange(pos.shape[0]):
        s = rank[i]
        sp[s, X] = pos[i, 0]
        sp[s, Y] = pos[i, 1]
        sp[s, R] = radius[i]
        still = fixed[i]
        sp[s, VX] = 0.0 if still else vel[i, 0]
        sp[s, VY] = 0.0 if still else vel[i, 1]
        sp[s, W] = 0.0 if still else omega[i]
        sp[s, HX] = 0.0
        sp[s, HY] = 0.0
        sp[s, HW] = 0.0


@nb.njit(inline="always", **JIT)
def _friction_impulse(i, d, vn, vel, omega, radius, mass, inertia, mu):
    """Coulomb impulse of a reflection (seed 3.1.5) of velocity component ``d``.

    ``vn`` is that component before the reflection v_n -> -0.99 v_n, an impulse
    J_n = 1.99 m |v_n| of the wall, whose inward normal points against ``vn``. The
    tangential impulse opposes the slip v_c = v . t - r w of the contact point,
    J_t = -sign(v_c) min(mu J_n, (2/7) m |v_c|): (2/7) m |v_c| is the impulse that makes
    the contact point stick (rigid sphere).
    """
    jn = 1.99 * mass[i] * abs(vn)
    sgn = -1.0 if vn > 0.0 else 1.0  # inward normal along axis d
    e = 1 - d  # tangential axis; t = z x n = (-n_y, n_x)
    ts = -sgn if d == 1 else sgn
    r = radius[i]
    vc = ts * vel[i, e] - r * omega[i]
    jt = min(mu * jn, (2.0 / 7.0) * mass[i] * abs(vc))
    if vc > 0.0:
        jt = -jt
    vel[i, e] += ts * jt / mass[i]
    omega[i] -= r * jt / inertia[i]


@nb.njit(parallel=True, **JIT)
def verlet_first(pos, vel, omega, force, torque, ext, mass, inertia, radius, fixed, gx, gy, dt,
                 sp, rank, bounds, kinds, flags, pos0, per_x, per_y, lx, ly, mu):
    """First part of a velocity-Verlet step with rotation, one pass over the grains.

    v += a dt/2, w += (tau / I) dt/2; x += v dt; boundaries; then grain i's slot row
    ``sp[rank[i]]`` (see :func:`pair_forces`): position, radius, the predicted end-of-step
    velocities for the dashpots and the mid-step velocities for the springs. Returns
    (largest squared displacement since the list build, number of grains flagged for
    reinsertion).
    """
    h = 0.5 * dt
    m = 0.0
    nflag = 0
    for i in nb.prange(pos.shape[0]):
        flags[i] = 0
        s = rank[i]
        sp[s, R] = radius[i]
        if fixed[i]:
            sp[s, X] = pos[i, 0]
            sp[s, Y] = pos[i, 1]
            for c in (VX, VY, W, HX, HY, HW):
                sp[s, c] = 0.0
            continue
        ax = (force[i, 0] + ext[i, 0]) / mass[i] + gx
        ay = (force[i, 1] + ext[i, 1]) / mass[i] + gy
        al = torque[i] / inertia[i]
        vel[i, 0] += h * ax
        vel[i, 1] += h * ay
        omega[i] += h * al
        pos[i, 0] += dt * vel[i, 0]
        pos[i, 1] += dt * vel[i, 1]
        vx0 = vel[i, 0]
        vy0 = vel[i, 1]
        f = _boundary(i, pos, vel, radius, bounds, kinds)
        if mu > 0.0:  # a reflecting side reversed a component: add its Coulomb impulse
            rx = vel[i, 0] != vx0
            ry = vel[i, 1] != vy0
            if rx:
                _friction_impulse(i, 0, vx0, vel, omega, radius, mass, inertia, mu)
            if ry:
                _friction_impulse(i, 1, vy0, vel, omega, radius, mass, inertia, mu)
        flags[i] = f
        nflag += min(f, 1)
        sp[s, X] = pos[i, 0]
        sp[s, Y] = pos[i, 1]
        sp[s, HX] = vel[i, 0]
        sp[s, HY] = vel[i, 1]
        sp[s, HW] = omega[i]
        sp[s, VX] = vel[i, 0] + h * ax
        sp[s, VY] = vel[i, 1] + h * ay
        sp[s, W] = omega[i] + h * al
        dxp = min_image(pos[i, 0] - pos0[i, 0], per_x, lx)
        dyp = min_image(pos[i, 1] - pos0[i, 1], per_y, ly)
        m = max(m, dxp * dxp + dyp * dyp)
    return m, nflag
