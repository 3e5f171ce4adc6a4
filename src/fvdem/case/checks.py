"""Cross-key checks of a case and its derived defaults (loaded by :func:`fvdem.case.load_case`).

:func:`check_consistency` checks keys against each other before the grains are built
(periodic pairs, reinsertion at the top only, damping or restitution, friction keys,
fills inside the domain); :func:`resolve` fills what follows from the grains: the slab
depth (default: the mean diameter), the contact time t_c = pi / omega_d of the stiffest,
lightest pair (seed eqs. 2.1-2.2) and ``dt = "auto"`` = t_c / ``steps_per_contact``
(seed 3.1.4), the default output intervals, and checks dt and periodic widths.
"""

from __future__ import annotations

import math

import numpy as np

from fvdem.io.inputs import contact_scales
from fvdem.case.boundaries import parse_side, side_extent
from fvdem.particles.contact import check_section as check_contact

__all__ = ["MAX_CELL_ASPECT", "MAX_GAS_PRESSURE", "MAX_GAS_SPEED", "POSITION_PRECISION",
           "check_consistency", "check_gas_values", "check_mesh", "check_precision", "resolve"]

#: the coarsest float spacing of a coordinate in the domain, as a fraction of the smallest
#: grain's diameter, that a run accepts: contact overlaps are ~1e-3 d and one step moves a
#: grain ~1e-4 d, so coordinates far from 0 (``domain.origin = [1e12, 0]``: 1.2e-4 m steps,
#: 4 % of a 3 mm grain) would round every update
POSITION_PRECISION = 1e-9

#: the longest gas cell a run accepts, as its length over its width: the pressure solvers
#: stop converging on longer cells (benchmarks/sliver_cells.py, its table in
#: benchmarks/results/sliver_cells.md: every solver of both models converged at aspect
#: 300, SIMPLE's AMG with up to 258 of its 500 iterations; SIMPLE's AMG failed at 1000,
#: Darcy's at 3000, both band solves at 10000; the probe's ``fluid.cells = [1000000, 2]``,
#: aspect 1e6, ran 323 s and failed its first AMG solve)
MAX_CELL_ASPECT = 300.0

#: the fastest gas a boundary may give, m/s: both gas models are of a gas far below the
#: speed of sound (SIMPLE incompressible, Darcy isothermal), 343 m/s in air at 20 C; this is
#: Mach 2.9 in air, a number that is no inflow of any case but a typo or a unit slip
#: (``velocity = [0, 1e300]`` failed inside the first linear solve, exit 4; 1e5 m/s did
#: not converge)
MAX_GAS_SPEED = 1000.0
#: the largest boundary pressure, Pa: three times the pressure at the Earth's centre
#: (3.6e11 Pa); beyond it the gas's arithmetic (pressure squares, 1e300) overflows first
MAX_GAS_PRESSURE = 1e12


