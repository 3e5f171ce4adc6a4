"""Wall materials: ``[contact.walls]`` (all spring walls) and ``[contact.walls.<side>]``.

A spring wall (``domain.boundaries`` side ``"wall"``) pushes a grain of mass m back with
the linear spring-dashpot of seed eqs. 2.1-2.2 with m* = m (a wall has infinite mass):
stiffness k_w, damping eta_w (or a restitution e_w: eta_w = 2 zeta(e_w) sqrt(k_w m)) and,
with friction, a Coulomb coefficient mu_w. Each defaults to the grains' value of
``[contact]`` (the stiffness to ``contact.wall_stiffness`` when given); a side's table
overrides ``[contact.walls]`` for that side.

:func:`wall_materials` (defined in :mod:`fvdem.particles.contact`, which builds the law from
it; imported here, so that this module depends on that one and not the other way round)
resolves the four sides (order ``left, right, bottom, top``) into
the arrays the contact kernels take per wall: ``stiffness`` N/m, ``eta`` kg/s,
``c_zeta`` (eta = eta + c_zeta sqrt(k_w m)), ``restitution`` (of a grain on the wall,
e_w), ``friction``. :class:`fvdem.particles.contact.ContactLaw` turns them into the
per-side rows of both contact kernels (the frictionless hooke kernel's k_w, eta_w,
c_zeta_w; the general kernel's full wall rows, ``ContactLaw.rows``). Hertz walls are of
the grains' material (E*, nu): they take their own restitution (Tsuji's alpha(e_w)) and
friction, not a stiffness or a dashpot. A wall with friction on frictionless grains
turns the grains (the general kernel), so it needs what friction needs: normal damping
and velocity Verlet.
"""

from __future__ import annotations

import numpy as np

from fvdem.particles.contact import MATERIAL_KEYS, SIDES, wall_materials
from fvdem.particles.contact import restitution as restitution_of

__all__ = ["KERNELS_TAKE_WALL_ARRAYS", "MATERIAL_KEYS", "SIDES", "check_walls",
           "wall_materials", "walls_line"]

#: the contact kernels take per-wall arrays (every value of a side is applied)
KERNELS_TAKE_WALL_ARRAYS = True


def check_walls(contact, boundaries, file, problems, integrator="verlet") -> None:
    """One line per problem of ``[contact.walls]``."""
    walls = contact.walls
    tables = [("contact.walls", walls)] + [(f"contact.walls.{s}", getattr(walls, s))
                                           for s in SIDES]
    for where, t in tables:
        if t.restitution is not None and t.damping is not None:
            problems.append(f"{file}: give either '{where}.damping' (kg/s) or "
                            f"'{where}.restitution' (0 < e <= 1), not both")
    if walls.stiffness is not None and contact.wall_stiffness is not None:
        problems.append(f"{file}: give either 'contact.wall_stiffness' or "
                        "'contact.walls.stiffness' (N/m), not both")
    for s in SIDES:
        kind = getattr(boundaries, s)
        t = getattr(walls, s)
        if kind != "wall" and any(getattr(t, k) is not None for k in MATERIAL_KEYS):
            problems.append(f"{file}: [contact.walls.{s}] applies to a spring wall, but "
                            f"'domain.boundaries.{s}' = {kind!r} (allowed there: \"wall\")")
    if contact.model == "hertz":
        for where, t in tables:
            for key in ("stiffness", "damping"):
                if getattr(t, key) is not None:
                    problems.append(f"{file}: '{where}.{key}' applies to 'contact.model' = "
                                    "\"hooke\"; hertz walls are of the grains' material "
                                    "('contact.youngs_modulus', 'contact.poisson_ratio') and "
                                    f"take '{where}.restitution' and '{where}.friction'")
    if problems or contact.friction > 0.0:
        # values may be out of range (wall_materials needs valid ones); with grain friction
        # check_section checks the damping mode and integrator
        return
    m = wall_materials(contact)
    rough = [SIDES[i] for i, s in enumerate(SIDES)
             if getattr(boundaries, s) == "wall" and m["friction"][i] > 0.0]
    if rough and contact.model == "hooke" and contact.damping_mode == "relative":
        problems.append(f"{file}: wall friction ({', '.join(rough)}) needs "
                        "'contact.damping_mode' = \"normal\" (the \"relative\" dashpot of seed "
                        "eq. 2.2 also damps the tangential motion; with friction the grains "
                        "turn and the tangential dashpot is 'contact.tangential_damping')")
    if rough and integrator != "verlet":
        problems.append(f"{file}: wall friction ({', '.join(rough)}) needs 'time.integrator' "
                        "= \"verlet\" (the seed's scheme is kept for the frictionless seed "
                        "model)")


def walls_line(case) -> str | None:
    """The ``fvdem check`` line of the spring walls (None when there is none)."""
    b, c = case.domain.boundaries, case.contact
    spring = [s for s in SIDES if getattr(b, s) == "wall"]
    if not spring:
        return None
    m = wall_materials(c)
    free = ~case.initial["fixed"]
    r = case.initial["radius"][free] if free.any() else case.initial["radius"]
    if not r.size:  # no grain yet: the ones [[particles.insert]] brings
        from fvdem.particles.insert import insert_radii
        r = insert_radii(case.inserts, case.particles.diameter)
    mass = 4.0 / 3.0 * np.pi * float(r.min()) ** 3 * case.particles.density
    parts = []
    for s in spring:
        i = SIDES.index(s)
        k = m["stiffness"][i]
        if c.model == "hertz":  # Tsuji's damping: e_w is the wall's restitution at any speed
            e = m["restitution"][i] if np.isfinite(m["restitution"][i]) else 1.0
            parts.append(f"{s} Hertz (grains' E*), e_w = {e:.4g}, mu_w = {m['friction'][i]:g}")
            continue
        eta = m["eta"][i] + m["c_zeta"][i] * np.sqrt(k * mass)
        e = restitution_of(eta / (2.0 * np.sqrt(k * mass)))
        parts.append(f"{s} k_w = {k:g} N/m, e_w = {e:.4g}, mu_w = {m['friction'][i]:g}")
    return ("walls     spring walls (lightest free grain, m* = m): " + "; ".join(parts))
