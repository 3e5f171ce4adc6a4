"""What ``fvdem check CASE`` prints: the case's scales, estimates and gas report.

:func:`check_report` gives the lines: the grains, the contact (seed eqs. 2.1-2.2: contact
time t_c = pi / omega_d of the stiffest, lightest pair and the restitution it implies;
with friction the tangential spring and dashpot and the rolling resistance, docs/dem.md
section 12), the step and its ratio to t_c (seed 3.1.4), the outputs, the run-time
estimate (:mod:`fvdem.tools.estimate`), memory and disk (:mod:`fvdem.case.sizing`), probes and stop
conditions, and the gas model's own report (Darcy: l0, P0, U0, tau, Pe, Fr, seed eqs.
2.17-2.18; SIMPLE: its scales).
"""

from __future__ import annotations

import math

__all__ = ["check_report", "coupling_lines", "fluidisation_lines", "friction_line"]


def check_report(case, full=False, reproducible=False) -> list[str]:
    """The lines ``fvdem check`` prints: contact time, dt, steps, estimates, gas scales.

    The gas model is built for its report only up to ``sizing.REPORT_CELLS`` cells
    unless ``full`` (so that check stays fast on large meshes). ``reproducible`` leaves
    out what depends on the machine or on the case directory's state (the timed run-time
    estimate, memory and disk, earlier outputs), so that the lines are the same
    everywhere: the samples in docs/ are made so (docs/generate.py).
    """
    from fvdem.run.activities.schedules import steps_of_interval
    from fvdem.models.base import get_model
    c = case.critical
    n = len(case.initial["radius"])
    nfree = int((~case.initial["fixed"]).sum())
    dt, o = case.time.dt, case.output
    steps = max(int(math.ceil(case.time.end / dt - 1e-9)), 1)
    n_out = max(int(round(case.time.end / o.interval)), 1)

    def every(interval):
        k = steps_of_interval(interval, dt)
        return (f"{interval:g} s ({k} step{'s' if k != 1 else ''})" if k
                else f"{interval:g} s (not whole steps)")
    lines = [
        f"case      {case.path} ({case.title or 'untitled'})",
        f"grains    {n} ({nfree} free, {n - nfree} fixed), mean diameter "
        f"{case.mean_diameter:.4g} m, density {case.particles.density:g} kg/m^3",
        *[f"sizes     {line}" for line in getattr(case, "sizes", ())],
        contact_line(case),
    ]
    specs = getattr(case.domain.boundaries, "specs", None) or {}
    for side, b in specs.items():
        if not b.whole or b.kind == "outlet":
            lines.append(f"grains    {side:<6} {b.describe()}")
    friction = friction_line(case)
    if friction:
        lines.append(friction)
    from fvdem.particles.walls import walls_line
    walls = walls_line(case)
    if walls:
        lines.append(walls)
    lines += [
        f"time      dt = {case.time.dt:.4g} s (t_c/dt = {c['t_c'] / case.time.dt:.3g}), "
        f"{steps} steps to t = {case.time.end:g} s, integrator {case.time.integrator}",
        f"output    {n_out + 1} VTK frames (sizes: "
        f"{'left out' if reproducible else 'the disk line below'}), VTK every "
        f"{every(o.interval)}, CSV series every {every(o.series_interval)}, "
        f"checkpoints every {every(o.checkpoint_interval)}, log every {o.log_interval:g} s "
        "of wall time",
    ]
    from fvdem.case import sizing
    if reproducible:
        lines.append("estimate  (run time, memory and disk: measured on this machine, left out "
                     "by --reproducible)")
    else:
        from fvdem.tools.estimate import estimate_lines
        lines += estimate_lines(case)  # run time, the gas included (measured on a few steps)
        lines += sizing.report_lines(case)
    from fvdem.io.casedir import existing_outputs
    if not reproducible and existing_outputs(case.path):
        from fvdem.run.activities.resume import continue_line, overwrite_command
        lines.append("outputs   this case holds an earlier run's outputs, so a plain `fvdem "
                     f"run` is refused: {continue_line(case)}; to start again: "
                     f"`{overwrite_command(case)}`")
    if case.probes or case.stops:
        lines.append(f"output    probes: {', '.join(p.name for p in case.probes) or 'none'}; "
                     f"stop conditions: {', '.join(s.kind for s in case.stops) or 'none'}")
    if case.fluid.model != "none":
        lines.append(f"fluid     model {case.fluid.model}, cells {case.fluid.cells}, "
                     f"gas step {case.time.dt * case.time.fluid_every:.4g} s")
        lines += coupling_lines(case)
        lines += patch_span_lines(case)
        ramp = getattr(case.fluid.options, "ramp_time", 0.0) or 0.0
        for side, b in case.fluid.boundaries.items():
            lines.append(f"fluid     {side:<6} {b.describe()}"
                         + (f" (ramped from 0 over {ramp:g} s)" if ramp > 0 and
                            b.kinds & {"velocity", "flux"} else ""))
        lines += fluidisation_lines(case)
        ncells = int(case.fluid.cells[0]) * int(case.fluid.cells[1])
        if ncells > sizing.REPORT_CELLS and not full:
            lines.append(f"fluid     the gas model's own report is skipped for {ncells} cells "
                         f"(above {sizing.REPORT_CELLS}, it builds the model); "
                         "`fvdem check --full` builds it")
            return lines
        from fvdem.particles.set import ParticleSet
        init = case.initial
        grains = ParticleSet(init["position"], init["velocity"], init["radius"],
                             case.particles.density, init["fixed"])
        model = get_model(case.fluid.model)(case, grains)
        lines += [f"fluid     {s}" for s in model.report()]
    return lines


