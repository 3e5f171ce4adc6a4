"""Does the gas force on a grain depend on the gas cell size? (issue 18, items 3-5)

Two measurements, each for every coupling given by ``--coupling`` (``cell``: the seed's
exact cell-area void fraction and the cell's gas velocity; ``smoothed``: the kernel of
fixed physical width (6 d) with the undisturbed-slip estimate; ``smoothed-cell-slip``:
the kernel with the slip the grain sees; ``viscous-*``: the same with the viscous gas,
``fluid.simple.viscous = true``, and the viscous self-induced estimate; docs/coupling.md):

1. **Lone grain.** One fixed grain (d = 1 mm) at rest in a uniform upflow of air
   (rho = 1.205 kg/m^3, mu = 1.8e-5 Pa s), no gravity, in a 96 d x 48 d box (closed
   sides, inflow below, pressure 0 on top), the grain at (48.3 d, 16.2 d); SIMPLE with
   the Wen-Yu closure (``drag = "wen-yu"``), slab depth D = d. Steady state by
   backward-Euler pseudo-time steps. Reported: the total gas force on the grain (drag +
   pressure gradient) over the isolated-sphere drag at the undisturbed slip U,
   ``3 pi mu d U (1 + 0.15 Re^0.687)`` (Schiller & Naumann 1933), Re = rho U d / mu.
2. **Permeability against the mesh.** cases/permeability-simple with a random fill of
   2-D area fraction 0.14 (porosity 0.86) on cells of 2 d, 1.25 d and 0.8 d: kappa by
   seed eq. 5.3 (:func:`fvdem.analysis.permeability_simple`) over Carman-Kozeny at the
   sample's 3-D porosity (slab mapping), and over the kappa of the 2 d mesh.

Run: ``python benchmarks/coupling_mesh.py [--coupling cell smoothed] [--quick]
[--only lone|permeability|response|cost] [--tall [H]] [--width B] [--re ..] [--cells ..]``
(``--tall``: the lone grain at mid-height of a 96 d x H d box, H = 96 by default, as
the viscous tables; ``--width``: the kernel bandwidth in d) (``response``: the inviscid
gas's slowdown at a grain of fixed drag coefficient, behind the undisturbed-slip estimate's range;
``cost``: one gas step of the Tsuji bed with each coupling);
writes benchmarks/results/coupling_mesh_<coupling>.csv (+ _perm) and prints the
Markdown tables of docs/coupling.md. Nothing is asserted here (tests/physics/test_coupling_mesh.py
asserts).
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import tomli_w  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fvdem  # noqa: E402
from fvdem.coupling import drag  # noqa: E402
from fvdem.errors import ConvergenceError  # noqa: E402

#: a constant drag coefficient for --only response, registered before the options of
#: [fluid.simple] are built (they list the closures' names)
CONSTANT = {"gamma": 1.0}
drag.register_closure("bench-constant")(
    lambda eps, slip, d, mu, rho: np.full(np.shape(eps), CONSTANT["gamma"]))
from fvdem.analysis import permeability_simple  # noqa: E402
from fvdem.analysis.permeability import carman_kozeny  # noqa: E402
from fvdem_studies.runs import write_table  # noqa: E402

MU, RHO, D = 1.8e-5, 1.205, 1e-3
CELLS = (1.0, 1.5, 2.0, 3.0, 4.0)          # cell size / d
REYNOLDS = (0.1, 1.0, 10.0, 50.0, 100.0, 500.0)
PERM_CELLS = (2.0, 1.25, 0.8)             # cell size / d (permeability)
W, H = 96, 48                             # box, in d (a multiple of every cell size)
GRAIN = (48.3, 16.2)                      # grain centre, in d
TALL = 96                                 # --tall: box height, in d (grain at mid-height)

VISCOUS = {"fluid.simple.viscous": True, "fluid.simple.algorithm": "simplec"}
#: the couplings compared: overrides of each (docs/coupling.md)
COUPLINGS = {
    "cell": {},
    "smoothed": {"fluid.simple.coupling.void_fraction": "smoothed",
                 "fluid.simple.coupling.slip": "undisturbed"},
    "smoothed-cell-slip": {"fluid.simple.coupling.void_fraction": "smoothed"},
    # the viscous gas (model A stress, docs/simple.md) with the viscous self-induced estimate;
    # SIMPLEC everywhere ("auto" picks it on the lone grain's cells >= d; on the 0.8 d
    # permeability mesh it picks SIMPLE, which diverges there with the viscous gas)
    "viscous-smoothed": {**VISCOUS, "fluid.simple.coupling.void_fraction": "smoothed",
                         "fluid.simple.coupling.slip": "undisturbed"},
    "viscous-smoothed-cell-slip": {**VISCOUS, "fluid.simple.coupling.void_fraction": "smoothed"},
    "viscous-cell": dict(VISCOUS),
}
#: the couplings measured when --coupling is not given (the inviscid tables of
#: docs/coupling.md; the viscous ones have their own commands there, with --tall)
DEFAULT_COUPLINGS = ("cell", "smoothed", "smoothed-cell-slip")


def schiller_naumann(re):
    """Isolated-sphere drag over Stokes drag: 1 + 0.15 Re^0.687 (Re < 1000)."""
    return 1.0 + 0.15 * re**0.687


def lone_grain_case(cell, re, extra=None, steps=15, d=D):
    """The lone-grain case (module docstring) as a dict, and its particles.csv text."""
    U = re * MU / (RHO * d)
    h = cell * d
    nx, ny = round(W / cell), round(H / cell)
    case = {
        "case": {"title": f"lone grain, cells {cell} d, Re {re}", "seed": 1},
        "domain": {"size": [W * d, H * d], "depth": d, "gravity": [0.0, 0.0]},
        "particles": {"diameter": d, "density": 2700.0, "file": "particles.csv"},
        "contact": {"stiffness": 100.0, "damping": 0.001},
        "fluid": {"model": "simple", "cells": [nx, ny], "void_mapping": "slab",
                  "simple": {"density": RHO, "viscosity": MU, "drag": "wen-yu",
                             "tolerance": 1e-6, "max_iterations": 400},
                  "boundaries": {"bottom": {"velocity": [0.0, U]}, "top": {"pressure": 0.0},
                                 "left": "closed", "right": "closed"}},
        # pseudo-time: steps of a fifth of a flow-through time
        "time": {"dt": 0.2 * H * d / U, "end": steps * 0.2 * H * d / U, "fluid_every": 1},
        "output": {"interval": 1e9},
    }
    assert abs(nx * h - W * d) < 1e-12 and abs(ny * h - H * d) < 1e-12
    csv = f"x,y,vx,vy,radius,fixed\n{GRAIN[0] * d},{GRAIN[1] * d},0,0,{d / 2},1\n"
    return case, csv, (extra or {})


def run_dict(case, files, overrides, steps=None):
    """Run a case dict (with extra files) in a temporary directory; the Simulation."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "case.toml").write_text(tomli_w.dumps(case))
        for name, text in files.items():
            (tmp / name).write_text(text)
        c = fvdem.load_case(tmp, overrides)
        sim = fvdem.Simulation(c, write=False)
        sim.step(steps if steps is not None else round(c.time.end / c.time.dt))
        return sim


