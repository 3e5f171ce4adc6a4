"""The SIMPLE permeability against the gas cell size (issue 18.7; seed 5.3, eq. 5.3).

    python -m fvdem_studies.permeability.mesh [--quick] [--out docs/studies/figures]

cases/permeability-simple (random fixed grains, d = 4 mm, 160 mm x 240 mm, creeping
upflow q = 1e-5 m/s) at the seed's two quoted 2-D porosities, 0.73 and 0.86 (fill
fractions 0.27 and 0.14; seed 5.3: kappa / Carman-Kozeny ~ 1.25 and ~ 2), on cells of
2.5 d (the case's), 1.25 d and 0.625 d, with three couplings (:data:`VARIANTS`):

* ``cell``: the seed's exact cell-area void fraction and the grain's own cells' slip,
  with fvdem's slab mapping (the closure sees the spheres' volume fraction);
* ``smoothed``: the Gaussian kernel of fixed width (6 d, docs/coupling.md), slip ``cell``;
* ``seed``: the seed's coupling with the seed's own closure input, the 2-D area void
  fraction (``void_mapping = "none"``);
* ``viscous-cell``, ``viscous-smoothed``: the first two with the viscous gas
  (``fluid.simple.viscous = true``, docs/simple.md; free-slip side walls).

Per run (:func:`measure`): kappa by eq. 5.3 as fvdem computes it (total gas force, drag +
pressure gradient; the discs' extent as dy) and as the seed did: the seed's particles
feel the drag only (seed 2.2.2, ``f_s = beta (u_s - v)``) and its dy is the spread of the
centres (seed 5.3), so ``kappa_seed = q mu (max y - min y) Lx D / sum(drag_y)``. The drag
of a grain is ``k (v_seen - u_p)`` of the gas exchange (the pressure-gradient part,
``V_p grad P``, left out). The ratios are to Carman-Kozeny (seed's K = 5) at the 2-D
porosity (what the seed averaged, seed 5.3) and at the closure's 3-D void fraction.

Writes ``permeability_mesh.csv`` and ``permeability_mesh.png`` under ``--out``;
``--quick`` runs one seed, the two coarse meshes (a test's size).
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
from fvdem.analysis.flux import section_flux  # noqa: E402
from fvdem.analysis.permeability import (box_porosity, box_void_fraction,  # noqa: E402
                                         carman_kozeny, closure_permeability,
                                         permeability_simple)
from fvdem_studies.runs import write_table  # noqa: E402
from fvdem_studies import checkout_root  # noqa: E402

CASE = checkout_root() / "cases" / "permeability-simple"
CELLS = (2.5, 1.25, 0.625)                 # cell size / d: 16 x 24, 32 x 48, 64 x 96
FRACTIONS = (0.27, 0.14)                   # 2-D area fractions: porosity 0.73, 0.86
SEEDS = (1, 2)
SEED_RATIOS = {0.73: 1.25, 0.86: 2.0}      # seed 5.3, Fig. 5.14: kappa / CK at its porosity
VARIANTS = {
    "cell": {},
    "smoothed": {"fluid.simple.coupling.void_fraction": "smoothed"},
    "seed": {"fluid.void_mapping": "none"},
    # the viscous gas: 0.2 s pseudo-time steps, so that rho h^2 / (mu dt) >= 1 on every
    # mesh and its momentum takes the iterative solve (with 2 s steps the direct one
    # reports a singular matrix on 0.625 d cells); it settles in a few dozen steps
    "viscous-cell": {"fluid.simple.viscous": True, "time.dt": 0.2},
    "viscous-smoothed": {"fluid.simple.viscous": True, "time.dt": 0.2,
                         "fluid.simple.coupling.void_fraction": "smoothed"},
}
STEPS = 40                                  # backward-Euler gas steps of the case's 2 s
STEADY = 1e-6          # then 10 steps more at a time until the summed force changes less
MAX_STEPS = 1000       # (the fine meshes' channelled flow settles slowly)


def overrides(cell, fraction, seed, variant, case_dir=CASE):
    """The case overrides of one run: cells of ``cell`` d, the fill at ``fraction``."""
    raw = tomllib.loads((Path(case_dir) / "case.toml").read_text())
    d = float(raw["particles"]["diameter"])
    lx, ly = raw["domain"]["size"]
    nx, ny = round(lx / (cell * d)), round(ly / (cell * d))
    region = {**raw["particles"]["region"][0], "fraction": float(fraction)}
    region.pop("count", None)
    return {"fluid.cells": [nx, ny], "particles.region": [region], "case.seed": int(seed),
            **VARIANTS[variant]}


def drag_force(sim):
    """The drag part of the gas force on every grain, ``k (v_seen - u_p)``, (N, 2) N: the
    force the seed's particles feel (its particle force has no pressure-gradient term)."""
    ex = sim.fluid.ex
    return ex.k[:, None] * (ex.vg - ex.up)