#: area fraction of a settled random packing of discs (the bulk of fill = "pour" beds:
#: 0.78-0.83, docs/running.md "Filling", benchmarks/fill_limits.py)
SETTLED_AREA_FRACTION = 0.80

#: air as an ideal gas at 20 C: rho = p / (R T), for a Darcy case (its gas has no density)
R_AIR_T = 287.05 * 293.15


def bed_packing(case):
    """(2-D area fraction, 3-D void fraction) of the free grains' bounding box.

    The area of the free grains' discs over the box [min(x - r), max(x + r)] x
    [min(y - r), max(y + r)], mapped to 3-D by the case's ``fluid.void_mapping``
    (:func:`fvdem.coupling.mapping.void_fraction_3d`). None when there is no free grain.
    """
    import numpy as np

    from fvdem.coupling.mapping import void_fraction_3d
    init = case.initial
    free = ~init["fixed"]
    if not free.any():
        return None
    p, r = init["position"][free], init["radius"][free]
    lo, hi = (p - r[:, None]).min(axis=0), (p + r[:, None]).max(axis=0)
    phi2 = min(float(np.pi * (r * r).sum() / np.prod(hi - lo)), 1.0)
    eps3 = float(void_fraction_3d(1.0 - phi2, case.fluid.void_mapping, case.mean_diameter,
                                  case.domain.depth))
    return phi2, eps3


def _inflows(case):
    """[(side, superficial velocity into the domain m/s, how it was given, (lowest, highest)
    over the run or None)]: one row per velocity or flux side or patch; a time-varying value
    at t = 0 with its range over [0, time.end]; a flux over the width of the mesh faces
    its patch holds (the width the model spreads it on)."""
    out = []
    lx, ly = case.domain.size
    normal = {"bottom": (1, 1.0, lx), "top": (1, -1.0, lx), "left": (0, 1.0, ly),
              "right": (0, -1.0, ly)}
    for side, b in (case.fluid.boundaries or {}).items():
        if side not in normal:
            continue
        axis, sign, length = normal[side]
        patches = getattr(b, "patches", None) or [b]
        whole = len(patches) == 1
        covers = _patch_faces(case, side, patches)
        for k, p in enumerate(patches):
            kind = getattr(p, "kind", None)
            value = p.at(0.0) if hasattr(p, "at") else getattr(p, "value", None)
            span = getattr(p, "span", None)
            where = "" if whole or span is None else f" [{span[0]:g}, {span[1]:g}] m"
            varying = not isinstance(getattr(p, "value", None),
                                     (int, float, tuple, list, type(None)))
            width = length if whole or span is None else float(span[1] - span[0])
            if covers is not None and covers[k] is not None:
                width = covers[k][1] - covers[k][0]
            if kind == "velocity" and isinstance(value, (tuple, list)):
                def u_at(t, p=p, sign=sign, axis=axis):
                    return sign * float(p.at(t)[axis])
                what = f"{where} velocity = {[float(v) for v in value]} m/s"
            elif kind == "flux" and isinstance(value, (int, float)):
                def u_at(t, p=p, width=width):
                    return float(p.at(t)) / width
                what = f"{where} flux = {value:g} m^2/s over {width:g} m"
            else:
                continue
            u = u_at(0.0)
            band = _over_the_run(case, p, u_at) if varying else None
            if varying:
                what += " at t = 0 (it varies)"
            if u > 0 or (band is not None and band[1] > 0):
                out.append((side, u, what.lstrip(), band))
    return out


