"""The dispersion study at the seed's own scales and at one matched scale (issue 18 item 7).

The seed ran each model at its source paper's scale: Darcy with grains of radius
l0 = 20.9 um (seed eq. 2.17), SIMPLE with grains of 4 mm (seed 2.2.2), and found that
the two "follow each other quite closely" (seed 6, Figs 6.5-6.10). cases/dispersion is in
the seed's Darcy units (lengths l0, times tau, velocities U0), where the grain radius is
``l0 = (81 K^2 mu^2 Fr / (rho_p^2 g))^(1/3)``: a case at another grain size is the same
case with ``fluid.darcy.fr = (l0 / l0(Fr=1))^3`` (every length stays the same number of
l0 and of grain diameters). :func:`scale_overrides` gives those overrides (and the ramps,
end time and outputs in the new tau), :data:`RUNS` the study's runs:

* ``darcy-seed``: Darcy at 42 um (the case as it is);
* ``simple-seed``: SIMPLE at 4 mm with the seed's coupling (cell void fraction, cell
  slip) and an inflow that gives a lone grain the same drag over its weight (closure at
  the inflow velocity, eps = 1: Schiller-Naumann) as the case's inflow gives a 42 um
  grain (:func:`similar_inflow`; the seed does not give its drive);
* ``darcy-matched``, ``simple-matched-cell``, ``simple-matched``: both models at
  d = 100 um (grain Reynolds number ~2 at the inflow: the regime where docs/coupling.md's
  dilute recipe, ``void_fraction = "smoothed"``, ``slip = "undisturbed"``, holds), SIMPLE
  before (cell, cell) and after (smoothed, undisturbed), at the case's flow mapping
  (the Darcy flow through the fixed medium in U0, scale-free);
* ``simple-matched-bed``: the same with docs/coupling.md's bed recipe (smoothed, cell
  slip): the undisturbed slip is for the dilute mobile grains, not for the clusters.
* ``simple-matched-dp``, ``simple-matched-bed-dp``, ``simple-matched-dp-viscous``: SIMPLE
  at 100 um driven as Darcy is, the case's Darcy pressures on the bottom and the top
  (0.008 P0 = 52.97 Pa; :mod:`fvdem_studies.dispersion.same_drive`), with the dilute
  recipe, the bed recipe and the dilute recipe with the viscous gas; ``darcy-matched-q``:
  Darcy driven as SIMPLE is (the inflow 4.1572 U0).

``python -m fvdem_studies.dispersion.scales cases/dispersion [--totals 2010]`` runs them as
one sweep (``CASE/sweep/scales-<run>-<total>/``) and writes ``dispersion_scales.csv``,
``dispersion_scales_profiles.csv`` and ``dispersion_scales_<total>.png`` under
docs/studies/figures/ (docs/studies/dispersion.md, "Scales").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fvdem_studies.dispersion.same_drive import darcy_drive, fixed_medium_flow, pressure_sides  # noqa: F401
from fvdem_studies import checkout_root
from fvdem_studies.dispersion.scales_table import (PAIRS, _drive, committed,  # noqa: F401
                                                   figure, merged, shape_gap, table)

#: grain diameter of the matched scale, m (grain Reynolds number ~2 at the inflow)
MATCHED_D = 1.0e-4
#: the seed's SIMPLE grains (seed 2.2.2), m
SIMPLE_D = 4.0e-3
#: the seed's SIMPLE contact stiffness, N/m (seed 2.2.2, after Tsuji et al. 1993): at 4 mm
#: the case's 1000 m g / l0 (444 N/m) lets grains thrown at the clusters at m/s overlap
#: by half a radius
SIMPLE_STIFFNESS = 6400.0
#: the smoothed coupling's dilute recipe (docs/coupling.md)
SMOOTHED = {"fluid.simple.coupling.void_fraction": "smoothed",
            "fluid.simple.coupling.slip": "undisturbed"}
#: name -> (model, grain diameter (None: the case's), extra overrides)
RUNS = {"darcy-seed": ("darcy", None, {}),
        "simple-seed": ("simple", SIMPLE_D, {}),
        "darcy-matched": ("darcy", MATCHED_D, {}),
        "simple-matched-cell": ("simple", MATCHED_D, {}),
        "simple-matched": ("simple", MATCHED_D, SMOOTHED),
        "simple-matched-bed": ("simple", MATCHED_D, {**SMOOTHED,
                                                     "fluid.simple.coupling.slip": "cell"}),
        "simple-matched-dp": ("simple", MATCHED_D, {**SMOOTHED, "drive": "pressure"}),
        "simple-matched-bed-dp": ("simple", MATCHED_D, {**SMOOTHED, "drive": "pressure",
                                                        "fluid.simple.coupling.slip": "cell"}),
        "simple-matched-dp-viscous": ("simple", MATCHED_D, {**SMOOTHED, "drive": "pressure",
                                                            "fluid.simple.viscous": True}),
        "darcy-matched-q": ("darcy", MATCHED_D, {"drive": "inflow"})}
RAMP_TAU, END_TAU, OUTPUT_TAU, CHECKPOINT_TAU = 2.0, 600.0, 2.0, 10.0


def scales(case_dir, diameter=None) -> dict:
    """The case's Darcy scales (l0, U0, tau, P0) at grain ``diameter`` (m; None: the case's),
    and the Froude number ``fr`` that gives them."""
    from fvdem.schema.units import darcy_scales
    from fvdem_studies.dispersion import _raw, seed_scales
    base = seed_scales(case_dir)
    d_case = float(_raw(case_dir)["particles"]["diameter"]) * base["l0"]
    dc = _raw(case_dir)["fluid"]["darcy"]
    fr = float(dc.get("fr", 1.0)) * (1.0 if diameter is None else (diameter / d_case) ** 3)
    sc = darcy_scales(dc["pe"], fr, dc.get("viscosity", 1.8e-5),
                      _raw(case_dir)["particles"]["density"], kozeny=dc.get("kozeny", 5.0))
    return {**sc, "fr": fr, "d": d_case * (sc["l0"] / base["l0"])}


def lone_grain_lift(velocity, d, rho_p, mu=1.8e-5, rho=1.205, g=9.81, closure="ergun-wen-yu"):
    """The drag closure's force on a lone grain (eps = 1) at slip ``velocity`` over its
    weight (for the built-in closures: Schiller-Naumann, C_D = 0.43 above Re = 1000)."""
    from fvdem.coupling.drag import get_closure
    gam = get_closure(closure)(np.array([1.0]), np.array([float(velocity)]), float(d),
                              mu, rho)
    return float(gam[0]) * velocity / (rho_p * g)


def similar_inflow(case_dir, velocity_case, diameter) -> float:
    """The inflow (case units, U0 at ``diameter``) that gives a lone grain of ``diameter``
    the same :func:`lone_grain_lift` as ``velocity_case`` (U0 of the case) gives the
    case's grain."""
    from fvdem_studies.dispersion import _raw
    rho_p = float(_raw(case_dir)["particles"]["density"])
    s0, s1 = scales(case_dir), scales(case_dir, diameter)
    target = lone_grain_lift(velocity_case * s0["U0"], s0["d"], rho_p)
    lo, hi = 1e-6, 1e3
    for _ in range(200):  # the lift grows with the slip: bisection in log
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if lone_grain_lift(mid, s1["d"], rho_p) < target else (lo, mid)
    return float(np.sqrt(lo * hi)) / s1["U0"]


