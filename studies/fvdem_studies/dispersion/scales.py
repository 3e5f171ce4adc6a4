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

``python -m fvdem_studies.dispersion.scales cases/dispersion [--totals 2010]`` runs them as
one sweep (``CASE/sweep/scales-<run>-<total>/``) and writes ``dispersion_scales.csv``,
``dispersion_scales_profiles.csv`` and ``dispersion_scales_<total>.png`` under
docs/studies/figures/ (docs/studies/dispersion.md, "Scales").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fvdem_studies.dispersion.figures import STYLE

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
                                                     "fluid.simple.coupling.slip": "cell"})}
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
    figure per total under ``out`` (default docs/studies/figures)."""
    from fvdem_studies.dispersion import measure
    from fvdem_studies.runs import swept, write_table
    case_dir = Path(case_dir)
    out = Path(out) if out is not None else Path(__file__).resolve().parents[3] / "docs" / \
        "studies" / "figures"
    runs = sweep_runs(case_dir, totals, names, overrides)
    table = swept(case_dir, runs, overrides, workers=workers, progress=progress)
    wall = dict(zip(table["run"], table["wall_s"]))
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
                     "flux_U0": dr["flux_m_s"] / d["U0"], "wall_s": wall[run]})
        prof += [{"run": name, "total": int(total), **r} for r in m["profile"]]
    paths = [write_table(out / "dispersion_scales.csv", rows),
             write_table(out / "dispersion_scales_profiles.csv", prof)]
    paths += [figure(res, total, out / f"dispersion_scales_{total}.png") for total in totals]
    return {"runs": res, "table": rows, "paths": paths}


def figure(res, total, path):
    """Seed Figs 6.5-6.10 at the three pairings: the seed's scales, the matched scale before
    (SIMPLE with the cell coupling) and after (smoothed, undisturbed); Darcy and SIMPLE on
    one plot, cumulative counts against y."""
    from fvdem_studies import plots
    fig, axes = plots.figure(len(PAIRS), 3.8, 0.85)
    for ax, (title, *names) in zip(axes[0], PAIRS):
        for name in names:
            m = res.get((name, total))
            if m is None:
                continue
            col, ls = STYLE[name.split("-")[0]]
            y = [r["y0_d"] for r in m["profile"]] + [m["profile"][-1]["y1_d"]]
            ax.stairs([r["cumulative"] for r in m["profile"]], y, color=col, ls=ls, lw=1.4,
                      label=f"{name} ({m['summary']['first_exits']} exited, "
                            f"stop {1e3 * m['summary']['t_end']:.3g} ms)")
        ax.set_xlabel("y (grain diameters)")
        ax.set_ylabel("grains exited once, at y or higher")
        ax.set_title(f"{total} grains: {title}", fontsize=8)
        ax.legend(fontsize=6)
    return plots.save(fig, path)


#: the pairs of the figure and the table: (label, Darcy run, SIMPLE run)
PAIRS = (("seed's scales: Darcy 42 um, SIMPLE 4 mm", "darcy-seed", "simple-seed"),
         ("100 um, before: SIMPLE cell / cell", "darcy-matched", "simple-matched-cell"),
         ("100 um, after: SIMPLE smoothed / undisturbed", "darcy-matched", "simple-matched"),
         ("100 um, SIMPLE smoothed / cell (the bed recipe)", "darcy-matched",
          "simple-matched-bed"))


def shape_gap(profiles, a, b, total) -> float:
    """Largest difference between two runs' cumulative profiles (``profiles`` rows of the
    profiles CSV), each divided by its number of exited grains."""
    def cum(run):
        c = np.array([float(r["cumulative"]) for r in profiles
                      if r["run"] == run and int(r["total"]) == total])
        return c / c[0] if c.size and c[0] > 0 else c
    ca, cb = cum(a), cum(b)
    return float(np.abs(ca - cb).max()) if ca.size == cb.size and ca.size else float("nan")


def table(rows, profiles=()) -> str:
    """Markdown: a row per run (grains, d, inflow, coupling, stop, exits, drive) and per
    pair (:data:`PAIRS`) the SIMPLE / Darcy ratio of the exits and, with ``profiles``,
    :func:`shape_gap`."""
    by = {(r["run"], int(r["total"])): r for r in rows}
    out = ["| grains | run | d | inflow (m/s) | SIMPLE coupling | stop (ms) | stop (tau) "
           "| exited once | fraction of the mobile | median height (d) | dp (Pa) "
           "| flow (U0) | gas force on the mobile / their weight | wall (s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (name, total), r in by.items():
        coup = f"{r['coupling']} / {r['slip']}" if r["coupling"] else ""
        u = float(r["inflow_m_s"])
        out.append(f"| {total} | {name} | {float(r['d_m']) * 1e6:.4g} um | "
                   f"{'' if u != u else f'{u:.4g}'} | {coup} | {1e3 * float(r['t_end']):.3g} | "
                   f"{float(r['t_end_tau']):.4g} | "
                   f"{r['first_exits']} | {float(r['exited_fraction']):.3f} | "
                   f"{float(r['median_height_d']):.3g} | {float(r['dp_Pa']):.4g} | "
                   f"{float(r['flux_U0']):.3g} | {float(r['force_over_weight']):.3g} | "
                   f"{float(r['wall_s']):.0f} |")
    out += ["", "| grains | pairing | Darcy | SIMPLE | SIMPLE / Darcy | largest gap of the "
            "normalised cumulative curves |", "|---|---|---|---|---|---|"]
    for total in sorted({t for _, t in by}):
        for label, a, b in PAIRS:
            if (a, total) in by and (b, total) in by:
                na, nb = int(by[(a, total)]["first_exits"]), int(by[(b, total)]["first_exits"])
                gap = shape_gap(profiles, a, b, total)
                out.append(f"| {total} | {label} | {na} | {nb} | {nb / na:.2f} | "
                           f"{'' if gap != gap else f'{gap:.3f}'} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true",
                    help="print the table of the committed CSV (runs nothing)")
    ap.add_argument("case", nargs="?", default="cases/dispersion")
    ap.add_argument("--totals", default="2010", help="grains in all, comma-separated")
    ap.add_argument("--runs", default=",".join(RUNS), help="of " + ", ".join(RUNS))
    ap.add_argument("--out", default=None, help="folder of the table and figures")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    if a.table:
        import csv
        folder = Path(a.out or Path(__file__).resolve().parents[3] / "docs" / "studies" /
                      "figures")
        with open(folder / "dispersion_scales.csv", newline="") as fh, \
                open(folder / "dispersion_scales_profiles.csv", newline="") as fp:
            print(table(list(csv.DictReader(fh)), list(csv.DictReader(fp))))
        return
    r = study(a.case, tuple(int(t) for t in a.totals.split(",")), tuple(a.runs.split(",")),
              a.out, workers=a.workers)
    for row in r["table"]:
        print(f"{row['run']:20s} {row['total']} grains, d = {row['d_m'] * 1e6:.4g} um, "
              f"inflow {row['inflow_m_s']:.4g} m/s: {row['first_exits']} exited once, stop "
              f"{row['t_end_tau']:.4g} tau, {row['wall_s']:.0f} s wall")
    for p in r["paths"]:
        print(p)


if __name__ == "__main__":
    main()