def _over_the_run(case, patch, u_at):
    """(lowest, highest) of a time-varying inflow over [0, time.end]: at the table's own
    times and on 2001 even samples (a sinusoid's extremes to 1e-6 of its amplitude)."""
    import numpy as np
    end = float(case.time.end)
    ts = np.linspace(0.0, end, 2001)
    times = getattr(patch.value, "times", None)
    if times is not None:
        ts = np.concatenate([ts, times[(times >= 0.0) & (times <= end)]])
    us = [u_at(float(t)) for t in ts]
    return min(us), max(us)


def _patch_faces(case, side, patches):
    """[(c0, c1) m along the side covered by the gas faces each patch holds, or None], or
    None for a whole side (grid.operators.faces.face_patches: a face belongs to the patch
    holding its centre)."""
    if len(patches) < 2 or getattr(patches[0], "span", None) is None:
        return None
    from fvdem.grid.operators.faces import face_patches
    ox, oy = case.domain.origin
    lx, ly = case.domain.size
    nx, ny = (int(c) for c in case.fluid.cells)
    n, s0, h = (ny, float(oy), ly / ny) if side in ("left", "right") else (nx, float(ox),
                                                                          lx / nx)
    owner = face_patches([p.span[1] for p in patches[:-1]], s0, h, n)
    out = []
    for k in range(len(patches)):
        on = (owner == k).nonzero()[0]
        out.append((s0 + h * on[0], s0 + h * (on[-1] + 1)) if on.size else None)
    return out


def patch_span_lines(case) -> list[str]:
    """``warning`` lines for gas patches whose span does not fall on the mesh's face edges:
    the model applies a patch on the faces whose centres it holds, so a velocity patch's
    flow is its velocity times the faces' width, not the span's."""
    out = []
    for side, b in (case.fluid.boundaries or {}).items():
        patches = getattr(b, "patches", None) or []
        covers = _patch_faces(case, side, patches)
        if covers is None:
            continue
        nfaces = int(case.fluid.cells[1 if side in ("left", "right") else 0])
        h = (case.domain.size[1 if side in ("left", "right") else 0]) / nfaces
        for k, (p, c) in enumerate(zip(patches, covers)):
            if c is None:
                continue
            a, z = (float(v) for v in p.span)
            if max(abs(c[0] - a), abs(c[1] - z)) <= 1e-6 * h:
                continue
            flow = ""
            if p.kind == "velocity":
                k_ax = 1 if side in ("bottom", "top") else 0
                un = abs(float(p.at(0.0)[k_ax]))
                flow = (f"; its inflow is {un:g} m/s x {c[1] - c[0]:.4g} m = "
                        f"{un * (c[1] - c[0]):.4g} m^2/s per unit depth, not x "
                        f"{z - a:.4g} m = {un * (z - a):.4g}")
            out.append(f"warning   fluid.boundaries.{side}[{k}].span = [{a:g}, {z:g}] m: the "
                       f"gas faces it holds ({h:.4g} m wide; a face belongs to the patch that "
                       f"holds its centre) cover [{c[0]:.6g}, {c[1]:.6g}] m{flow}: put the "
                       "span's ends on face edges or refine fluid.cells")
    return out