def seed_stiffness(case_dir, diameter, stiffness=SIMPLE_STIFFNESS) -> float:
    """The seed's SIMPLE contact stiffness (N/m) in the case's units (m g / l0) at grain
    ``diameter``."""
    from fvdem_studies.dispersion import _raw
    sc = scales(case_dir, diameter)
    m = np.pi / 6.0 * diameter**3 * float(_raw(case_dir)["particles"]["density"])
    return float(stiffness / (m * 9.81 / sc["l0"]))


def scale_overrides(case_dir, diameter=None, slower=1.0) -> dict:
    """Overrides that put the case at grain ``diameter`` (m): ``fluid.darcy.fr`` and the
    ramps (s: 2 tau of the new scale); {} for the case's own diameter. ``slower``: the
    case's inflow over this run's, in U0 (the run's gas is that much slower in U0): the
    ramp, the end (600 tau) and the outputs (every 2 tau, checkpoints every 10 tau) are
    stretched by it, so that they stay the same in flow-through times."""
    if diameter is None:
        return {}
    sc = scales(case_dir, diameter)
    ov = {"fluid.darcy.fr": sc["fr"], "fluid.darcy.ramp_time": RAMP_TAU * slower * sc["tau"],
          "fluid.simple.ramp_time": RAMP_TAU * slower * sc["tau"]}
    if slower != 1.0:
        ov.update({"time.end": END_TAU * slower, "output.interval": OUTPUT_TAU * slower,
                   "output.checkpoint_interval": CHECKPOINT_TAU * slower})
    return ov


