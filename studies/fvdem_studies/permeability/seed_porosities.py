"""Seed Figs 5.13/5.14 at the seed's own 2-D porosities, both gas models (issue 18.7).

    python -m fvdem_studies.permeability.seed_porosities [--quick] [--out docs/studies/figures]

The seed plots kappa / Carman-Kozeny against the porosity of its two-dimensional random
samples, averaged over the sample (seed 5.3: "I had to average the porosity"), from about
0.70 to 0.86 (1.25 at 0.73, 1.3 at 0.75, ~2 at 0.86). The study of
:mod:`fvdem_studies.permeability.simple` runs fills 0.1-0.38 (2-D porosity 0.62-0.90) and
plots them against the closure's 3-D void fraction, which is not the seed's axis. Here:

* 2-D porosities :data:`POROSITIES` (fill fraction 1 - porosity), :data:`SEEDS` samples
  each, every ratio against Carman-Kozeny at the sample's exact 2-D porosity (K = 5);
* SIMPLE as fvdem runs the case (``cell`` coupling, slab mapping, 2.5 d cells, eq. 5.3
  with the total force), the same with the ``smoothed`` kernel, and as the seed did
  (``seed`` variant of
  :mod:`~fvdem_studies.permeability.mesh`: the closure on the 2-D area fraction, the
  drag-only force sum and the centres' spread as dy) on 2.5 d and 1.25 d cells;
* Darcy by the reference-region method (seed 5.2; cases/permeability-darcy with the
  band's fill at the same porosities, its 2 d cells, rho_min = 0.25), against CK at the
  sample's deposited 2-D porosity (what the seed's Darcy gas sees, before the cut-off).

Writes ``fig5_14_seed_porosities.csv`` (one row per run) and
``fig5_14_seed_porosities.png`` under ``--out``.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import fvdem  # noqa: E402
from fvdem.analysis.permeability import carman_kozeny, closure_permeability  # noqa: E402
from fvdem.coupling.mapping import void_fraction_3d  # noqa: E402
from fvdem_studies.permeability import darcy, mesh  # noqa: E402
from fvdem_studies.runs import write_table  # noqa: E402
from fvdem_studies import checkout_root  # noqa: E402

DARCY_CASE = checkout_root() / "cases" / "permeability-darcy"
POROSITIES = (0.70, 0.73, 0.76, 0.80, 0.83, 0.86)
SEEDS = (1, 2)
SEED_POINTS = ((0.73, 1.25), (0.75, 1.30), (0.86, 2.0))    # seed 5.3 (porosity, kappa/CK)
#: SIMPLE runs: (label, mesh variant, cell size / d)
SIMPLE_RUNS = (("SIMPLE, fvdem (cell, slab, 2.5 d)", "cell", 2.5),
               ("SIMPLE, fvdem (smoothed, slab, 2.5 d)", "smoothed", 2.5),
               ("SIMPLE, seed's way, 2.5 d", "seed", 2.5),
               ("SIMPLE, seed's way, 1.25 d", "seed", 1.25))


def darcy_row(porosity, seed, case_dir=DARCY_CASE):
    """One Darcy sample at 2-D fill porosity ``porosity``, measured as the seed (SI)."""
    raw = tomllib.loads((Path(case_dir) / "case.toml").read_text())
    region = {**raw["particles"]["region"][0], "fraction": round(1.0 - porosity, 6)}
    t0 = time.perf_counter()
    case = fvdem.load_case(case_dir, {"particles.region": [region], "case.seed": int(seed)})
    sim = fvdem.Simulation(case, write=False)
    sim.step(round(case.time.end / case.time.dt))
    sample, reference = darcy.boxes(case)
    m = darcy.measure(sim, sample, reference)
    d = float(case.mean_diameter)
    return {"model": "Darcy (reference region, 2 d, rho_min 0.25)", "target": porosity,
            "seed": seed, "porosity_2d": m["porosity_model"], "kappa": m["kappa"],
            "ratio_ck_2d": m["kappa"] / float(carman_kozeny(m["porosity_model"], d)),
            "ratio_ck_cut": m["ratio_ck_cut"], "porosity_cut": m["porosity_cut"],
            "wall_s": time.perf_counter() - t0}


def simple_row(porosity, seed, label, variant, cell):
    """One SIMPLE sample (:func:`fvdem_studies.permeability.mesh.run_one`), the seed's ratio."""
    r = mesh.run_one(cell, round(1.0 - porosity, 6), seed, variant)
    seedway = variant == "seed"
    kappa = r["kappa_seed"] if seedway else r["kappa"]
    return {"model": label, "target": porosity, "seed": seed, "porosity_2d": r["porosity_2d"],
            "kappa": kappa, "ratio_ck_2d": kappa / r["ck_2d"],
            "ratio_ck_eps": r["ratio_ck_eps"], "void_fraction": r["void_fraction"],
            "steadiness": r["steadiness"], "wall_s": r["wall_s"]}