def fluidisation_lines(case) -> list[str]:
    """``fvdem check`` lines of a gas case: U_mf (Wen & Yu 1966; Ergun at the bed's void
    fraction; Darcy: Carman-Kozeny), the terminal velocity of the mean grain
    (Schiller-Naumann), and each inflow as a multiple of them; a pressure-driven case's
    pressure difference against the bed's weight per area (:mod:`fvdem.coupling.fluidisation`).
    """
    import numpy as np

    from fvdem.coupling import fluidisation as fz
    g = float(np.hypot(*case.domain.gravity))
    packing = bed_packing(case)
    if g == 0.0 or packing is None:
        return ["gas       no gravity or no free grain: no fluidisation velocities"]
    opts = case.fluid.options
    mu = float(opts.viscosity)
    darcy = case.fluid.model == "darcy"
    if darcy:
        rho_g = float(opts.background_pressure) / R_AIR_T
        gas = f"rho_g = {rho_g:.4g} kg/m^3 (air at 20 C and the background pressure)"
    else:
        rho_g = float(getattr(opts, "density", 1.205))
        gas = f"rho_g = {rho_g:.4g} kg/m^3"
    d, rho_s = case.mean_diameter, case.particles.density
    phi2, eps = packing
    if rho_s <= rho_g:
        return [f"gas       grains of {rho_s:g} kg/m^3 are not heavier than the gas ({gas}): "
                "no fluidisation velocities"]
    ar = fz.archimedes(d, rho_s, rho_g, mu, g)
    wy, re_wy = fz.umf_wen_yu(d, rho_s, rho_g, mu, g)
    er, re_er = fz.umf_ergun(d, eps, rho_s, rho_g, mu, g)
    ut, re_t = fz.terminal_velocity(d, rho_s, rho_g, mu, g)
    umf = {"Wen-Yu": wy, "Ergun": er}
    lines = [f"gas       mean grain d = {d:.4g} m, {rho_s:g} kg/m^3 in gas of {gas}, mu = "
             f"{mu:.4g} Pa s, g = {g:.4g} m/s^2: Ar = {ar:.4g}",
             f"gas       U_mf = {wy:.4g} m/s (Re_mf = {re_wy:.4g}; Wen & Yu 1966); Ergun at "
             f"the bed's void fraction {eps:.3f} (3-D, '{case.fluid.void_mapping}' mapping of "
             f"the free grains' area fraction {phi2:.3f} in their bounding box): U_mf = "
             f"{er:.4g} m/s (Re_mf = {re_er:.4g})"]
    if phi2 < SETTLED_AREA_FRACTION - 0.05:  # a loose fill: the bed will settle denser
        from fvdem.coupling.mapping import void_fraction_3d
        eps_s = float(void_fraction_3d(1.0 - SETTLED_AREA_FRACTION, case.fluid.void_mapping,
                                       d, case.domain.depth))
        us, _ = fz.umf_ergun(d, eps_s, rho_s, rho_g, mu, g)
        umf["Ergun, settled"] = us
        lines.append(f"gas       the initial fill is loose: settled to a random packing of area "
                     f"fraction {SETTLED_AREA_FRACTION:g} (void fraction {eps_s:.3f}), Ergun "
                     f"gives U_mf = {us:.4g} m/s")
    if darcy:
        ck, _ = fz.umf_carman_kozeny(d, eps, rho_s, rho_g, mu, g, opts.kozeny)
        umf["Carman-Kozeny"] = ck
        lines.append(f"gas       U_mf = {ck:.4g} m/s of the Darcy model's Carman-Kozeny drag "
                     f"(K = {opts.kozeny:g}, no inertia) at void fraction {eps:.3f}")
    lines.append(f"gas       terminal velocity of the mean grain U_t = {ut:.4g} m/s (Re_t = "
                 f"{re_t:.4g}; Schiller & Naumann 1933 drag)")
    for side, u, what, band in _inflows(case):
        mult = ", ".join(f"{u / v:.3g} U_mf ({k})" for k, v in umf.items())
        lines.append(f"gas       inflow {side} {what}: superficial U = {u:.4g} m/s = {mult}, "
                     f"{u / ut:.3g} U_t")
        if band is not None:
            lo, hi = band
            rng = ", ".join(f"{lo / v:.3g}-{hi / v:.3g} U_mf ({k})" for k, v in umf.items())
            lines.append(f"gas       inflow {side} over the run (0 to {case.time.end:g} s): "
                         f"superficial U from {lo:.4g} to {hi:.4g} m/s = {rng}, "
                         f"{lo / ut:.3g}-{hi / ut:.3g} U_t")
    b = case.fluid.boundaries or {}
    pressures = {s: getattr(v, "value", None) for s, v in b.items()
                 if getattr(v, "kind", None) == "pressure"}
    for lo_side, hi_side, axis in (("bottom", "top", 1), ("left", "right", 0)):
        if lo_side in pressures and hi_side in pressures:
            dp = float(pressures[lo_side]) - float(pressures[hi_side])
            gdir = -case.domain.gravity[axis] / g  # the part of gravity along the axis
            if gdir <= 0 or dp == 0:
                continue
            free = ~case.initial["fixed"]
            m = float((case.particles.density * 4.0 / 3.0 * np.pi
                       * case.initial["radius"][free] ** 3).sum())
            span = case.domain.size[1 - axis]
            w = m * (1.0 - rho_g / rho_s) * g * gdir / (span * case.domain.depth)
            lines.append(f"gas       pressure {lo_side} - {hi_side} = {dp:.4g} Pa = "
                         f"{dp / w:.3g} x the free grains' buoyant weight per area "
                         f"({w:.4g} Pa over {span:g} m x depth {case.domain.depth:.4g} m): "
                         "the bed lifts above 1")
    return lines


