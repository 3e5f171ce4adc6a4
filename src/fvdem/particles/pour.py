"""``fill = "pour"``: grains dropped into a region and settled under gravity, without gas,
before the run starts (issue 20 item 5).

The grains are first placed at random without overlap
(:func:`~fvdem.particles.candidates.random_fill`)
in a loose column of the region's width, from the region's bottom up to the height that
holds them at area fraction :data:`LOOSE` (above the domain if need be), then fall with
the case's contact law (spring-dashpot, friction if any; seed eqs. 2.1-2.2) between spring
walls at the region's sides and bottom, onto the grains placed before them (held fixed),
until the grains' rms speed is below :data:`STILL` sqrt(g d) or :data:`MAX_FALLS`
free-fall times of the column have passed; after the first free-fall time a background
drag (time scale :data:`QUENCH` free-fall times) takes the rattling out. What the
settling reached (time, steps, speeds, the bed's height and area fraction) is one line
of ``fvdem check`` and of the log. Measured bulk area fractions 0.78-0.83 (frictionless
or mu = 0.5, equal or spread sizes; benchmarks/fill_limits.py, docs/running.md
"Filling"): the random packings of real beds, below the hexagonal 0.9069.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["LOOSE", "MAX_FALLS", "QUENCH", "STILL", "pour", "pour_line", "pour_region"]

#: the densest packing of equal discs, pi / (2 sqrt 3)
HEX = math.pi / (2.0 * math.sqrt(3.0))
#: area fraction of the loose column the grains are released from
LOOSE = 0.35
#: settled when the grains' rms speed is below this times sqrt(g d_mean) (frictionless
#: discs never stop creeping: a frictionless pile has no angle of repose)
STILL = 0.02
#: the settling stops after this many free-fall times sqrt(2 H / g) of the column
MAX_FALLS = 40.0
#: time scale of the background drag after the first free-fall time, in free-fall times
QUENCH = 0.1


def pour(box, radii, density, law, gravity, dt, rng, existing_pos, existing_r):
    """Positions (n, 2) m of grains of ``radii`` (m) poured into ``box`` = [x0, y0, x1, y1]
    m, and a dict of what the settling reached; (None, reason) when it cannot.

    ``law`` is the case's :class:`~fvdem.particles.contact.ContactLaw`, ``dt`` its step (s),
    ``gravity`` (gx, gy) m/s^2 (must point along -y), ``existing_pos`` (m, 2) and
    ``existing_r`` (m,) the grains placed before (obstacles, held fixed while settling).
    """
    from fvdem.particles.engine import DEMEngine
    from fvdem.particles.candidates import random_fill
    from fvdem.particles.set import ParticleSet
    gx, gy = float(gravity[0]), float(gravity[1])
    if not (gy < 0 and abs(gx) <= 1e-12 * abs(gy)):
        return None, f"needs gravity along -y to settle the grains, got {[gx, gy]} m/s^2"
    x0, y0, x1, y1 = box
    w = x1 - x0
    rmax = float(radii.max())
    height = max(math.pi * float((radii**2).sum()) / (LOOSE * w), y1 - y0)
    column = (x0, y0, x1, y0 + height)
    if existing_r.size:  # obstacles: grains reaching into the column's strip
        near = ((existing_pos[:, 0] + existing_r > x0) & (existing_pos[:, 0] - existing_r < x1)
                & (existing_pos[:, 1] + existing_r > y0))
        ob_p, ob_r = existing_pos[near], existing_r[near]
    else:
        ob_p, ob_r = np.zeros((0, 2)), np.zeros(0)
    pos = random_fill(column, radii, rng, ob_p, ob_r)
    if pos is None:
        return None, (f"cannot release {radii.size} grains in a column {w:g} m wide and "
                      f"{height:g} m high at area fraction {LOOSE}")
    n = radii.size
    grains = ParticleSet(np.concatenate([pos, ob_p]), np.zeros((n + len(ob_r), 2)),
                         np.concatenate([radii, ob_r]), density,
                         np.concatenate([np.zeros(n, bool), np.ones(len(ob_r), bool)]))
    top = y0 + height + 4.0 * rmax
    bounds = (x0, x1, y0, top)
    sides = {"left": "wall", "right": "wall", "bottom": "wall", "top": "wall"}
    engine = DEMEngine(grains, bounds, sides, law, (0.0, gy), "verlet", True)
    g = -gy
    t_fall = math.sqrt(2.0 * height / g)
    still = STILL * math.sqrt(g * 2.0 * float(radii.mean()))
    every = max(int(0.01 * t_fall / dt), 1)
    max_steps = int(MAX_FALLS * t_fall / dt) + 1
    engine.start(dt)
    steps, vmax, vrms = 0, math.inf, math.inf
    # after one free-fall time, a background drag of time scale QUENCH t_fall takes the
    # rattling out (velocities scaled down between blocks of steps); the packing is made
    # in the fall and the first impacts, with the case's own contact law
    quench = math.exp(-every * dt / (QUENCH * t_fall))
    with engine.pinned():
        while steps < max_steps:
            for _ in range(every):
                engine.step(dt)
            steps += every
            v2 = (grains.velocity[:n] ** 2).sum(axis=1)
            vmax, vrms = float(np.sqrt(v2.max())), float(np.sqrt(v2.mean()))
            if steps * dt > t_fall:
                if vrms < still:
                    break
                grains.velocity[:n] *= quench
                if grains.angular_velocity is not None:
                    grains.angular_velocity[:n] *= quench
    out = grains.position[:n].copy()
    bed_top = float((out[:, 1] + radii).max())
    # bulk: the centres 2 largest diameters above the floor and 3 below the top surface
    lo, hi = y0 + 4.0 * rmax, bed_top - 6.0 * rmax
    inside = (out[:, 1] >= lo) & (out[:, 1] < hi)
    bulk = (math.pi * float((radii[inside] ** 2).sum()) / (w * (hi - lo)) if hi > lo
            else math.nan)
    info = {"time": steps * dt, "steps": steps, "vmax": vmax, "vrms": vrms,
            "settled": vrms < still,
            "still": still, "top": bed_top, "bulk": bulk,
            "fraction": math.pi * float((radii**2).sum()) / (w * (bed_top - y0))}
    return out, info


def pour_line(where: str, info: dict) -> str:
    """The log / ``fvdem check`` line of a pour."""
    how = ("settled" if info["settled"] else
           f"NOT settled (stopped after {MAX_FALLS:g} free-fall times)")
    return (f"{where}: poured and {how} in {info['time']:.4g} s ({info['steps']} steps, rms "
            f"speed {info['vrms']:.3g} m/s, still below {info['still']:.3g} m/s, fastest "
            f"{info['vmax']:.3g} m/s): "
            f"bed top y = {info['top']:.4g} m, area fraction {info['fraction']:.3f} of the "
            f"box's width up to it, "
            + (f"{info['bulk']:.3f} in the bulk (centres 2 largest diameters above the floor "
               "to 3 below the top)" if math.isfinite(info["bulk"]) else
               "no bulk fraction (the bed is less than 5 largest diameters deep: its centres "
               "are all within 2 diameters of the floor or 3 of the top)"))


def pour_region(bx, rad, ep, er, pcfg, domain, contact, time, rng, k, file, problems, report):
    """Positions of a ``fill = "pour"`` region (None with a problem line)."""
    from fvdem.particles.contact import ContactLaw
    law = ContactLaw.from_section(contact)
    m_min = 4.0 / 3.0 * math.pi * float(rad.min()) ** 3 * pcfg.density
    try:
        t_c = law.critical(m_min)["t_c"]
    except (OverflowError, ZeroDivisionError, ValueError):
        t_c = math.nan
    if not (math.isfinite(t_c) and t_c > 0):
        problems.append(f"{file}: 'particles.region[{k}]': fill = \"pour\" needs a finite "
                        "contact time ([contact] stiffness and damping) to settle the grains")
        return None
    (_, y0), (_, ly) = domain.origin, domain.size
    least = bx[1] + math.pi * float((rad**2).sum()) / (HEX * (bx[2] - bx[0]))
    if least > y0 + ly:  # not even a hexagonal packing fits: refused before the pour
        problems.append(f"{file}: 'particles.region[{k}]': fill = \"pour\" of {rad.size} "
                        f"grains would reach y = {least:.4g} m even packed hexagonally "
                        f"({HEX:.4f}), above the domain's top y = {y0 + ly:g} m: lower "
                        f"'count' or 'fraction', or widen 'box' = {list(bx)!r} (m)")
        return None
    dt = t_c / time.steps_per_contact if isinstance(time.dt, str) else min(time.dt, t_c / 10)
    pos, info = pour(bx, rad, pcfg.density, law, domain.gravity, dt, rng, ep, er)
    if pos is None:
        problems.append(f"{file}: 'particles.region[{k}]': fill = \"pour\" {info}")
        return None
    why = _outside(pos, rad, domain, pcfg, bx, info)
    if why:
        problems.append(f"{file}: 'particles.region[{k}]': fill = \"pour\" {why}")
        return None
    if report is not None:
        report.append(pour_line(f"particles.region[{k}]", info))
    return pos


def _outside(pos, rad, domain, pcfg, box, info) -> str | None:
    """Why the poured grains do not fit the domain (None when they do): a bed above the
    domain's top, or grains pressed (as a pour presses them into the spring walls of its
    box) into a side of the domain that is not a spring wall."""
    (x0, y0), (lx, ly) = domain.origin, domain.size
    top = y0 + ly
    if info["top"] > top + 1e-9 * ly:
        return (f"settles {rad.size} grains into a bed up to y = {info['top']:.4g} m, above "
                f"the domain's top y = {top:g} m: lower 'count' or 'fraction', or widen "
                f"'box' = {list(box)!r} (m)")
    b = domain.boundaries
    tol = 1e-9 * max(lx, ly)
    for side, gap in (("left", pos[:, 0] - rad - x0), ("right", x0 + lx - pos[:, 0] - rad),
                      ("bottom", pos[:, 1] - rad - y0)):
        kind = getattr(b, side)
        if kind in ("wall", "periodic"):
            continue  # pressed in by up to max_initial_overlap r: allowed (fill.py)
        if (gap < -tol).any():
            return (f"presses its grains into the box's {side} side, which is the domain's "
                    f"{side} side, domain.boundaries.{side} = {kind!r}: a pour settles "
                    "against spring walls, so it needs a \"wall\" there, or a box that "
                    "starts inside the domain (e.g. on a row of fixed grains)")
    return None
