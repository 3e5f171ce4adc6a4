"""Wall materials: ``[contact.walls]`` (all spring walls) and ``[contact.walls.<side>]``.

A spring wall (``domain.boundaries`` side ``"wall"``) pushes a grain of mass m back with
the linear spring-dashpot of seed eqs. 2.1-2.2 with m* = m (a wall has infinite mass):
stiffness k_w, damping eta_w (or a restitution e_w: eta_w = 2 zeta(e_w) sqrt(k_w m)) and,
with friction, a Coulomb coefficient mu_w. Each defaults to the grains' value of
``[contact]`` (the stiffness to ``contact.wall_stiffness`` when given); a side's table
overrides ``[contact.walls]`` for that side.

:func:`wall_materials` resolves the four sides (order ``left, right, bottom, top``) into
the arrays the contact kernels take per wall: ``stiffness`` N/m, ``eta`` kg/s,
``c_zeta`` (eta = eta + c_zeta sqrt(k_w m)), ``restitution`` (of a grain on the wall,
e_w), ``friction``. Today's kernels take one wall stiffness (``ContactLaw.kw``) and the
grains' damping and friction for every wall; :func:`check_walls` therefore accepts a
uniform ``stiffness`` and values equal to the grains', and refuses the rest with one line
until the kernels take the arrays (the contact model's per-side wall rows,
``ContactLaw.rows``, have room for them; filling them is the part still to do).
"""

from __future__ import annotations

import numpy as np

from fvdem.particles.contact import restitution as restitution_of
from fvdem.particles.contact import zeta_from_restitution

__all__ = ["KERNELS_TAKE_WALL_ARRAYS", "MATERIAL_KEYS", "SIDES", "check_walls",
           "wall_materials", "walls_line"]

SIDES = ("left", "right", "bottom", "top")
MATERIAL_KEYS = ("stiffness", "restitution", "damping", "friction")
#: set True when the contact kernels take per-wall arrays (then every value is accepted)
KERNELS_TAKE_WALL_ARRAYS = False


def _given(walls, side):
    """The keys given for ``side``: the side's table over [contact.walls]."""
    out = {k: getattr(walls, k) for k in MATERIAL_KEYS if getattr(walls, k) is not None}
    table = getattr(walls, side)
    for k in MATERIAL_KEYS:
        v = getattr(table, k)
        if v is not None:
            if k in ("restitution", "damping"):  # the side's dashpot replaces the common one
                out.pop("restitution", None)
                out.pop("damping", None)
            out[k] = v
    return out


def wall_materials(contact) -> dict:
    """Per-side material arrays (:data:`SIDES` order) of a ``[contact]`` section."""
    walls = contact.walls
    k0 = contact.wall_stiffness if contact.wall_stiffness is not None else contact.stiffness
    out = {k: np.zeros(4) for k in ("stiffness", "eta", "c_zeta", "friction")}
    out["restitution"] = np.full(4, np.nan)  # NaN: given by a damping (depends on the mass)
    for i, side in enumerate(SIDES):
        g = _given(walls, side)
        out["stiffness"][i] = g.get("stiffness", k0)
        out["friction"][i] = g.get("friction", contact.friction)
        e = g.get("restitution", None if "damping" in g else contact.restitution)
        if e is not None:
            out["c_zeta"][i] = 2.0 * zeta_from_restitution(e)
            out["restitution"][i] = e
        else:
            out["eta"][i] = g.get("damping", contact.damping or 0.0)
    return out


def check_walls(contact, boundaries, file, problems) -> None:
    """One line per problem of ``[contact.walls]`` (and per value today's kernels lack)."""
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
    if KERNELS_TAKE_WALL_ARRAYS or problems:
        return
    m = wall_materials(contact)
    spring = [i for i, s in enumerate(SIDES) if getattr(boundaries, s) == "wall"]
    pending = "(today the contact kernels take one wall stiffness and the grains' " \
              "restitution or damping and friction for every wall; docs/running.md, walls)"
    if len({m["stiffness"][i] for i in spring if np.isfinite(m["stiffness"][i])}) > 1:
        each = ", ".join(f"{SIDES[i]} {m['stiffness'][i]:g}" for i in spring)
        problems.append(f"{file}: [contact.walls.<side>] 'stiffness' differs between the "
                        f"spring walls ({each} N/m): give one [contact.walls] stiffness "
                        f"{pending}")
    mu = [SIDES[i] for i in spring if m["friction"][i] != contact.friction]
    if mu:
        got = ", ".join(f"{s} {m['friction'][SIDES.index(s)]:g}" for s in mu)
        problems.append(f"{file}: wall friction ({got}) differs from 'contact.friction' = "
                        f"{contact.friction:g}; give the grains' value {pending}")
    c0 = (2.0 * zeta_from_restitution(contact.restitution)
          if contact.restitution is not None else 0.0)
    damp = [SIDES[i] for i in spring
            if not (m["eta"][i] == (contact.damping or 0.0) and m["c_zeta"][i] == c0)]
    if damp:
        problems.append(f"{file}: the wall damping ({', '.join(damp)}) differs from the "
                        "grains' ('contact.damping' / 'contact.restitution'); give the "
                        f"grains' value {pending}")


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
        eta = m["eta"][i] + m["c_zeta"][i] * np.sqrt(k * mass)
        e = restitution_of(eta / (2.0 * np.sqrt(k * mass)))
        parts.append(f"{s} k_w = {k:g} N/m, e_w = {e:.4g}, mu_w = {m['friction'][i]:g}")
    return ("walls     spring walls (lightest free grain, m* = m): " + "; ".join(parts))