def lone_grain(cell, re, overrides, steps=15, d=D):
    """Force on the lone grain / isolated-sphere drag, and the last step's change; where
    SIMPLE does not converge, again with momentum relaxation 0.5, else (nan, nan)."""
    for extra in ({}, {"fluid.simple.relax_velocity": 0.5, "fluid.simple.max_iterations": 1000}):
        try:
            return _lone_grain(cell, re, {**overrides, **extra}, steps, d)
        except ConvergenceError as exc:
            print(f"  cells {cell:g} d, Re {re:g}: {str(exc)[:90]}", file=sys.stderr)
    return float("nan"), float("nan")


def _lone_grain(cell, re, overrides, steps, d):
    case, csv, _ = lone_grain_case(cell, re, steps=steps, d=d)
    sim = run_dict(case, {"particles.csv": csv}, overrides, steps=steps - 1)
    f1 = float(sim.particles.fluid_force[0, 1])
    sim.step(1)
    f = float(sim.particles.fluid_force[0, 1])
    U = re * MU / (RHO * d)
    ref = 3 * np.pi * MU * d * U * schiller_naumann(re)
    return f / ref, abs(f - f1) / abs(f)


def permeability(cell, overrides, fraction=0.14):
    """kappa (seed eq. 5.3) of cases/permeability-simple at ``fraction`` on cells of ``cell`` d."""
    base = tomllib.loads((ROOT / "cases" / "permeability-simple" / "case.toml").read_text())
    d = base["particles"]["diameter"]
    lx, ly = base["domain"]["size"]
    nx, ny = round(lx / (cell * d)), round(ly / (cell * d))
    region = {**base["particles"]["region"][0], "fraction": fraction}
    ov = {"fluid.cells": [nx, ny], "particles.region": [region], **overrides}
    sim = run_dict(base, {}, ov)
    kappa = permeability_simple(sim)
    p = sim.particles
    box = base["particles"]["region"][0]["box"]
    phi2 = p.area.sum() / ((box[2] - box[0]) * (box[3] - box[1]))
    eps3 = 1 - phi2 * 2 * d / (3 * base["domain"]["depth"])
    return kappa, kappa / carman_kozeny(eps3, d), (nx, ny)