def contact_line(case) -> str:
    """The contact model and the contact time t_c of its stiffest, lightest pair."""
    c, k = case.critical, case.contact
    if k.model == "hertz":
        from fvdem.particles.contact import ContactLaw
        law = ContactLaw.from_section(k)
        return (f"contact   hertz E = {k.youngs_modulus:.4g} Pa, nu = {k.poisson_ratio:g} "
                f"(E* = {law.estar:.4g} Pa), lightest pair m* = {c['m_eff']:.4g} kg at "
                f"{c['impact_velocity']:g} m/s ('contact.impact_velocity'): t_c = "
                f"{c['t_c']:.4g} s (elastic {c['t_c_elastic']:.4g} s, t_c ~ v^-1/5), "
                f"restitution e = {c['restitution']:.4g} (Tsuji alpha = {law.c_zeta:.4g})")
    return (f"contact   k = {k.stiffness:g} N/m, stiffest lightest pair m* = "
            f"{c['m_eff']:.4g} kg: t_c = {c['t_c']:.4g} s, zeta = {c['zeta']:.4g}, "
            f"restitution e = {c['restitution']:.4g}")


def friction_line(case) -> str | None:
    """The friction parameters of the case's contact law, or None when frictionless.

    k_t (N/m) and k_t / k; the tangential dashpot eta_t (kg/s, or its ratio to each
    pair's normal eta) with its value for the stiffest, lightest pair of the contact
    line and the damping ratio zeta_t = eta_t / (2 sqrt(k_t m_t)), m_t = (2/7) m* (the
    tangential effective mass of spheres); the rolling resistance mu_r.
    """
    from fvdem.particles.contact import ContactLaw
    law = ContactLaw.from_section(case.contact)
    if not law.frictional:
        return None
    c = case.critical
    m_eff, k = c["m_eff"], c["k"]
    # hertz: Tsuji's eta_n = alpha sqrt(m* k_h) delta^(1/4) = alpha sqrt(m* k / 1.5) at the
    # largest overlap, k the tangent stiffness there
    eta_n = law.eta + law.c_zeta * math.sqrt(k * m_eff / (1.5 if law.hertz else 1.0))
    eta_t = law.eta_t_abs + law.eta_t_ratio * eta_n
    kt = law.kt_ratio * k  # hertz: Mindlin's k_t / k_n at the impact's largest overlap
    zeta_t = eta_t / (2.0 * math.sqrt(kt * 2.0 / 7.0 * m_eff))
    how = (f"{law.eta_t_abs:g} kg/s" if law.eta_t_ratio == 0.0
           else f"{law.eta_t_ratio:.4g} x eta")
    roll = f"rolling mu_r = {law.mu_roll:g}" if law.mu_roll > 0 else "no rolling resistance"
    ktext = (f"k_t = 8 G* sqrt(R* delta) (Mindlin, k_t/k_n = {law.kt_ratio:.4g})" if law.hertz
             else f"k_t = {law.kt:.4g} N/m (k_t/k = {law.kt_ratio:.4g})")
    return (f"friction  mu = {law.mu:g}, {ktext}, "
            f"eta_t = {how} ({eta_t:.4g} kg/s for that pair, zeta_t = {zeta_t:.4g}), {roll}"
            + ("; the tangential spring sets t_c" if c.get("tangential") else ""))