def sweep_runs(case_dir, totals=(2010,), names=tuple(RUNS), overrides=None) -> dict:
    """``{"scales-<name>-<total>": overrides}`` of the study (module docstring)."""
    from fvdem_studies.dispersion import sweep_runs as base_runs
    base = base_runs(case_dir, totals, ("darcy", "simple"), overrides)
    u_case = next(ov["fluid.boundaries.bottom"]["velocity"][1] for n, ov in base.items()
                  if n.startswith("simple-"))
    out = {}
    for name in names:
        model, d, extra = RUNS[name]
        ov = scale_overrides(case_dir, d)
        if model == "simple" and d == SIMPLE_D:
            u = similar_inflow(case_dir, u_case, d)
            ov = {**scale_overrides(case_dir, d, u_case / u),
                  "fluid.boundaries.bottom": {"velocity": [0.0, u]},
                  "contact.stiffness": seed_stiffness(case_dir, d)}
        extra = dict(extra)
        how = extra.pop("drive", None)
        if how == "pressure":
            extra.update(pressure_sides(case_dir))
        elif how == "inflow":     # Darcy driven as SIMPLE is: the mapped inflow
            extra["fluid.boundaries.bottom"] = {"velocity": [0.0, u_case]}
        for total in totals:
            out[f"scales-{name}-{total}"] = {**base[f"{model}-{total}"], **ov, **extra}
    return out


def drive(run_dir):
    """Means over the second half of a run: of its probes ``dp`` (Pa, bottom - top at
    mid-width) and ``flux_mid`` over the width (m/s, through mid-height), and over its
    outputs of the vertical gas force on the mobile grains over their weight."""
    import fvdem
    r = fvdem.read(run_dir)
    case = fvdem.load_case(run_dir)
    pr = r.series("probes")
    t = np.asarray(pr["time"], float)
    late = t >= 0.5 * t[-1]
    lx = case.domain.size[0]
    times = np.asarray(r.times, float)
    lift = []
    for k in np.flatnonzero(times >= 0.5 * times[-1]):
        p = r.particles(int(k))
        free = ~np.asarray(p["fixed"], bool)
        w = np.sum(4.0 / 3.0 * np.pi * np.asarray(p["radius"])[free] ** 3) * \
            case.particles.density * 9.81
        lift.append(float(np.asarray(p["fluid_force"])[free, 1].sum() / w))
    return {"dp_Pa": float(np.mean(np.asarray(pr["dp"], float)[late])),
            "flux_m_s": float(np.mean(np.asarray(pr["flux_mid"], float)[late])) / lx,
            "force_over_weight": float(np.mean(lift))}


