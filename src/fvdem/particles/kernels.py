"""Numba kernels of the DEM engine (seed chapter 3.1; docs/architecture.md rule 2).

Everything here takes arrays and scalars only. The contact model is the linear
spring-dashpot of seed eqs. 2.1-2.2 between discs i and j in contact
(overlap delta = r_i + r_j - |r_ij| > 0, n = r_ij / |r_ij|, r_ij = x_i - x_j):

    F_ij = k delta n - eta_ij (v_i - v_j)              damping_mode 0, "relative" (eq. 2.2)
    F_ij = k delta n - eta_ij ((v_i - v_j) . n) n      damping_mode 1, "normal"

with eta_ij = eta + c_zeta sqrt(k m*_ij), m* = m_i m_j / (m_i + m_j) (m* = m_i against a
fixed grain, which has infinite mass; pairs of fixed grains exert nothing); a case gives
either eta directly (c_zeta = 0) or a restitution coefficient (eta = 0,
c_zeta = 2 zeta(e)).

Contacts are found with a cell list (seed 3.1.1, Figs 3.1-3.2) whose cells are
one largest diameter plus a skin wide, built by a counting sort; from it a
Verlet neighbour list of all pairs within r_i + r_j + skin is built, and rebuilt
only when some grain has moved a quarter of the skin since. The list holds each
pair once (the half list of :mod:`fvdem.particles.pairs`): :func:`hooke_pairs`
evaluates each pair's force once into a per-pair buffer (Newton's third law), and
:func:`hooke_sums` lets every grain add its pairs' entries in the order of its
neighbours' grain indices, then its spring walls. Each loop writes only its own rows,
so it is race-free under ``prange``; the order of every sum depends on grain indices
only, so the bits are the same for any number of threads and any rebuild schedule.
The second grain of a pair gets exactly -F_ij: the same bits as a grain evaluating
the pair from its own side (every difference changes sign exactly), so the sums are
those of a full list summed in neighbour order (the kernel before the half list).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from fvdem.jit import JIT


# particle boundary codes per side (left, right, bottom, top); PATCHED: the side's
# patches are listed in ``bounds`` after (xmin, xmax, ymin, ymax) (:func:`side_code`)
WALL, REFLECT, PERIODIC, REINSERT, OPEN, OUTLET, PATCHED = 0, 1, 2, 3, 4, 5, 6


@nb.njit(inline="always", **JIT)
def side_code(kinds, bounds, side, x, y):
    """Boundary code of ``side`` where a grain centred at (x, y) meets it.

    A whole side's code is ``kinds[side]``; a side of patches (``PATCHED``) reads its
    table in ``bounds``: ``bounds[4 + side]`` is the table's offset ``o``, ``bounds[o]``
    the number of patches n, then (end along the side, code) of each patch in order; a
    centre at or beyond a patch's end belongs to the next patch
    (:meth:`fvdem.particles.engine.DEMEngine` writes it from the case's patches).
    """
    k = kinds[side]
    if k != PATCHED:
        return k
    s = y if side < 2 else x
    o = int(bounds[4 + side])
    n = int(bounds[o])
    for q in range(n - 1):
        if s < bounds[o + 1 + 2 * q]:
            return int(bounds[o + 2 + 2 * q])
    return int(bounds[o + 2 * n])


@nb.njit(inline="always", **JIT)
def cell_id(ix, iy, ncx, ncy, rowmajor):
    """Number of cell (ix, iy): row-major (x fastest) or column-major (y fastest)."""
    return iy * ncx + ix if rowmajor else ix * ncy + iy


@nb.njit(inline="always", **JIT)
def cell_xy(c, ncx, ncy, rowmajor):
    """(ix, iy) of cell number ``c`` (see :func:`cell_id`)."""
    if rowmajor:
        iy = c // ncx
        return c - iy * ncx, iy
    ix = c // ncy
    return ix, c - ix * ncy


def row_major(pos, x0, y0, wx, wy):
    """Whether the grains are numbered more nearly row by row than column by column.

    The engine numbers its cells so that consecutive grains land close in cell order
    (the smaller mean jump between the cells of grains i and i + 1): the per-grain
    passes of the half list then read grain-indexed arrays in runs. A choice of
    memory layout only: every sum's order is fixed by grain indices, not by it.
    """
    if pos.shape[0] < 2:
        return True
    cx = np.floor((pos[:, 0] - x0) / wx)
    cy = np.floor((pos[:, 1] - y0) / wy)
    jx, jy = np.abs(np.diff(cx)), np.abs(np.diff(cy))
    nx, ny = cx.max() - cx.min() + 1.0, cy.max() - cy.min() + 1.0
    return float(np.mean(jx + nx * jy)) <= float(np.mean(jy + ny * jx))


@nb.njit(**JIT)
def build_cells(pos, x0, y0, inv_x, inv_y, ncx, ncy, rowmajor, cell_of, cell_start, order):
    """Counting sort of grains into cells (numbered by :func:`cell_id`).

    Parameters
    ----------
    pos : (N, 2) positions, m
    x0, y0 : lower-left corner of the cell grid, m
    inv_x, inv_y : 1 / cell width and 1 / cell height, 1/m
    ncx, ncy : number of cells; rowmajor : the cell numbering (:func:`row_major`)
    cell_of : (N,) int64 out, cell of each grain (clipped into the grid)
    cell_start : (ncx*ncy + 1,) int64 out, CSR offsets into ``order``
    order : (N,) int64 out, grains sorted by cell (stable)
    """
    n = pos.shape[0]
    nc = cell_start.shape[0] - 1
    for c in range(nc + 1):
        cell_start[c] = 0
    for i in range(n):
        cx = int(np.floor((pos[i, 0] - x0) * inv_x))
        cy = int(np.floor((pos[i, 1] - y0) * inv_y))
        cx = min(max(cx, 0), ncx - 1)
        cy = min(max(cy, 0), ncy - 1)
        c = cell_id(cx, cy, ncx, ncy, rowmajor)
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(nc):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:nc].copy()
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1


@nb.njit(parallel=True, **JIT)
def gather(order, cell_of, pos, radius, mass, fixed, ps, rs, ims, sc):
    """Copy grain data into cell order so the list build reads contiguous memory.

    ``ims`` receives inverse masses, zero for fixed grains (infinite mass).
    """
    for s in nb.prange(order.shape[0]):
        i = order[s]
        sc[s] = cell_of[i]
        ps[s, 0] = pos[i, 0]
        ps[s, 1] = pos[i, 1]
        rs[s] = radius[i]
        ims[s] = 0.0 if fixed[i] else 1.0 / mass[i]


@nb.njit(inline="always", **JIT)
def edge_weight(delta, vn, dt):
    """Fraction of the step around this instant during which the contact is active.

    A fixed-step scheme samples the contact force at t_n and lets it stand for the
    impulse over [t_n - dt/2, t_n + dt/2]. At the onset and at the end of a contact
    the linear spring-dashpot force jumps (the dashpot force is not zero at
    delta = 0), which would make that impulse, and so the restitution, first
    order in dt. Locating the edge from the overlap and its rate,
    t_edge - t_n = delta / |d delta/dt|, the active fraction of the interval is
    w = clip(1/2 + delta / (|v_n| dt), 0, 1); the (linearly continued) contact force
    is weighted by w. Deep or resting contacts have w = 1 exactly, so static
    overlaps and the contact law itself are unchanged; the correction only
    acts within half a step of an edge and vanishes as dt -> 0.
    """
    if dt <= 0.0:
        return 1.0 if delta > 0.0 else 0.0
    a = abs(vn) * dt
    if delta >= 0.5 * a:
        return 1.0 if delta > 0.0 or a > 0.0 else 0.0
    if delta <= -0.5 * a:
        return 0.0
    return 0.5 + delta / a


@nb.njit(inline="always", **JIT)
def min_image(dx, per, length):
    """Nearest periodic image of a coordinate difference."""
    if per:
        if dx > 0.5 * length:
            return dx - length
        if dx < -0.5 * length:
            return dx + length
    return dx


@nb.njit(parallel=True, **JIT)
def hooke_pairs(rows, ga, gb, etp, k, mode, per_x, per_y, lx, ly, dt_edge, reach, pf, pov,
                want_stats):
    """Frictionless pair forces of the half list, each pair once (Newton's third law).

    ``ga``, ``gb`` are the grains of each listed pair (the half list of
    :mod:`fvdem.particles.pairs`), ``etp`` its dashpot coefficient eta_ij (kg/s); ``rows``
    the grains' packed [x, y, vx, vy, r] (:func:`verlet_first`, :func:`pack_rows`).
    ``pf[p]`` (P, 2) receives the force on the pair's first grain (N), the contact law of
    the module docstring with the edge weight; the second grain's force is ``-pf[p]``, and
    exactly so, since every difference (position, velocity) changes sign under the swap and
    the products keep their magnitudes. ``pov[p]`` (want_stats): overlap / smaller radius
    of a pair in contact, else 0.
    """
    for p in nb.prange(ga.shape[0]):
        i = ga[p]
        t = gb[p]
        pf[p, 0] = 0.0
        pf[p, 1] = 0.0
        if want_stats:
            pov[p] = 0.0
        dx = min_image(rows[i, 0] - rows[t, 0], per_x, lx)
        dy = min_image(rows[i, 1] - rows[t, 1], per_y, ly)
        rsum = rows[i, 4] + rows[t, 4]
        d2 = dx * dx + dy * dy
        dvx = rows[i, 2] - rows[t, 2]
        dvy = rows[i, 3] - rows[t, 3]
        if d2 >= rsum * rsum:
            if dt_edge <= 0.0:
                continue
            lim = rsum + min(0.5 * dt_edge * np.sqrt(dvx * dvx + dvy * dvy), reach)
            if d2 >= lim * lim:
                continue
        if d2 == 0.0:
            continue
        d = np.sqrt(d2)
        inv = 1.0 / d
        nx = dx * inv
        ny = dy * inv
        delta = rsum - d
        vn = dvx * nx + dvy * ny
        w = edge_weight(delta, vn, dt_edge)
        if w == 0.0:
            continue
        et = etp[p]
        if mode == 1:
            dvx = vn * nx
            dvy = vn * ny
        pf[p, 0] = w * (k * delta * nx - et * dvx)
        pf[p, 1] = w * (k * delta * ny - et * dvy)
        if want_stats and delta > 0.0:
            pov[p] = delta / min(rows[i, 4], rows[t, 4])


@nb.njit(parallel=True, **JIT)
def hooke_sums(rows, mass, fixed, order, gstart, gent, pf, pov, wm, mode, dt_edge, reach,
               bounds, kinds, force, stats, want_stats, vel, ext, gx, gy, h):
    """Each grain's sum of its pair forces, its spring walls, then (h > 0) the half kick.

    Slot ``s`` (grain ``order[s]``) adds its entries ``gent[gstart[s]:gstart[s + 1]]``
    (entry 2 p + side: +pf[p] as the pair's first grain, -pf[p] as its second) in the order
    of its neighbours' grain indices: the order, and the terms, of the full list's sum
    before the half list (every grain evaluating all its pairs), so the bits are those,
    for any thread count and any rebuild schedule.

    Parameters
    ----------
    rows : (N, 5) [x, y, vx, vy, r] (:func:`verlet_first`); mass, fixed : (N,)
    order, gstart, gent, pf, pov : the half list's slots and entries, the pair buffers
    wm : (4, 3) per wall side [k_w (N/m), eta_w (kg/s), c_zeta_w]: the wall's dashpot is
        eta_w + c_zeta_w sqrt(k_w m) (a wall has infinite mass)
    mode, dt_edge, reach : contact law, step of the edge weight (0: none), its reach (m)
    bounds, kinds : domain (xmin, xmax, ymin, ymax, ...), side codes
    force : (N, 2) out, N; stats : (N, 3) out [grain contacts, largest overlap / radius,
        wall contacts]
    vel, ext, gx, gy, h : v += h ((force + ext)/m + g) for free grains when h > 0
    """
    for s in nb.prange(order.shape[0]):
        i = order[s]
        xi = rows[i, 0]
        yi = rows[i, 1]
        vxi = rows[i, 2]
        vyi = rows[i, 3]
        ri = rows[i, 4]
        fx = 0.0
        fy = 0.0
        nct = 0
        ovmax = 0.0
        for u in range(gstart[s], gstart[s + 1]):
            e = gent[u]
            p = e >> 1
            sg = 1.0 - 2.0 * (e & 1)  # -1 as the pair's second grain: exact, and no branch
            fx += sg * pf[p, 0]
            fy += sg * pf[p, 1]
            if want_stats and pov[p] > 0.0:
                nct += 1
                if pov[p] > ovmax:
                    ovmax = pov[p]
        nwall = 0
        if not fixed[i] and near_sides(bounds, xi, yi, ri + 2.0 * reach):
            for side in range(4):
                is_wall, delta, nx, ny = wall_contact(kinds, bounds, side, xi, yi, ri)
                if not is_wall:
                    continue
                if delta < -reach:
                    continue
                vn = -(vxi * nx + vyi * ny)
                w = edge_weight(delta, vn, dt_edge)
                if w == 0.0:
                    continue
                if mode == 1:
                    dvx = -vn * nx
                    dvy = -vn * ny
                else:
                    dvx = vxi
                    dvy = vyi
                kw = wm[side, 0]
                etw = wm[side, 1] + wm[side, 2] * np.sqrt(kw * mass[i])
                fx += w * (kw * delta * nx - etw * dvx)
                fy += w * (kw * delta * ny - etw * dvy)
                if want_stats and delta > 0.0:
                    nwall += 1
                    if delta / ri > ovmax:
                        ovmax = delta / ri
        force[i, 0] = fx
        force[i, 1] = fy
        if want_stats:
            stats[i, 0] = nct
            stats[i, 1] = ovmax
            stats[i, 2] = nwall
        if h > 0.0 and not fixed[i]:
            vel[i, 0] += h * ((fx + ext[i, 0]) / mass[i] + gx)
            vel[i, 1] += h * ((fy + ext[i, 1]) / mass[i] + gy)


@nb.njit(inline="always", **JIT)
def near_sides(bounds, xi, yi, reach):
    """Whether a grain centred at (xi, yi) is within ``reach`` (m) of a side's line.

    A spring wall (whole or a patch's segment, :func:`wall_contact`) lies on its side's
    line, so a grain farther than r + the edge reach from every line meets none: the
    contact passes give r + twice the reach, a margin far above round-off, and skip the
    four sides' contact tests (most grains of a large box), with unchanged results. Every
    test of :func:`_boundary` needs the centre within r of a line or beyond it:
    :func:`verlet_first` gives 2 r (the rounding of x - 2 r <= x - r keeps it exact).
    """
    return (xi - reach <= bounds[0] or xi + reach >= bounds[1] or yi - reach <= bounds[2]
            or yi + reach >= bounds[3])


@nb.njit(inline="always", **JIT)
def wall_contact(kinds, bounds, side, xi, yi, ri):
    """``(is_wall, delta, nx, ny)``: the spring wall of ``side`` seen by a grain at (xi, yi)
    of radius ri: overlap delta (m, < 0 apart) and the unit normal into the domain.

    A whole wall side is the line of the side. A side of patches has its wall patches as
    segments with ends: a grain whose centre lies over a segment meets its line, one
    beside it meets its nearer end (a corner contact, normal from the end to the centre),
    so a grain at the edge of an outlet patch is pushed off the edge, not lifted; of
    several segments the deepest contact counts.
    """
    k = kinds[side]
    if k == WALL:
        if side == 0:
            return True, bounds[0] - (xi - ri), 1.0, 0.0
        if side == 1:
            return True, (xi + ri) - bounds[1], -1.0, 0.0
        if side == 2:
            return True, bounds[2] - (yi - ri), 0.0, 1.0
        return True, (yi + ri) - bounds[3], 0.0, -1.0
    if k != PATCHED:
        return False, 0.0, 0.0, 0.0
    o = int(bounds[4 + side])
    n = int(bounds[o])
    along = yi if side < 2 else xi
    line = bounds[side]
    inward = 1.0 if side == 0 or side == 2 else -1.0
    normal_dist = (xi - line if side < 2 else yi - line) * inward  # >= 0 inside
    start = bounds[2] if side < 2 else bounds[0]
    found = False
    best, bnx, bny = -1e300, 0.0, 0.0
    for q in range(n):
        end = bounds[o + 1 + 2 * q]
        if int(bounds[o + 2 + 2 * q]) == WALL:
            if along >= start and along <= end:
                delta, na, nn = ri - normal_dist, 0.0, 1.0
            else:
                c = start if along < start else end
                da, dn = along - c, normal_dist
                dist = np.sqrt(da * da + dn * dn)
                delta = ri - dist
                na, nn = (da / dist, dn / dist) if dist > 0.0 else (0.0, 1.0)
            if delta > best:
                found = True
                best = delta
                if side < 2:
                    bnx, bny = nn * inward, na
                else:
                    bnx, bny = na, nn * inward
        start = end
    return found, best, bnx, bny


@nb.njit(inline="always", **JIT)
def _boundary(i, pos, vel, radius, bounds, kinds):
    """Reflecting (seed 3.1.5) and periodic sides for grain i; 1 if it reached a reinsert
    side, 2 if its centre crossed an outlet (whole side or patch).

    Reflect: a grain whose surface is beyond the wall *and* moves outward has that
    velocity component multiplied by -0.99; once reversed it moves inward, so it is
    never reversed again while still outside (seed 3.1.5). Periodic: wrap positions.
    """
    r = radius[i]
    x, y = pos[i, 0], pos[i, 1]
    if kinds[0] == PERIODIC:
        lx = bounds[1] - bounds[0]
        if pos[i, 0] < bounds[0]:
            pos[i, 0] += lx
        elif pos[i, 0] >= bounds[1]:
            pos[i, 0] -= lx
    else:
        k0 = side_code(kinds, bounds, 0, x, y)
        k1 = side_code(kinds, bounds, 1, x, y)
        if k0 == REFLECT and pos[i, 0] - r < bounds[0] and vel[i, 0] < 0.0:
            vel[i, 0] *= -0.99
        if k1 == REFLECT and pos[i, 0] + r > bounds[1] and vel[i, 0] > 0.0:
            vel[i, 0] *= -0.99
        if (k0 == OUTLET and x < bounds[0]) or (k1 == OUTLET and x > bounds[1]):
            return 2
    if kinds[2] == PERIODIC:
        ly = bounds[3] - bounds[2]
        if pos[i, 1] < bounds[2]:
            pos[i, 1] += ly
        elif pos[i, 1] >= bounds[3]:
            pos[i, 1] -= ly
    else:
        k2 = side_code(kinds, bounds, 2, pos[i, 0], y)
        k3 = side_code(kinds, bounds, 3, pos[i, 0], y)
        if k2 == REFLECT and pos[i, 1] - r < bounds[2] and vel[i, 1] < 0.0:
            vel[i, 1] *= -0.99
        if k3 == REFLECT and pos[i, 1] + r > bounds[3] and vel[i, 1] > 0.0:
            vel[i, 1] *= -0.99
        if (k2 == OUTLET and y < bounds[2]) or (k3 == OUTLET and y > bounds[3]):
            return 2
        if k3 == REINSERT and pos[i, 1] + r >= bounds[3]:
            return 1
    return 0


@nb.njit(inline="always", **JIT)
def _disp2(i, pos, pos0, per_x, per_y, lx, ly):
    dx = min_image(pos[i, 0] - pos0[i, 0], per_x, lx)
    dy = min_image(pos[i, 1] - pos0[i, 1], per_y, ly)
    return dx * dx + dy * dy


@nb.njit(parallel=True, **JIT)
def verlet_first(pos, vel, force, ext, mass, radius, fixed, gx, gy, dt, rows, bounds, kinds,
                 flags, pos0, per_x, per_y, lx, ly):
    """First part of a velocity-Verlet step, one pass over the grains.

    v += a dt/2; x += v dt; boundaries; then the grain's packed row for the contact pass,
    ``rows[i]`` = [x, y, vx~, vy~, r] with v~ = v + a dt/2 the velocity predicted to the
    end of the step, for the dashpots (zero for fixed grains; :func:`pack_rows`). Returns
    (largest squared displacement since the neighbour list was built, number of grains
    flagged for reinsertion).
    """
    h = 0.5 * dt
    m = 0.0
    nflag = 0
    for i in nb.prange(pos.shape[0]):
        flags[i] = 0
        if fixed[i]:
            rows[i, 0] = pos[i, 0]
            rows[i, 1] = pos[i, 1]
            rows[i, 2] = 0.0
            rows[i, 3] = 0.0
            rows[i, 4] = radius[i]
            continue
        ax = (force[i, 0] + ext[i, 0]) / mass[i] + gx
        ay = (force[i, 1] + ext[i, 1]) / mass[i] + gy
        vel[i, 0] += h * ax
        vel[i, 1] += h * ay
        pos[i, 0] += dt * vel[i, 0]
        pos[i, 1] += dt * vel[i, 1]
        f = 0
        if near_sides(bounds, pos[i, 0], pos[i, 1], 2.0 * radius[i]):
            f = _boundary(i, pos, vel, radius, bounds, kinds)
        flags[i] = f
        nflag += min(f, 1)
        rows[i, 0] = pos[i, 0]
        rows[i, 1] = pos[i, 1]
        rows[i, 2] = vel[i, 0] + h * ax
        rows[i, 3] = vel[i, 1] + h * ay
        rows[i, 4] = radius[i]
        m = max(m, _disp2(i, pos, pos0, per_x, per_y, lx, ly))
    return m, nflag


@nb.njit(parallel=True, **JIT)
def pack_rows(pos, vel, radius, rows):
    """rows[i] = [x, y, vx, vy, r]: the contact pass's input at fixed time (velocities
    ``vel`` for the dashpots)."""
    for i in nb.prange(pos.shape[0]):
        rows[i, 0] = pos[i, 0]
        rows[i, 1] = pos[i, 1]
        rows[i, 2] = vel[i, 0]
        rows[i, 3] = vel[i, 1]
        rows[i, 4] = radius[i]


@nb.njit(parallel=True, **JIT)
def seed_update(pos, vel, force, ext, mass, radius, fixed, gx, gy, dt, bounds, kinds, flags,
                pos0, per_x, per_y, lx, ly):
    """The seed's scheme (3.1.2-3.1.3): v_new = v + a dt; x += dt (v_new + v_old) / 2.

    Then the boundaries; returns (largest squared displacement since the list build,
    number of grains flagged for reinsertion).
    """
    m = 0.0
    nflag = 0
    for i in nb.prange(pos.shape[0]):
        flags[i] = 0
        if fixed[i]:
            continue
        for d in range(2):
            g = gx if d == 0 else gy
            vold = vel[i, d]
            vnew = vold + dt * ((force[i, d] + ext[i, d]) / mass[i] + g)
            vel[i, d] = vnew
            pos[i, d] += dt * (vnew + vold) * 0.5
        f = _boundary(i, pos, vel, radius, bounds, kinds)
        flags[i] = f
        nflag += min(f, 1)
        m = max(m, _disp2(i, pos, pos0, per_x, per_y, lx, ly))
    return m, nflag


@nb.njit(parallel=True, **JIT)
def max_disp2(pos, pos0, fixed, per_x, per_y, lx, ly):
    """Largest squared displacement of a free grain since the neighbour list was built."""
    m = 0.0
    for i in nb.prange(pos.shape[0]):
        if not fixed[i]:
            m = max(m, _disp2(i, pos, pos0, per_x, per_y, lx, ly))
    return m


@nb.njit(**JIT)
def health(pos, vel, fixed, bounds, kinds, margin):
    """Index of the first free grain that is NaN or outside the domain, or -1.

    Returns (index, code): code 1 = non-finite, 2 = outside the domain by more than
    ``margin`` (m) on a non-periodic side.
    """
    for i in range(pos.shape[0]):
        if fixed[i]:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(vel[i, 0])
                and np.isfinite(vel[i, 1])):
            return i, 1
        if kinds[0] != PERIODIC and (x < bounds[0] - margin or x > bounds[1] + margin):
            return i, 2
        if kinds[2] != PERIODIC and (y < bounds[2] - margin or y > bounds[3] + margin):
            return i, 2
    return -1, 0