def check_consistency(secs, regions, f, problems):
    """Keys checked against each other; one line appended to ``problems`` per problem."""
    d, c, t = secs["domain"], secs["contact"], secs["time"]
    b = d.boundaries
    n0 = len(problems)
    specs = {s: parse_side(getattr(b, s), s, f"domain.boundaries.{s}", f, side_extent(d, s),
                           False, problems) for s in ("left", "right", "bottom", "top")}
    # fvdem.case.boundaries.SideSpec per side (the engine's patches); None after a problem
    b.specs = specs if len(problems) == n0 else None
    for a, z in (("left", "right"), ("bottom", "top")):
        if (getattr(b, a) == "periodic") != (getattr(b, z) == "periodic"):
            problems.append(f"{f}: 'domain.boundaries.{a}' and '.{z}' must both be "
                            "\"periodic\" or neither")
    for s in ("left", "right", "bottom"):
        if getattr(b, s) == "reinsert":
            problems.append(f"{f}: 'domain.boundaries.{s}' = \"reinsert\" is only allowed "
                            "at the top (seed 3.4: grains leave at the top, re-enter at the "
                            "bottom)")
    if b.top == "reinsert" and b.bottom == "periodic":
        problems.append(f"{f}: 'domain.boundaries.top' = \"reinsert\" needs a non-periodic bottom")
    if c.damping is not None and c.restitution is not None:
        problems.append(f"{f}: give either 'contact.damping' (kg/s) or 'contact.restitution' "
                        "(0 < e <= 1), not both")
    check_contact(c, t.integrator, f, problems)  # friction keys
    check_mesh(secs["fluid"], d, f, problems)  # sliver gas cells
    check_gas_values(secs["fluid"], d, f, problems)  # absurd but finite inflows
    from fvdem.particles.walls import check_walls
    if c.walls is not None:
        check_walls(c, b, f, problems, t.integrator)  # [contact.walls]
    if isinstance(t.dt, str) and t.dt != "auto":
        problems.append(f"{f}: 'time.dt' = {t.dt!r} is not allowed (allowed: \"auto\" or a "
                        "number > 0 in s)")
    elif not isinstance(t.dt, str) and not t.dt > 0:
        problems.append(f"{f}: 'time.dt' = {t.dt!r} is out of range: must be > 0 s or \"auto\"")
    p = secs["particles"]
    if isinstance(p.diameter, list) and (len(p.diameter) != 2 or p.diameter[0] > p.diameter[1]):
        problems.append(f"{f}: 'particles.diameter' = {p.diameter!r} must be a number or "
                        "[min, max] with min <= max, in m")
    if not regions and p.file is None:
        problems.append(f"{f}: no grains: give 'particles.file' (CSV) and/or "
                        "[[particles.region]] fills")
    x0, y0 = d.origin
    lx, ly = d.size
    for k, r in enumerate(regions):
        bx = r.box
        if not (bx[0] < bx[2] and bx[1] < bx[3]):
            problems.append(f"{f}: 'particles.region[{k}].box' = {bx!r} must be [x0, y0, x1, y1] "
                            "with x0 < x1 and y0 < y1, in m")
        elif bx[0] < x0 - 1e-12 or bx[2] > x0 + lx + 1e-12 or bx[1] < y0 - 1e-12 or \
                bx[3] > y0 + ly + 1e-12:
            problems.append(f"{f}: 'particles.region[{k}].box' = {bx!r} lies outside the domain "
                            f"[{x0:g}, {y0:g}, {x0 + lx:g}, {y0 + ly:g}] m")
        counted = r.fill in ("random", "pour")
        if counted and (r.count is None) == (r.fraction is None):
            problems.append(f"{f}: 'particles.region[{k}]': a {r.fill} fill needs exactly one "
                            "of 'count' (grains) or 'fraction' (area fraction, "
                            + ("0-0.52)" if r.fill == "random" else "0-0.91)"))
        if r.fill == "random" and r.fraction is not None and r.fraction > 0.55:
            problems.append(f"{f}: 'particles.region[{k}].fraction' = {r.fraction!r} is out of "
                            "range for fill = \"random\": must be > 0 and <= 0.55 (random "
                            "sequential addition jams at 0.547; measured: 0.53 for equal "
                            "discs); fill = \"pour\" settles dense beds (~0.8)")
        if counted and r.pitch is not None:
            problems.append(f"{f}: 'particles.region[{k}].pitch' applies to lattice fills "
                            f"(fill = \"square\" or \"hex\"), not to fill = \"{r.fill}\"")
        if not counted and (r.count is not None or r.fraction is not None):
            problems.append(f"{f}: 'particles.region[{k}]': 'count' and 'fraction' apply to "
                            f"fill = \"random\"; a {r.fill} lattice fills its box at 'pitch' (m)")


def check_mesh(fluid, domain, f, problems) -> None:
    """Refuse gas cells longer than :data:`MAX_CELL_ASPECT` times their width (one line
    naming 'fluid.cells', the cells' sizes, the limit and a mesh of square cells)."""
    cells = getattr(fluid, "cells", None)
    if fluid.model == "none" or not (isinstance(cells, (list, tuple)) and len(cells) == 2
                                     and all(isinstance(c, int) and c >= 1 for c in cells)):
        return
    (lx, ly), (nx, ny) = domain.size, cells
    dx, dy = lx / nx, ly / ny
    if not (math.isfinite(dx) and math.isfinite(dy) and dx > 0 and dy > 0):
        return
    aspect = max(dx / dy, dy / dx)
    if aspect > MAX_CELL_ASPECT * (1.0 + 1e-9):  # [300, 2] on a 1:2 box is 300.00000000000006
        n = nx * ny  # as many cells, square
        sx = max(2, round(math.sqrt(n * lx / ly)))
        sy = max(2, round(sx * ly / lx))
        problems.append(
            f"{f}: 'fluid.cells' = {list(cells)!r} makes gas cells of aspect ratio "
            f"{aspect:.3g} (dx = {dx:.3g} m, dy = {dy:.3g} m in 'domain.size' = "
            f"{list(domain.size)!r} m): at most {MAX_CELL_ASPECT:g}, because the gas's "
            "pressure solvers stop converging on longer cells (measured: SIMPLE's AMG "
            "failed at aspect 1000, Darcy's at 3000, the band solves at 10000; "
            "benchmarks/sliver_cells.py); choose "
            f"cells in proportion to the domain, e.g. fluid.cells = [{sx}, {sy}] (square)")