def measure(sim):
    """kappa by eq. 5.3 (fvdem's and the seed's way), porosities and references (SI)."""
    case, p, g = sim.case, sim.particles, sim.fluid.grid
    d, D = float(case.mean_diameter), float(case.domain.depth)
    box = case.regions[0].box
    y = p.position[:, 1]
    mu = case.fluid.options.viscosity
    q = section_flux(sim, 0.5 * (y.max() + y.min())) / g.lx
    kappa = permeability_simple(sim)
    drag = float(drag_force(sim)[:, 1].sum())
    kappa_seed = q * mu * float(y.max() - y.min()) * g.lx * D / drag
    total = float(p.fluid_force[:, 1].sum())
    phi2 = box_porosity(p.position, p.radius, box)
    eps = box_void_fraction(sim, box)
    f0 = total
    sim.step(case.time.fluid_every)
    steady = abs(float(p.fluid_force[:, 1].sum()) / f0 - 1.0)
    return {"n": p.n, "porosity_2d": phi2, "void_fraction": eps, "kappa": kappa,
            "kappa_seed": kappa_seed, "kappa_drag": kappa * total / drag,
            "drag_share": drag / total,
            "ck_2d": float(carman_kozeny(phi2, d)), "ck_eps": float(carman_kozeny(eps, d)),
            "closure": float(closure_permeability(eps, d, mu, case.fluid.options.drag)),
            "ratio_ck_eps": kappa / float(carman_kozeny(eps, d)),
            "ratio_closure": kappa / float(closure_permeability(eps, d, mu,
                                                                 case.fluid.options.drag)),
            "seed_ratio_ck_2d": kappa_seed / float(carman_kozeny(phi2, d)),
            "steadiness": steady}


def steady(sim, steps=STEPS, tol=STEADY, max_steps=MAX_STEPS, chunk=10):
    """Step ``sim`` (fixed grains, pseudo-time) ``steps`` gas steps, then ``chunk`` more at a
    time until the summed gas force changes by less than ``tol`` (relative) over a chunk, at
    most ``max_steps``; returns the gas steps taken."""
    every = sim.case.time.fluid_every
    sim.step(steps * every)
    n = steps
    while n < max_steps:
        f0 = float(sim.particles.fluid_force[:, 1].sum())
        sim.step(chunk * every)
        n += chunk
        if abs(float(sim.particles.fluid_force[:, 1].sum()) / f0 - 1.0) < tol:
            break
    return n


def run_one(cell, fraction, seed, variant, case_dir=CASE, steps=STEPS):
    """Run one sample to its steady state in memory (:func:`steady`); the row of
    :func:`measure` (``steadiness``: the change over one more gas step)."""
    t0 = time.perf_counter()
    case = fvdem.load_case(case_dir, overrides(cell, fraction, seed, variant, case_dir))
    sim = fvdem.Simulation(case, write=False)
    n = steady(sim, steps)
    row = {"variant": variant, "cell_d": cell, "cells": "x".join(map(str, case.fluid.cells)),
           "fraction": fraction, "seed": seed, "dt": case.time.dt, "gas_steps": n + 1,
           **measure(sim)}
    row["wall_s"] = time.perf_counter() - t0
    return row


def study(cells=CELLS, fractions=FRACTIONS, seeds=SEEDS, variants=tuple(VARIANTS),
          case_dir=CASE, progress=print):
    """Every (variant, fraction, cell, seed) run; the rows (:func:`measure` + labels)."""
    rows = []
    for v in variants:
        for f in fractions:
            for c in cells:
                for s in seeds:
                    rows.append(run_one(c, f, s, v, case_dir))
                    r = rows[-1]
                    if progress:
                        progress(f"{v:8s} fill {f:.2f} cells {c:g} d seed {s}: kappa / CK(eps) "
                                 f"{r['ratio_ck_eps']:.3f}, seed's kappa / CK(2-D) "
                                 f"{r['seed_ratio_ck_2d']:.3f}, steadiness {r['steadiness']:.1e}"
                                 f" ({r['wall_s']:.0f} s)", flush=True)
    return rows


def summary(rows):
    """Means over the seeds, per (variant, fraction, cell): the figure's and docs' table."""
    out = []
    keys = sorted({(r["variant"], r["fraction"], r["cell_d"]) for r in rows},
                  key=lambda k: (list(VARIANTS).index(k[0]), -k[1], -k[2]))
    for v, f, c in keys:
        sel = [r for r in rows if (r["variant"], r["fraction"], r["cell_d"]) == (v, f, c)]
        row = {"variant": v, "fraction": f, "cell_d": c, "samples": len(sel)}
        for k in ("porosity_2d", "void_fraction", "kappa", "ratio_ck_eps", "ratio_closure",
                  "seed_ratio_ck_2d", "drag_share", "steadiness"):
            a = np.array([r[k] for r in sel], float)
            row[k] = float(a.mean())
            if k in ("ratio_ck_eps", "seed_ratio_ck_2d"):
                row[k + "_std"] = float(a.std(ddof=1)) if a.size > 1 else 0.0
        out.append(row)
    return out


