"""Test-only reference kernels: O(N^2) contact forces to compare the cell list with.

Kept out of the package (the production kernels are in src/fvdem/particles/kernels.py).
"""

import numba as nb
import numpy as np

from fvdem.jit import JIT
from fvdem.particles.kernels import edge_weight, min_image, wall_contact


@nb.njit(**JIT)
def brute_force_forces(pos, vel, radius, mass, fixed, k, eta, c_zeta, mode, per_x, per_y, lx,
                       ly, force):
    """O(N^2) reference of :func:`contact_forces` (tests only); returns contact count."""
    n = pos.shape[0]
    npairs = 0
    for i in range(n):
        fx = 0.0
        fy = 0.0
        for j in range(n):
            if j == i:
                continue
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            if per_x:
                if dx > 0.5 * lx:
                    dx -= lx
                elif dx < -0.5 * lx:
                    dx += lx
            if per_y:
                if dy > 0.5 * ly:
                    dy -= ly
                elif dy < -0.5 * ly:
                    dy += ly
            rsum = radius[i] + radius[j]
            d2 = dx * dx + dy * dy
            if d2 >= rsum * rsum or d2 == 0.0:
                continue
            if fixed[i] and fixed[j]:
                continue
            npairs += 1
            d = np.sqrt(d2)
            nx = dx / d
            ny = dy / d
            delta = rsum - d
            im = (0.0 if fixed[i] else 1.0 / mass[i]) + (0.0 if fixed[j] else 1.0 / mass[j])
            et = eta + c_zeta * np.sqrt(k / im)
            dvx = vel[i, 0] - vel[j, 0]
            dvy = vel[i, 1] - vel[j, 1]
            if mode == 1:
                vn = dvx * nx + dvy * ny
                dvx = vn * nx
                dvy = vn * ny
            fx += k * delta * nx - et * dvx
            fy += k * delta * ny - et * dvy
        force[i, 0] = fx
        force[i, 1] = fy
    return npairs // 2


@nb.njit(**JIT)
def full_list_forces(pos, vd, radius, mass, fixed, k, eta, c_zeta, wm, mode, per_x, per_y,
                     lx, ly, dt_edge, reach, bounds, kinds, force):
    """The frictionless Hooke forces as the full-list kernel summed them before the half
    list (tests only): every grain evaluates each of its pairs from its own side and adds
    them in the order of the neighbours' indices (here all grains, O(N^2): pairs beyond the
    edge reach add nothing), then its spring walls."""
    n = pos.shape[0]
    for i in range(n):
        fx = 0.0
        fy = 0.0
        imi = 0.0 if fixed[i] else 1.0 / mass[i]
        for t in range(n):
            imt = 0.0 if fixed[t] else 1.0 / mass[t]
            if t == i or imi + imt == 0.0:
                continue
            dx = min_image(pos[i, 0] - pos[t, 0], per_x, lx)
            dy = min_image(pos[i, 1] - pos[t, 1], per_y, ly)
            rsum = radius[i] + radius[t]
            d2 = dx * dx + dy * dy
            dvx = vd[i, 0] - vd[t, 0]
            dvy = vd[i, 1] - vd[t, 1]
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
            et = eta + c_zeta * np.sqrt(k / (imi + imt))
            if mode == 1:
                dvx = vn * nx
                dvy = vn * ny
            fx += w * (k * delta * nx - et * dvx)
            fy += w * (k * delta * ny - et * dvy)
        if not fixed[i]:
            for side in range(4):
                is_wall, delta, nx, ny = wall_contact(kinds, bounds, side, pos[i, 0], pos[i, 1],
                                                      radius[i])
                if not is_wall or delta < -reach:
                    continue
                vn = -(vd[i, 0] * nx + vd[i, 1] * ny)
                w = edge_weight(delta, vn, dt_edge)
                if w == 0.0:
                    continue
                if mode == 1:
                    dvx = -vn * nx
                    dvy = -vn * ny
                else:
                    dvx = vd[i, 0]
                    dvy = vd[i, 1]
                kw = wm[side, 0]
                etw = wm[side, 1] + wm[side, 2] * np.sqrt(kw * mass[i])
                fx += w * (kw * delta * nx - etw * dvx)
                fy += w * (kw * delta * ny - etw * dvy)
        force[i, 0] = fx
        force[i, 1] = fy