#: cells (in mean grain diameters) below which the seed's cell void fraction is refused a
#: clean bill (docs/coupling.md: a lone grain gets 0.015-2.1 of its drag on 1-4 d cells,
#: a bed's permeability by 2.1x between 2 d and 1.25 d cells, 9.3x at 0.8 d)
CELL_COUPLING_MIN = 2.0
#: 2-D solid fraction of a gas cell above which slip = "undisturbed" is refused a clean bill
DENSE_FOR_UNDISTURBED = 0.1
#: self-induced slowdown over the slip, lambda, above which slip = "undisturbed" is refused a
#: clean bill, inviscid and viscous gas (docs/coupling.md, "Range": the inviscid estimate is
#: linear below 1/2; the viscous one's errors grow as 1 / (1 - lambda): a lone grain gets
#: its drag within 1 % at lambda ~ 0.55 (Re 0.3, 6 d kernel) and 1.15 of it at ~0.9)
LAMBDA_MAX = {False: 0.5, True: 0.6}


def coupling_lines(case) -> list[str]:
    """``warning`` lines when the SIMPLE gas cells are outside the range the chosen
    coupling (``[fluid.simple.coupling]``) holds for (docs/coupling.md, "Range")."""
    if case.fluid.model != "simple" or case.fluid.options is None:
        return []
    c = case.fluid.options.coupling
    d = float(case.mean_diameter)
    h = min(case.domain.size[0] / case.fluid.cells[0], case.domain.size[1] / case.fluid.cells[1])
    if c.void_fraction == "cell":
        if h < CELL_COUPLING_MIN * d * (1 - 1e-9):
            return [f"warning   gas cells of {h / d:.3g} grain diameters with the seed's cell "
                    "void fraction (fluid.simple.coupling.void_fraction = \"cell\"): the gas "
                    "force on a grain depends on the cell size below "
                    f"{CELL_COUPLING_MIN:g} d (a lone grain gets 0.015-2.1 of its drag on "
                    "1-4 d cells at Re 0.1-500, the gas channels round grains that fill "
                    "their cells; docs/coupling.md); "
                    "void_fraction = \"smoothed\" holds on cells of 1-4 d"]
        return []
    from fvdem.models.simple.options import DEFAULT_WIDTH
    width = c.width if c.width is not None else DEFAULT_WIDTH * d
    sigma = width / math.sqrt(2.0)
    out = []
    h = max(case.domain.size[0] / case.fluid.cells[0], case.domain.size[1] / case.fluid.cells[1])
    if h > sigma * (1 + 1e-9):
        out.append(f"warning   gas cells of {h:.4g} m are wider than the smoothing kernel "
                   f"(sigma = width / sqrt 2 = {sigma:.4g} m): the kernel is then resolved "
                   "by less than one cell and the force depends on the grain's place in its "
                   "cell again; keep cells <= sigma (docs/coupling.md) or widen "
                   "fluid.simple.coupling.width")
    lx, ly = case.domain.size
    if c.slip == "undisturbed":
        dense = _densest_cell(case, width)
        if dense >= DENSE_FOR_UNDISTURBED:
            out.append(f"warning   fluid.simple.coupling.slip = \"undisturbed\" with a packing "
                       f"of 2-D solid fraction {dense:.2f} (smoothed) at the start: the "
                       "self-induced slip correction is for dilute grains (in a bed the "
                       "closure's slip is the mean one; measured: at 0.14 it halves a bed's "
                       "permeability, docs/coupling.md); use slip = \"cell\" for beds")
        out += _self_induced_lines(case, sigma)
    if 2.0 * 3.0 * sigma > min(lx, ly):
        out.append(f"warning   the smoothing kernel (3 sigma = {3 * sigma:.4g} m each side) "
                   f"spans the whole {min(lx, ly):.4g} m of the box: the deposit is clipped "
                   "at the sides (conserved, but no longer of fixed width)")
    return out