def study(porosities=POROSITIES, seeds=SEEDS, simple_runs=SIMPLE_RUNS, darcy_runs=True,
          progress=print):
    """Every run (Darcy, then each SIMPLE set); the rows."""
    rows = []
    for phi in porosities:
        for s in seeds:
            jobs = [("darcy",)] if darcy_runs else []
            for job in jobs + list(simple_runs):
                rows.append(darcy_row(phi, s) if job == ("darcy",) else
                            simple_row(phi, s, *job))
                if progress:
                    r = rows[-1]
                    progress(f"{r['model']}: porosity {r['porosity_2d']:.4f} seed {s}: kappa / "
                             f"CK(2-D) {r['ratio_ck_2d']:.3f} ({r['wall_s']:.0f} s)",
                             flush=True)
    return rows


def closure_lines(phi, d=0.004, mu=1.8e-5):
    """The closures' own kappa / CK(2-D porosity): the closure on the 2-D porosity (the
    seed's input), and on the slab-mapped 3-D void fraction (fvdem's, depth = d)."""
    ck = carman_kozeny(phi, d)
    eps3 = void_fraction_3d(phi, "slab", d, d)
    return (closure_permeability(phi, d, mu) / ck, closure_permeability(eps3, d, mu) / ck)


def figure(rows, path):
    """kappa against the 2-D porosity (Fig. 5.13) and kappa / CK (Fig. 5.14)."""
    from fvdem_studies import plots
    fig, axes = plots.figure(2, 4.4, 0.8)
    models = list(dict.fromkeys(r["model"] for r in rows))
    marks = dict(zip(models, ("o", "s", "^", "v", "D")))
    for m in models:
        sel = [r for r in rows if r["model"] == m]
        phi = [r["porosity_2d"] for r in sel]
        axes[0, 0].semilogy(phi, [r["kappa"] for r in sel], marks[m], mfc="none", label=m)
        axes[0, 1].plot(phi, [r["ratio_ck_2d"] for r in sel], marks[m], mfc="none", label=m)
    lo = min(r["porosity_2d"] for r in rows) - 0.02
    hi = max(r["porosity_2d"] for r in rows) + 0.02
    e = np.linspace(lo, hi, 100)
    axes[0, 0].semilogy(e, carman_kozeny(e, 0.004), "k-", lw=0.8, label="Carman-Kozeny (2-D)")
    seedc, slabc = closure_lines(e)
    axes[0, 1].plot(e, seedc, "k--", lw=0.8, label="closure on the 2-D porosity / CK")
    axes[0, 1].plot(e, seedc / e, "r--", lw=0.8,
                    label="the same, drag only (/ porosity): a uniform bed, the seed's way")
    axes[0, 1].plot(e, slabc, "k:", lw=0.8, label="closure on the slab's 3-D eps / CK")
    axes[0, 1].plot(*zip(*SEED_POINTS), "r*", ms=10, label="seed (Fig. 5.14, text)")
    axes[0, 1].axhline(1.0, color="k", lw=0.5)
    axes[0, 0].set_ylabel("permeability (m^2)")
    axes[0, 1].set_ylabel("kappa / Carman-Kozeny at the 2-D porosity")
    axes[0, 0].set_title("seed Fig. 5.13, at its porosities", fontsize=9)
    axes[0, 1].set_title("seed Fig. 5.14, at its porosities", fontsize=9)
    for ax in axes[0]:
        ax.set_xlabel("2-D porosity of the sample")
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    return plots.save(fig, path)


def markdown(rows):
    """The table of docs/studies/permeability.md: mean kappa / CK(2-D) per model and porosity."""
    models = list(dict.fromkeys(r["model"] for r in rows))
    targets = sorted({r["target"] for r in rows})
    lines = ["| 2-D porosity | " + " | ".join(models) + " |",
             "|---|" + "---|" * len(models)]
    for phi in targets:
        cells = []
        for m in models:
            v = np.array([r["ratio_ck_2d"] for r in rows if r["model"] == m
                          and r["target"] == phi])
            sd = v.std(ddof=1) if v.size > 1 else 0.0
            cells.append(f"{v.mean():.3f} ± {sd:.3f}" if v.size else "–")
        ph = np.mean([r["porosity_2d"] for r in rows if r["target"] == phi])
        lines.append(f"| {ph:.3f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/studies/figures"))
    ap.add_argument("--quick", action="store_true", help="porosities 0.73, 0.86, seed 1")
    ap.add_argument("--table", action="store_true",
                    help="print the table of the committed CSV, run nothing")
    ap.add_argument("--figure", action="store_true", help="redraw the figure from the CSV")
    a = ap.parse_args(argv)
    if a.table or a.figure:
        from fvdem_studies.runs import read_table
        rows = read_table(a.out / "fig5_14_seed_porosities.csv")
        print(figure(rows, a.out / "fig5_14_seed_porosities.png") if a.figure
              else markdown(rows))
        return
    t0 = time.time()
    rows = study(porosities=(0.73, 0.86) if a.quick else POROSITIES,
                 seeds=SEEDS[:1] if a.quick else SEEDS)
    write_table(a.out / "fig5_14_seed_porosities.csv", rows)
    print(figure(rows, a.out / "fig5_14_seed_porosities.png"))
    print(markdown(rows))
    print(f"wall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