def _speed(patch, extent):
    """The largest gas speed a patch's value gives, m/s (a flux spread over its span)."""
    from fvdem.case.schedule import Schedule
    v = patch.value
    if isinstance(v, Schedule):
        if v.sine_args is not None:
            mean, amp, _ = v.sine_args
            peak = [abs(m) + abs(a) for m, a in zip(mean, amp)]
        else:
            peak = list(np.abs(v.values).max(axis=0))
    else:
        peak = [abs(x) for x in (v if isinstance(v, tuple) else (v,))]
    speed = math.hypot(*peak) if len(peak) == 2 else peak[0]
    if patch.kind == "flux":  # m^2/s over the patch's length (the whole side for a side)
        a, b = patch.span
        if not (math.isfinite(a) and math.isfinite(b)):
            a, b = extent
        speed /= max(b - a, 1e-300)
    return speed


def check_gas_values(fluid, domain, f, problems) -> None:
    """Refuse gas boundary values no gas model can run: speeds (velocity, wall_velocity,
    flux over its patch, a table's or sinusoid's peak) above :data:`MAX_GAS_SPEED` and
    pressures above :data:`MAX_GAS_PRESSURE` in magnitude (one line each, naming the key)."""
    if fluid.model == "none":
        return
    for side, spec in (getattr(fluid, "boundaries", None) or {}).items():
        whole = getattr(spec, "whole", True)
        for k, p in enumerate(getattr(spec, "patches", ())):
            if p.value is None:
                continue
            key = f"fluid.boundaries.{side}" + ("" if whole else f"[{k}]") + f".{p.kind}"
            if p.kind == "pressure":
                if abs(p.value) > MAX_GAS_PRESSURE:
                    problems.append(f"{f}: '{key}' = {p.value:g} Pa is out of range: at most "
                                    f"{MAX_GAS_PRESSURE:g} Pa in magnitude (three times the "
                                    "pressure at the Earth's centre; a typo or a unit slip?)")
                continue
            speed = _speed(p, side_extent(domain, side))
            if speed > MAX_GAS_SPEED:
                what = ("its flux over the patch's length gives" if p.kind == "flux"
                        else "gives")
                unit = "m^2/s" if p.kind == "flux" else "m/s"
                shown = p.value.describe() if hasattr(p.value, "describe") else (
                    f"{list(p.value)!r}" if isinstance(p.value, tuple) else f"{p.value:g}")
                problems.append(f"{f}: '{key}' = {shown} {unit} {what} a gas speed of "
                                f"{speed:.3g} m/s: at most {MAX_GAS_SPEED:g} m/s (the gas "
                                "models hold far below the speed of sound, 343 m/s in air; a "
                                "typo or a unit slip?)")


def check_precision(domain, radii, f, problems) -> None:
    """Refuse a domain so far from 0 that a float64 coordinate cannot resolve the grains:
    the spacing of doubles at the farthest corner (``numpy.spacing``) must be at most
    :data:`POSITION_PRECISION` of the smallest diameter (2e-14 m for 0.02 mm grains at
    origin 0; 4 mm grains are refused beyond ~2e4 m from 0)."""
    r = np.asarray(radii, dtype=float)
    if r.size == 0 or not np.all(np.isfinite(r)):
        return
    (x0, y0), (lx, ly) = domain.origin, domain.size
    far = max(abs(x0), abs(x0 + lx), abs(y0), abs(y0 + ly))
    if not math.isfinite(far):
        return
    ulp, d = float(np.spacing(far)), 2.0 * float(r.min())
    # the same box at origin 0 failing too means grains too small for any box, which are
    # refused as such (their mass); here only a far origin is what costs the precision
    at_zero = float(np.spacing(max(lx, ly)))
    if ulp > POSITION_PRECISION * d and at_zero <= POSITION_PRECISION * d:
        problems.append(
            f"{f}: 'domain.origin' = {list(domain.origin)!r} m puts the grains where a "
            f"coordinate is resolved only to {ulp:.3g} m, {ulp / d:.2g} of the smallest "
            f"diameter {d:.3g} m (at most {POSITION_PRECISION:g} keeps contacts and steps "
            "exact): shift the case towards 0 (domain.origin, the region boxes and the "
            "particles file together), e.g. domain.origin = [0.0, 0.0]")


