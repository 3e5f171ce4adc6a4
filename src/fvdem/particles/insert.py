"""``[[particles.insert]]``: grains inserted during the run at a stated rate into a box
(issue 20 item 5; LAMMPS ``fix pour``, LIGGGHTS ``fix insert/rate/region``).

Insertion ``k`` owes ``target(t) = min(floor(rate (min(t, end) - start) + 1e-9), count)``
grains at time t >= start. At each of its events (every ``every`` s, default 1/rate)
the grains owed and not yet placed are placed at random places of the box, wholly
inside it and overlapping no grain, with the velocity stated; a grain that finds no free
place in :data:`TRIES` random tries waits for the next event (and every later grain with
it, so the order of the grains, and so their sizes, never changes). With
``every`` <= 1/rate the count inserted by time t is rate (t - start) within one grain
(tests/physics/test_insertion.py).

Everything random is a pure function of the case's seed, the insertion's index and a
counter, never of a generator's running state: the diameter of grain i of insertion k is
element ``i % BLOCK`` of a block of :data:`BLOCK` diameters drawn for block ``i //
BLOCK`` (so discrete mass fractions are allocated per block, :func:`fvdem.particles.sizes.sample`),
and the places tried at an event come from a generator seeded by (seed, k, step). A
run resumed from a checkpoint (which holds the count placed) therefore inserts the same
grains at the same places as the uninterrupted run.

New grains are appended to the :class:`~fvdem.particles.set.ParticleSet` with ids
``n_initial + K i + k`` (K insertions: ids never collide and never repeat an outlet's);
the DEM engine grows through its public state methods (:func:`grow_engine`: the contact
springs of the grains present are kept, as an outlet's removal keeps them).
"""

from __future__ import annotations

import math

import numpy as np

from fvdem.particles import sizes

__all__ = ["BLOCK", "TRIES", "diameters", "grow", "grow_engine", "insert_radii", "place",
           "target"]

#: diameters are drawn in blocks of this many grains (discrete fractions: allocated per block)
BLOCK = 256
#: random places tried for one grain at one event before it waits for the next event
TRIES = 200
_SALT_SIZE, _SALT_PLACE = 0x1A5E, 0x9AC3  # separate the generators from the fills'


def spec_diameter(spec, particles_diameter):
    """The size spec of an insertion (its own ``diameter``, else ``particles.diameter``)."""
    return spec.diameter if spec.diameter is not None else particles_diameter


def _dmin(spec) -> float:
    """The smallest diameter a size spec can give, m."""
    if isinstance(spec, dict):
        return float(min(spec["sizes"])) if "sizes" in spec else float(spec["bounds"][0])
    return float(min(spec)) if isinstance(spec, list) else float(spec)


def insert_radii(inserts, particles_diameter) -> np.ndarray:
    """The smallest and largest radius (m) each insertion can give, (2 K,)."""
    out = []
    for s in inserts:
        d = spec_diameter(s, particles_diameter)
        out += [_dmin(d) / 2.0, sizes.dmax(d) / 2.0]
    return np.asarray(out, dtype=float)


def target(spec, t, end) -> int:
    """Grains insertion ``spec`` owes by time ``t`` (s), ``end`` its end (s)."""
    if t < spec.start - 1e-12:
        return 0
    n = math.floor(spec.rate * (min(t, end) - spec.start) + 1e-9)
    return max(min(n, spec.count) if spec.count is not None else n, 0)