def figure(table, path):
    """kappa / CK against the cell size: fvdem's ratio (left), the seed's way (right)."""
    from fvdem_studies import plots
    fig, axes = plots.figure(2, 4.2, 0.8)
    style = {"cell": ("tab:red", "o"), "smoothed": ("tab:blue", "s"), "seed": ("k", "^"),
             "viscous-cell": ("tab:orange", "D"), "viscous-smoothed": ("tab:cyan", "v")}
    for f, ls in zip(sorted({r["fraction"] for r in table}, reverse=True), ("-", "--")):
        for v, (col, m) in style.items():
            sel = sorted((r for r in table if r["variant"] == v and r["fraction"] == f),
                         key=lambda r: r["cell_d"])
            if not sel:
                continue
            c = [r["cell_d"] for r in sel]
            lab = f"{v}, 2-D porosity {1 - f:.2f}"
            axes[0, 0].loglog(c, [r["ratio_ck_eps"] for r in sel], ls, color=col, marker=m,
                              label=lab)
            axes[0, 1].loglog(c, [r["seed_ratio_ck_2d"] for r in sel], ls, color=col,
                              marker=m, label=lab)
    for phi, ratio in SEED_RATIOS.items():
        axes[0, 1].axhline(ratio, color="grey", lw=0.8, ls=":")
        axes[0, 1].text(2.6, ratio, f"seed {ratio:g} at {phi:g}", fontsize=7, va="bottom")
    axes[0, 0].set_ylabel("kappa (eq. 5.3, total force) / CK(the closure's eps)")
    axes[0, 1].set_ylabel("seed's kappa (drag only, centres) / CK(2-D porosity)")
    axes[0, 0].set_title("fvdem's measure", fontsize=9)
    axes[0, 1].set_title("the seed's measure (seed 5.3)", fontsize=9)
    for ax in axes[0]:
        ax.set_xlabel("gas cell size / grain diameter")
        ax.axhline(1.0, color="k", lw=0.5)
        ax.legend(fontsize=6)
    return plots.save(fig, path)


def markdown(table):
    """The Markdown table of docs/studies/permeability.md from the rows of :func:`summary`."""
    lines = ["| coupling | 2-D porosity | cells / d | κ (m²) | κ / CK(ε) | κ / closure(ε) | "
             "seed's κ (drag only, centres) / CK(2-D porosity) |", "|---|---|---|---|---|---|---|"]
    for r in table:
        lines.append(f"| `{r['variant']}` | {r['porosity_2d']:.3f} | {r['cell_d']:g} | "
                     f"{r['kappa']:.3e} | {r['ratio_ck_eps']:.3f} | {r['ratio_closure']:.3f} | "
                     f"{r['seed_ratio_ck_2d']:.3f} ± {r['seed_ratio_ck_2d_std']:.3f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/studies/figures"))
    ap.add_argument("--quick", action="store_true", help="seed 1, cells 2.5 d and 1.25 d")
    ap.add_argument("--table", action="store_true",
                    help="print the table of the committed permeability_mesh.csv, run nothing")
    ap.add_argument("--variants", nargs="+", choices=list(VARIANTS),
                    help="run only these, keeping the other variants' rows of the runs file")
    ap.add_argument("--figure", action="store_true",
                    help="redraw the figure from the committed permeability_mesh.csv")
    a = ap.parse_args(argv)
    if a.table or a.figure:
        from fvdem_studies.runs import read_table
        table = read_table(a.out / "permeability_mesh.csv")
        print(figure(table, a.out / "permeability_mesh.png") if a.figure else markdown(table))
        return
    t0 = time.time()
    variants = tuple(a.variants or VARIANTS)
    rows = study(cells=CELLS[:2] if a.quick else CELLS, seeds=SEEDS[:1] if a.quick else SEEDS,
                 variants=variants)
    if a.variants:          # the other variants' rows of the committed runs file stay
        from fvdem_studies.runs import read_table
        old = read_table(a.out / "permeability_mesh_runs.csv")
        rows = [r for r in old if r["variant"] not in variants] + rows
        rows.sort(key=lambda r: list(VARIANTS).index(r["variant"]))
    table = summary(rows)
    write_table(a.out / "permeability_mesh_runs.csv", rows, columns=list(rows[-1]))
    write_table(a.out / "permeability_mesh.csv", table)
    print(figure(table, a.out / "permeability_mesh.png"))
    print(markdown(table))
    print(f"wall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