def study(case_dir, totals=(2010,), names=tuple(RUNS), out=None, overrides=None, workers=1,
          progress=True):
    """Run :func:`sweep_runs` as one sweep, measure every run
    (:func:`fvdem_studies.dispersion.measure`) and write the table, the profiles and one
    figure per total under ``out`` (default docs/studies/figures). The rows of runs not
    run here are kept (:func:`merged`); a run that fails is a row with its ``status`` (the
    error), measured up to its last output."""
    import re

    from fvdem.tools.sweep import run_sweep
    from fvdem_studies.dispersion import measure
    from fvdem_studies.runs import write_table
    case_dir = Path(case_dir)
    out = Path(out) if out is not None else checkout_root() / "docs" / \
        "studies" / "figures"
    runs = sweep_runs(case_dir, totals, names, overrides)
    table = run_sweep(case_dir, runs=runs, overrides=overrides, workers=workers,
                      progress=progress)
    wall = dict(zip(table["run"], table["wall_s"]))
    status = {r: ("done" if st == "done" else f"failed: {e}")
              for r, st, e in zip(table["run"], table["status"], table["error"])}
    res, rows, prof = {}, [], []
    for run, ov in runs.items():
        name, total = run[len("scales-"):].rsplit("-", 1)
        m = measure(case_dir / "sweep" / run)
        res[(name, int(total))] = m
        d = scales(case_dir, RUNS[name][1])
        u_in = ov.get("fluid.boundaries.bottom", {}).get("velocity", [0, np.nan])[1]
        rows.append({"run": name, "total": int(total), "d_m": d["d"], "fr": d["fr"],
                     "inflow_U0": u_in, "inflow_m_s": u_in * d["U0"],
                     "coupling": ov.get("fluid.simple.coupling.void_fraction", "cell")
                     if RUNS[name][0] == "simple" else "",
                     "slip": ov.get("fluid.simple.coupling.slip", "cell")
                     if RUNS[name][0] == "simple" else "",
                     **m["summary"], **(dr := drive(case_dir / "sweep" / run)),
                     "flux_U0": dr["flux_m_s"] / d["U0"], "wall_s": wall[run],
                     "dp_imposed_Pa": imposed_dp(case_dir, name), "status": status[run]})
        if status[run] != "done":     # the time it failed at, from the error
            t = re.search(r"t = ([-+.0-9eE]+) s", status[run])
            rows[-1]["t_end"] = float(t.group(1)) if t else float("nan")
            rows[-1]["t_end_tau"] = rows[-1]["t_end"] / d["tau"]
        prof += [{"run": name, "total": int(total), **r} for r in m["profile"]]
    all_rows, all_prof = committed(out)
    all_rows = merged(all_rows, rows, tuple(RUNS))
    for r in all_rows:      # rows written before the column: the imposed dp from the runs
        if r.get("dp_imposed_Pa") in (None, ""):
            r["dp_imposed_Pa"] = imposed_dp(case_dir, r["run"])
        r.setdefault("status", "done")
    all_prof = merged(all_prof, prof, tuple(RUNS))
    paths = [write_table(out / "dispersion_scales.csv", all_rows, list(rows[0])),
             write_table(out / "dispersion_scales_profiles.csv", all_prof, list(prof[0]))]
    paths += [figure(all_rows, all_prof, total, out / f"dispersion_scales_{total}.png")
              for total in sorted({int(float(r["total"])) for r in all_rows})]
    return {"runs": res, "table": rows, "paths": paths}


def imposed_dp(case_dir, name) -> float:
    """The pressure difference (Pa) a run of :data:`RUNS` holds: the case's Darcy drive at
    its scale (:func:`darcy_drive`) for Darcy and the pressure-driven SIMPLE run; NaN for
    an inflow."""
    model, d, extra = RUNS[name]
    if extra.get("drive", "pressure" if model == "darcy" else None) == "pressure":
        return darcy_drive(case_dir, d)["dp_Pa"]
    return float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true",
                    help="print the table of the committed CSV (runs nothing)")
    ap.add_argument("--fixed-medium", action="store_true",
                    help="print the flow the case's Darcy pressure difference drives through "
                         "the fixed medium alone at the matched scale, each model (~30 s)")
    ap.add_argument("--floor", action="store_true",
                    help="print, for the runs of --runs and --totals under CASE/sweep, the "
                         "free grains within 2 d of the floor at the last output")
    ap.add_argument("case", nargs="?", default="cases/dispersion")
    ap.add_argument("--totals", default="2010", help="grains in all, comma-separated")
    ap.add_argument("--runs", default=",".join(RUNS), help="of " + ", ".join(RUNS))
    ap.add_argument("--out", default=None, help="folder of the table and figures")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    if a.table:
        folder = Path(a.out or checkout_root() / "docs" / "studies" /
                      "figures")
        print(table(*committed(folder)))
        return
    if a.floor:
        from fvdem_studies.dispersion.same_drive import print_floor
        print_floor(a.case, a.runs.split(","), a.totals.split(","))
        return
    if a.fixed_medium:
        from fvdem_studies.dispersion.same_drive import medium_flows
        dp = darcy_drive(a.case, MATCHED_D)["dp_Pa"]
        for label, q in medium_flows(a.case, MATCHED_D).items():
            print(f"{label:40s} {q:.4g} U0 through the fixed medium at dP = {dp:.4g} Pa")
        return
    r = study(a.case, tuple(int(t) for t in a.totals.split(",")), tuple(a.runs.split(",")),
              a.out, workers=a.workers)
    for row in r["table"]:
        print(f"{row['run']:20s} {row['total']} grains, d = {row['d_m'] * 1e6:.4g} um, "
              f"{_drive(row)}: {row['first_exits']} exited once, stop "
              f"{row['t_end_tau']:.4g} tau, {row['wall_s']:.0f} s wall, {row['status']}")
    for p in r["paths"]:
        print(p)


if __name__ == "__main__":
    main()