def diameters(dspec, seed, k, i0, i1) -> np.ndarray:
    """Diameters (m) of grains ``i0`` .. ``i1 - 1`` of insertion ``k``, (i1 - i0,)."""
    out = []
    for b in range(i0 // BLOCK, -(-i1 // BLOCK) if i1 > i0 else 0):  # blocks over [i0, i1)
        rng = np.random.default_rng([int(seed), _SALT_SIZE, int(k), b])
        d = sizes.sample(dspec, BLOCK, rng)
        lo, hi = max(i0 - b * BLOCK, 0), min(i1 - b * BLOCK, BLOCK)
        out.append(d[lo:hi])
    return np.concatenate(out) if out else np.zeros(0)


def place_rng(seed, k, step):
    """The generator of the places tried at the event of insertion ``k`` at ``step``."""
    return np.random.default_rng([int(seed), _SALT_PLACE, int(k), int(step)])


def place(box, radii, rng, pos, rad, tries=TRIES) -> np.ndarray:
    """Centres (m, 2) for the first m of ``radii`` (m): each wholly inside ``box`` =
    [x0, y0, x1, y1] m and overlapping none of the grains ``pos`` (M, 2), ``rad`` (M,)
    nor those placed before it; placing stops at the first grain that finds no free
    place in ``tries`` random tries (m < len(radii))."""
    x0, y0, x1, y1 = (float(v) for v in box)
    rmax = float(radii.max()) if radii.size else 0.0
    reach = rmax + (float(rad.max()) if rad.size else 0.0)
    near = ((pos[:, 0] > x0 - reach) & (pos[:, 0] < x1 + reach)
            & (pos[:, 1] > y0 - reach) & (pos[:, 1] < y1 + reach)) if len(pos) else \
        np.zeros(0, bool)
    op, orad = pos[near].reshape(-1, 2), rad[near]
    out = []
    for r in radii:
        if x1 - x0 < 2 * r or y1 - y0 < 2 * r:
            break
        cx = rng.uniform(x0 + r, x1 - r, tries)
        cy = rng.uniform(y0 + r, y1 - r, tries)
        if len(op):
            d2 = (cx[:, None] - op[:, 0]) ** 2 + (cy[:, None] - op[:, 1]) ** 2
            free = (d2 >= (r + orad) ** 2).all(axis=1)
        else:
            free = np.ones(tries, bool)
        hit = np.flatnonzero(free)
        if hit.size == 0:
            break
        c = (cx[hit[0]], cy[hit[0]])
        out.append(c)
        op = np.vstack([op, c])
        orad = np.append(orad, r)
    return np.asarray(out, dtype=float).reshape(-1, 2)


def grow_engine(engine, add) -> None:
    """Append grains to ``engine.p`` with ``add()`` (a function that grows the
    particles) and grow the engine with them: its per-grain arrays are made for the new
    number and the contact springs of the grains already present are kept (the engine's
    own :meth:`state` / :meth:`resize` / :meth:`set_state`, as a restart uses them; new
    grains start with no spring, as they touch nothing)."""
    n_old = engine.p.n
    st = engine.state()
    add()
    engine.resize()
    if st:
        st = dict(st)
        wall = np.asarray(st["wall_history"])
        pad = np.zeros((engine.p.n - n_old,) + wall.shape[1:], dtype=wall.dtype)
        st["wall_history"] = np.concatenate([wall, pad])
    engine.set_state(st)


def grow(sim, pos, vel, radii, ids) -> None:
    """Append grains to the particles, the DEM engine and the reinsertion counts of
    ``sim`` (positions (m, 2) m, velocities (m, 2) m/s, radii (m,) m, ids (m,))."""
    p = sim.particles
    grow_engine(sim.engine, lambda: p.append(pos, vel, radii, ids))
    rs = sim.reinserter
    rs.count = np.concatenate([rs.count, np.zeros(len(radii), dtype=rs.count.dtype)])


def check_inserts(inserts, domain, particles_diameter, f, problems) -> None:
    """One problem line per inconsistent ``[[particles.insert]]`` table (the box inside the
    domain and wider than the largest grain, a window that can insert; every gas model
    takes new grains, ``FluidModel.on_insert``)."""
    (x0, y0), (lx, ly) = domain.origin, domain.size
    for k, s in enumerate(inserts):
        w = f"{f}: 'particles.insert[{k}]'"
        bx = s.box
        if not all(math.isfinite(v) for v in bx) or not (bx[0] < bx[2] and bx[1] < bx[3]):
            problems.append(f"{w}.box = {bx!r} must be [x0, y0, x1, y1] with x0 < x1 and "
                            "y0 < y1, in m")
            continue
        if bx[0] < x0 - 1e-12 or bx[2] > x0 + lx + 1e-12 or bx[1] < y0 - 1e-12 or \
                bx[3] > y0 + ly + 1e-12:
            problems.append(f"{w}.box = {bx!r} lies outside the domain [{x0:g}, {y0:g}, "
                            f"{x0 + lx:g}, {y0 + ly:g}] m")
        dkey = ("particles.diameter" if s.diameter is None
                else f"particles.insert[{k}].diameter")
        dmax = sizes.dmax(spec_diameter(s, particles_diameter))
        if dmax > min(bx[2] - bx[0], bx[3] - bx[1]):
            problems.append(f"{w}.box = {bx!r} m is narrower than the largest grain of "
                            f"'{dkey}' ({dmax:g} m): widen the box or use smaller grains")
        if s.end is not None and not s.end > s.start:
            problems.append(f"{w}: the window [{s.start:g}, {s.end:g}] s is empty: 'end' must "
                            "be above 'start' (s; default: no end)")
        if not all(math.isfinite(v) for v in s.velocity):
            problems.append(f"{w}.velocity = {s.velocity!r} must be finite numbers, in m/s")


def insert_lines(inserts, particles_diameter, end) -> list[str]:
    """One line per insertion for ``fvdem check`` and the log banner."""
    out = []
    for k, s in enumerate(inserts):
        stop = s.end if s.end is not None else end
        n = target(s, stop, stop)
        every = s.every if s.every is not None else 1.0 / s.rate
        out.append(f"particles.insert[{k}]: {s.rate:g} grains/s into box {list(s.box)!r} m "
                   f"from t = {s.start:g} s to "
                   + (f"{s.end:g} s" if s.end is not None else "the run's end")
                   + (f", at most {s.count}" if s.count is not None else "")
                   + f", every {every:.4g} s: {n} grains by t = {stop:g} s, "
                   + sizes.describe(spec_diameter(s, particles_diameter))
                   + f", velocity {list(s.velocity)!r} m/s")
    return out