def lone_table(name, ov, reynolds, res, quick, cells=CELLS, save=None):
    """The lone-grain table of one coupling: CSV (unless quick; as ``save`` when given)
    and Markdown."""
    rows = []
    for re in reynolds:
        row = {"Re": re}
        for cell in cells:
            ratio, change = lone_grain(cell, re, ov)
            row[f"{cell:g}d"] = round(ratio, 4)
            row[f"change_{cell:g}d"] = f"{change:.1e}"
        rows.append(row)
    if save or not quick:
        write_table(res / f"coupling_mesh_{save or name}.csv", rows)
    print(f"\nLone grain, coupling = {name}: F / F_SN(U) (d = 1 mm, Wen-Yu)\n")
    print("| Re | " + " | ".join(f"{c:g} d" for c in cells) + " |")
    print("|---|" + "---|" * len(cells))
    for r in rows:
        print(f"| {r['Re']:g} | " + " | ".join(f"{r[f'{c:g}d']:.3f}" for c in cells) + " |",
              flush=True)



def inviscid_response(factors=(0.3, 1, 3, 10, 30, 100, 1000), cell=2.0, re=1.0):
    """The inviscid gas's slowdown at a lone grain of fixed drag coefficient k (a constant
    closure, k = factor x 3 pi mu d) on the smoothed kernel: slip seen / U against
    lambda_F = a F / U^2 (docs/coupling.md), the measured curve behind the linear
    estimate's range."""
    import math

    from fvdem.coupling.smoothing import self_coefficient, sigma_of
    from fvdem.models.simple.options import DEFAULT_WIDTH
    U = re * MU / (RHO * D)
    sigma, h = sigma_of(DEFAULT_WIDTH * D), cell * D
    S = math.sqrt(2 * sigma**2 + h**2 / 6)
    a = self_coefficient(RHO, D) / S * (1 - math.sqrt(2 * math.pi) * S / (W * D))
    print(f"\nInviscid response, smoothed kernel, cells {cell:g} d, Re {re:g}\n")
    print("| k / (3 pi mu d) | lambda_F | slip seen / U | linear 1 - lambda_F |")
    print("|---|---|---|---|")
    for f in factors:
        k = f * 3 * math.pi * MU * D
        CONSTANT["gamma"] = k / (math.pi / 6 * D**3)
        case, csv, _ = lone_grain_case(cell, re)
        ov = {"fluid.simple.drag": "bench-constant",
              "fluid.simple.coupling.void_fraction": "smoothed",
              "fluid.simple.relax_velocity": 0.5, "fluid.simple.max_iterations": 1000}
        sim = run_dict(case, {"particles.csv": csv}, ov)
        lam = a * float(sim.particles.fluid_force[0, 1]) / U**2
        seen = float(sim.fluid.ex.vg[0, 1]) / U
        print(f"| {f:g} | {lam:.3f} | {seen:.3f} | {1 - lam:.3f} |", flush=True)


def gas_step_cost(repeat=15, case_name="tsuji-fluidized-bed", couplings=None, quiet=False):
    """CPU seconds of one SIMPLE gas step of ``cases/<case_name>`` with each coupling of
    ``couplings`` ({name: overrides}, default the three inviscid ones of :data:`COUPLINGS`),
    in one process, alternately, best of ``repeat`` (grains nudged between steps): the
    coupling's cost without the DEM or the load of a shared machine in it. Returns
    ``{coupling: {"s": seconds, "iterations": mean outer iterations, "deposition":
    seconds of the deposition (``update``) alone}}`` (and prints them unless ``quiet``)."""
    import time

    from fvdem.models.base import get_model
    from fvdem.particles.set import ParticleSet
    models = {}
    couplings = couplings or {k: COUPLINGS[k]
                              for k in ("cell", "smoothed", "smoothed-cell-slip")}
    for name, ov in couplings.items():
        case = fvdem.load_case(ROOT / "cases" / case_name, ov)
        init = case.initial
        p = ParticleSet(init["position"], init["velocity"], init["radius"],
                        case.particles.density, init["fixed"])
        m = get_model("simple")(case, p)
        dt = case.time.dt * case.time.fluid_every
        for k in range(30):
            m.advance(p, dt, k * dt)
        models[name] = (m, p, dt)
    best = dict.fromkeys(models, np.inf)
    dep = dict.fromkeys(models, np.inf)
    its = {name: [] for name in models}
    for r in range(repeat):
        for name, (m, p, dt) in models.items():
            p.position[:, 1] += 1e-5 * np.sin(r + np.arange(p.n))
            t0 = time.thread_time()
            m.advance(p, dt, 1.0)
            t1 = time.thread_time()
            m.ex.update(p)   # the deposition alone, again (the same grains: same state)
            t2 = time.thread_time()
            best[name] = min(best[name], t1 - t0)
            dep[name] = min(dep[name], t2 - t1)
            its[name].append(m.last["iterations"])
    out = {k: {"s": best[k], "iterations": float(np.mean(its[k])), "deposition": dep[k]}
           for k in models}
    if quiet:
        return out
    cell = best.get("cell", np.nan)
    print(f"\nGas step of cases/{case_name} (CPU, best of {repeat}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores): "
          + ", ".join(f"{k} {v * 1e3:.2f} ms ({v / cell:.2f}x; {out[k]['iterations']:.1f} "
                      f"outer iterations; deposition {dep[k] * 1e3:.2f} ms)"
                      for k, v in best.items()))
    return out