def self_induced_lambda(case, sigma, slip, axis):
    """``lambda = du / s`` of a lone grain at rest in a gas of slip ``slip`` (m/s) along
    ``axis`` (0: x, 1: y) on the case's kernel (``sigma``, m) and cells: the inviscid
    estimate k / (2 sqrt(2 pi) rho s S D) (1 - sqrt(2 pi) S / L), times the viscous factor
    tau(R) for the viscous gas (:mod:`fvdem.coupling.selfinduced`)."""
    import numpy as np

    from fvdem.coupling import drag, selfinduced
    o = case.fluid.options
    d, depth = float(case.mean_diameter), float(case.domain.depth)
    lx, ly = map(float, case.domain.size)
    h = (ly / case.fluid.cells[1], lx / case.fluid.cells[0])[axis]   # across the slip
    length = (ly, lx)[axis]
    k = float(np.asarray(drag.get_closure(o.drag)(np.array([1.0]), np.array([slip]), d,
                                                  o.viscosity, o.density)).ravel()[0]) \
        * np.pi * d**3 / 6
    S = math.sqrt(2.0 * (sigma**2 + h * h / 6.0) + h * h / 6.0)
    lam = k / (2.0 * math.sqrt(2.0 * math.pi) * o.density * slip * S * depth) * max(
        1.0 - math.sqrt(2.0 * math.pi) * S / length, 0.0)
    if getattr(o, "viscous", False):
        lam *= float(selfinduced.viscous_factor(o.density * slip * S / o.viscosity, S,
                                                length)[0])
    return lam


def _self_induced_lines(case, sigma) -> list[str]:
    """A warning where the inflow's slip puts a grain at rest outside the undisturbed-slip
    estimate's range (lambda > LAMBDA_MAX of the gas)."""
    o = case.fluid.options
    d = float(case.mean_diameter)
    for side, u, what, _ in _inflows(case):
        if u <= 0:
            continue
        lam = self_induced_lambda(case, sigma, u, 1 if side in ("bottom", "top") else 0)
        viscous = bool(getattr(o, "viscous", False))
        if lam > LAMBDA_MAX[viscous]:
            re = o.density * u * d / o.viscosity
            gas = "viscous" if viscous else "inviscid"
            return [f"warning   fluid.simple.coupling.slip = \"undisturbed\": a grain at rest "
                    f"in the {side} inflow ({what}, Re = {re:.3g}) slows the {gas} gas in its "
                    f"kernel by lambda = {lam:.2f} of the slip (> {LAMBDA_MAX[viscous]:g}): the "
                    "self-induced estimate is outside its range there (docs/coupling.md, "
                    "\"Range\"); widen fluid.simple.coupling.width (lambda falls with it)"]
    return []


def _densest_cell(case, width) -> float:
    """Largest 2-D solid (area) fraction of a gas cell with the case's initial grains,
    deposited with the smoothing kernel of bandwidth ``width`` (m): the packing's own
    fraction at the kernel's scale, not the cells'."""
    import numpy as np

    from fvdem.coupling.smoothing import KernelDeposition
    from fvdem.grid.mesh import StaggeredGrid
    init = case.initial
    if len(init["radius"]) == 0:
        return 0.0
    origin = tuple(getattr(case.domain, "origin", (0.0, 0.0)) or (0.0, 0.0))
    g = StaggeredGrid(int(case.fluid.cells[0]), int(case.fluid.cells[1]),
                      float(case.domain.size[0]), float(case.domain.size[1]), origin)
    _, cells, areas = KernelDeposition(g, width).overlaps(init["position"], init["radius"])
    return float(np.bincount(cells, weights=areas, minlength=g.ncells).max() / g.cell_area)