def resolve(case, f, problems):
    """Fill derived defaults: depth, dt (auto), output intervals, contact time."""
    from fvdem.particles.contact import ContactLaw
    c, t, o, d = case.contact, case.time, case.output, case.domain
    init = case.initial
    if d.depth is None:
        d.depth = case.mean_diameter
    law = ContactLaw.from_section(c)
    free = ~init["fixed"]
    r = init["radius"][free] if free.any() else init["radius"]
    i_min = int(np.flatnonzero(free)[np.argmin(r)]) if free.any() else 0
    from fvdem.particles.insert import insert_radii  # [[particles.insert]]: grains to come
    ins = insert_radii(getattr(case, "inserts", ()), case.particles.diameter)
    if ins.size and (not free.any() or ins.min() < r.min()):
        r, i_min = ins, "inserted"
    m_min = float((4.0 / 3.0) * math.pi * r.min() ** 3 * case.particles.density)
    crit = contact_scales(law, m_min, float(r.min()), case, f, problems, i_min,
                          moving=bool(free.any() or ins.size))
    if crit is None:
        return
    case.critical = crit
    limit = crit["t_c"] / 10.0
    if t.dt == "auto":
        # t_c / steps_per_contact, shortened so that every interval given in [output] is a
        # whole number of steps; never from time.end (a run extended with a later end
        # then steps exactly as a run made straight to it)
        from fvdem.case.timing import auto_dt
        dt_max = crit["t_c"] / t.steps_per_contact
        given = {k: getattr(o, k) for k in ("interval", "series_interval",
                                            "checkpoint_interval") if getattr(o, k) is not None}
        dt_auto = auto_dt(dt_max, list(given.values()))
        if dt_auto < dt_max / 10.0:
            # dt = "auto" shrinks to divide every interval: a typo (1e-12 for 1e-2), or two
            # intervals with no common step near dt_max, would otherwise pass as a run of
            # billions of steps
            names = ", ".join(f"'output.{k}' = {v:g} s" for k, v in given.items())
            problems.append(f"{f}: {names}: dt = \"auto\" must divide every output interval "
                            f"and would be {dt_auto:.4g} s, more than tenfold below the step "
                            f"the contacts need (t_c/{t.steps_per_contact:g} = {dt_max:.4g} s); "
                            f"give intervals >= {dt_max / 10.0:.4g} s that are whole multiples "
                            "of a common step near it (e.g. multiples of one another), or set "
                            "'time.dt' explicitly")
        t.dt = dt_auto
    elif t.dt > limit and free.any():  # all grains fixed: no contact to resolve
        problems.append(f"{f}: 'time.dt' = {t.dt:g} s is above the contact-time limit "
                        f"t_c/10 = {limit:.4g} s (t_c = {crit['t_c']:.4g} s for k = "
                        f"{crit['k']:g} N/m and m* = {crit['m_eff']:.4g} kg); use dt <= "
                        f"{limit:.4g} s or dt = \"auto\"")
    else:  # a dt given: outputs come at most once a step, so an interval far below it is a
        # typo that fvdem check would count as billions of frames
        for key in ("interval", "series_interval", "checkpoint_interval"):
            iv = getattr(o, key)
            if iv is not None and iv < t.dt / 10.0:
                problems.append(f"{f}: 'output.{key}' = {iv:g} s is shorter than a tenth of "
                                f"'time.dt' = {t.dt:g} s (outputs come at most once a step); "
                                f"give an interval >= {t.dt:g} s")
    from fvdem.particles.engine import SKIN  # cells are (1 + SKIN) largest diameters wide
    dmax = 2.0 * float(np.concatenate([init["radius"], ins]).max())
    for a, length, what in (("left", d.size[0], "wide"), ("bottom", d.size[1], "tall")):
        if getattr(d.boundaries, a) == "periodic" and length < 3.0 * dmax * (1.0 + SKIN):
            problems.append(f"{f}: a periodic 'domain.boundaries.{a}' needs the domain at least "
                            f"three cell-list cells {what}: size >= {3 * dmax * (1 + SKIN):.4g} m "
                            f"for a largest diameter of {dmax:.4g} m, got {length:g} m")
    if t.end < t.dt:
        problems.append(f"{f}: 'time.end' = {t.end:g} s is shorter than one step dt = {t.dt:g} s")
    from fvdem.case.timing import default_intervals
    default_intervals(t, o)
