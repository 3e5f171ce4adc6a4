"""The same drive for both models (docs/studies/dispersion.md, "Scales: the same drive").

The scales study's SIMPLE runs hold an inflow (the flow that Darcy's pressure difference
drives through the fixed medium alone), its Darcy runs hold the pressure difference. The
run ``simple-matched-dp`` (``fvdem_studies.dispersion.scales.RUNS``) drives SIMPLE as
Darcy is driven: the case's Darcy pressures on the bottom and the top (in P0, so the same
pressure difference in Pa as the Darcy run at the same scale: P0 = rho_p l0 g / Pe, seed
eq. 2.18). :func:`darcy_drive` gives that difference, :func:`pressure_sides` the
overrides, :func:`fixed_medium_flow` the flow that a pressure difference drives through
the fixed medium alone under either model (what each model's medium lets through before
any mobile grain is in the way).
"""

from __future__ import annotations


def darcy_drive(case_dir, diameter=None) -> dict:
    """The case's Darcy drive at grain ``diameter`` (m; None: the case's): the bottom and
    top pressures of its ``[fluid.boundaries]`` (P0), their difference ``dp_P0``, P0 of
    that scale (``P0_Pa``, :func:`fvdem_studies.dispersion.scales.scales`) and ``dp_Pa``."""
    from fvdem_studies.dispersion import _raw
    from fvdem_studies.dispersion.scales import scales
    b = _raw(case_dir)["fluid"]["boundaries"]
    lo, hi = float(b["bottom"]["pressure"]), float(b["top"]["pressure"])
    p0 = scales(case_dir, diameter)["P0"]
    return {"bottom_P0": lo, "top_P0": hi, "dp_P0": lo - hi, "P0_Pa": p0,
            "dp_Pa": (lo - hi) * p0}


def pressure_sides(case_dir) -> dict:
    """Overrides that drive SIMPLE as Darcy is driven: the case's Darcy pressures on the
    bottom and the top (P0) in place of the inflow velocity."""
    dr = darcy_drive(case_dir)
    return {"fluid.boundaries.bottom": {"pressure": dr["bottom_P0"]},
            "fluid.boundaries.top": {"pressure": dr["top_P0"]}}


def fixed_medium_flow(case_dir, overrides=None, steps=60, step_tau=0.2) -> float:
    """The superficial gas velocity (U0 of the run's scale) through mid-height of the case
    with its fixed grains only, under ``overrides`` (the model, the scale, the sides):
    Darcy's steady solve, or ``steps`` SIMPLE gas steps of ``step_tau`` tau (the ramp
    included) from rest."""
    import fvdem
    from fvdem.analysis.flux import section_flux
    from fvdem_studies.dispersion import _raw
    regions = [r for r in _raw(case_dir)["particles"].get("region", [])
               if r.get("fixed", False)]
    case = fvdem.load_case(case_dir, {**(overrides or {}), "particles.region": regions})
    sim = fvdem.Simulation(case, write=False)
    tau = case.scales["tau"]
    if case.fluid.model == "darcy":
        sim.fluid.solve_steady(sim.particles)
    else:
        for k in range(steps):
            sim.fluid.advance(sim.particles, step_tau * tau, k * step_tau * tau)
    g = sim.fluid.grid
    return float(section_flux(sim, g.origin[1] + 0.5 * g.ly) / g.lx / case.scales["U0"])


#: the fixed-medium comparison: label -> (model, extra overrides)
MEDIUM = {"Darcy": ("darcy", {}),
          "SIMPLE cell / cell": ("simple", {}),
          "SIMPLE smoothed / undisturbed": ("simple", {
              "fluid.simple.coupling.void_fraction": "smoothed",
              "fluid.simple.coupling.slip": "undisturbed"}),
          "SIMPLE smoothed / cell": ("simple", {
              "fluid.simple.coupling.void_fraction": "smoothed"}),
          "SIMPLE smoothed / undisturbed, viscous": ("simple", {
              "fluid.simple.coupling.void_fraction": "smoothed",
              "fluid.simple.coupling.slip": "undisturbed", "fluid.simple.viscous": True})}


def medium_flows(case_dir, diameter) -> dict:
    """{label: flow (U0)} of :data:`MEDIUM`: the fixed medium alone at grain ``diameter``
    under the case's Darcy pressure difference (:func:`pressure_sides`), every model."""
    from fvdem_studies.dispersion.scales import scale_overrides
    ov = {**scale_overrides(case_dir, diameter), **pressure_sides(case_dir)}
    return {label: fixed_medium_flow(case_dir, {**ov, "fluid.model": model, **extra})
            for label, (model, extra) in MEDIUM.items()}


def floor_layer(run_dir, height_d=2.0) -> dict:
    """The free grains on the floor at a run's last output: how many have their centre
    within ``height_d`` grain diameters of the bottom, and their mean vertical gas force
    over their weight (``force_over_weight``; all the free grains': ``all_free``)."""
    import numpy as np

    import fvdem
    r = fvdem.read(run_dir)
    case = fvdem.load_case(run_dir)
    p = r.particles(-1)
    free = ~np.asarray(p["fixed"], bool)
    rad = np.asarray(p["radius"], float)
    y = np.asarray(p["position"], float)[:, 1] - case.domain.origin[1]
    fw = np.asarray(p["fluid_force"], float)[:, 1] / (
        4.0 / 3.0 * np.pi * rad**3 * case.particles.density * 9.81)
    low = free & (y < height_d * float(case.mean_diameter))
    return {"time_s": float(r.times[-1]), "on_floor": int(low.sum()),
            "force_over_weight": float(fw[low].mean()) if low.any() else float("nan"),
            "all_free": float(fw[free].mean())}


def print_floor(case_dir, names, totals):
    """Print :func:`floor_layer` of the runs ``names`` x ``totals`` found under
    ``case_dir/sweep`` (``scales-<name>-<total>``)."""
    from pathlib import Path
    for name in names:
        for total in totals:
            run = Path(case_dir) / "sweep" / f"scales-{name}-{total}"
            if (run / "case.resolved.toml").exists():
                f = floor_layer(run)
                print(f"{name:26s} {total}: at {1e3 * f['time_s']:.3g} ms {f['on_floor']} "
                      f"free grains within 2 d of the floor, F/W "
                      f"{f['force_over_weight']:.3g} (all free grains {f['all_free']:.3g})")