def permeability_table(name, ov, res):
    """The permeability mesh table of one coupling: CSV and Markdown."""
    prow = []
    for cell in PERM_CELLS:
        kappa, ck, cells = permeability(cell, ov)
        prow.append({"cell_d": cell, "cells": f"{cells[0]}x{cells[1]}", "kappa": kappa,
                     "kappa_over_ck": round(ck, 4)})
    for r in prow:
        r["kappa_over_2d"] = round(r["kappa"] / prow[0]["kappa"], 4)
    write_table(res / f"coupling_mesh_{name}_perm.csv", prow)
    print(f"\nPermeability, coupling = {name}, porosity 0.86 (2-D)\n")
    print("| cells | cell / d | kappa (m^2) | kappa / CK | kappa / kappa(2 d) |")
    print("|---|---|---|---|---|")
    for r in prow:
        print(f"| {r['cells']} | {r['cell_d']:g} | {r['kappa']:.3e} | "
              f"{r['kappa_over_ck']:.3f} | {r['kappa_over_2d']:.3f} |")


def render(names, res):
    """The Markdown lone-grain tables of committed results files (``--table``): one row per
    Re, one column per cell size, F / F_SN(U) to 3 decimals (the docs' generated blocks)."""
    import csv
    for k, name in enumerate(names):
        with open(res / f"coupling_mesh_{name}.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        cols = [c for c in rows[0] if c != "Re" and not c.startswith("change_")]
        if k:
            print()
        print("| Re | " + " | ".join(f"{c[:-1]} d" for c in cols) + " |")
        print("|---|" + "---|" * len(cols))
        for r in rows:
            print(f"| {float(r['Re']):g} | "
                  + " | ".join(f"{float(r[c]):.3f}" if r[c] else "" for c in cols) + " |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", nargs="+", metavar="NAME",
                    help="print the lone-grain tables of benchmarks/results/"
                         "coupling_mesh_NAME.csv (no run)")
    ap.add_argument("--save", metavar="NAME",
                    help="write the lone-grain CSV as coupling_mesh_NAME.csv, also with "
                         "--re or --cells")
    ap.add_argument("--coupling", nargs="+", default=list(DEFAULT_COUPLINGS),
                    choices=list(COUPLINGS))
    ap.add_argument("--tall", type=int, nargs="?", const=TALL, metavar="H",
                    help=f"lone grain in a 96 d x H d box (H = {TALL} without a value) at "
                         "mid-height (the viscous tables)")
    ap.add_argument("--width", type=float,
                    help="kernel bandwidth b of the smoothed couplings, in grain diameters")
    ap.add_argument("--re", nargs="+", type=float, help="Reynolds numbers of the lone grain")
    ap.add_argument("--cells", nargs="+", type=float, help="cell sizes / d of the lone grain")
    ap.add_argument("--quick", action="store_true", help="Re 1 and 50 only, no permeability")
    ap.add_argument("--only", choices=("lone", "permeability", "response", "cost"),
                    help="one of the two measurements (default: both)")
    a = ap.parse_args(argv)
    res = ROOT / "benchmarks" / "results"
    if a.table:
        return render(a.table, res)
    reynolds = tuple(a.re) if a.re else (1.0, 50.0) if a.quick else REYNOLDS
    cells = tuple(a.cells) if a.cells else CELLS
    global H, GRAIN
    if a.tall:
        H, GRAIN = a.tall, (GRAIN[0], a.tall / 2 + 0.2)
    if a.only == "response":
        return inviscid_response()
    if a.only == "cost":
        return gas_step_cost()
    for name in a.coupling:
        ov = dict(COUPLINGS[name])
        if a.width and "fluid.simple.coupling.void_fraction" in ov:
            ov["fluid.simple.coupling.width"] = a.width * D
        if a.only != "permeability":
            lone_table(name, ov, reynolds, res, a.quick or bool(a.re or a.cells), cells,
                       a.save)
        if a.quick or a.only == "lone":
            continue
        permeability_table(name, ov, res)


if __name__ == "__main__":
    main()
