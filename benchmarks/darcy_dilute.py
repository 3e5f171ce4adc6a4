"""What the Darcy model's cut-off rho_min does to a lone grain and a sparse layer (issue 18.4).

The Darcy force on a grain is ``F = -D A [grad P / max(rho_s, rho_min)]`` (docs/darcy.md)
and the gas's Carman-Kozeny permeability is evaluated at ``max(rho_s, rho_min)``. Where
the deposited 2-D solid fraction rho_s is below rho_min (default 0.25) neither depends on
the grains there: clear gas has the permeability of a packing at rho_min, and a grain in
it gets ``F = D A mu q / (kappa(rho_min) rho_min)`` whatever its neighbours, against
the isolated sphere's ``3 pi mu d q (1 + 0.15 Re^0.687)``.

Measured here (SI case, d = 1 mm spheres in a slab of depth D = d, air, void mapping
"slab", a pressure drop from the bottom to the top of a 40 d x 60 d box with closed sides,
cells of 2 d, implicit gas steps to the steady state):

1. a lone fixed grain: F / F_SN(q), q the superficial gas flux (section flux / width),
   and the same from the formula above;
2. a row of fixed grains across the box at a centre spacing of 1.05-8 d (a "sparse layer"):
   each grain's force over F_SN(q), and the summed force over the pressure drop the row
   makes, ``sum F_y / (dP_row Lx D)`` (1 for a momentum-conserving coupling; the seed's
   force balance, eq. 4.1), dP_row = the drop across the row's band minus the clear gas's
   drop over the same height;
3. the same with rho_min = 0.05.

Run: ``python benchmarks/darcy_dilute.py``; prints the tables of docs/coupling.md
("Darcy in the dilute limit"). Nothing is asserted here.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from coupling_mesh import run_dict  # noqa: E402

from fvdem.coupling.mapping import void_fraction_3d  # noqa: E402
from fvdem.coupling.carman_kozeny import porosity_term  # noqa: E402
from fvdem.analysis.flux import section_flux  # noqa: E402

MU, D = 1.8e-5, 1e-3
W, H = 40, 60            # box, in d
DP = 1.0                 # Pa, bottom minus top


def darcy_case(rho_min, csv):
    case = {
        "case": {"title": "darcy dilute", "seed": 1},
        "domain": {"size": [W * D, H * D], "depth": D, "gravity": [0.0, 0.0]},
        "particles": {"diameter": D, "density": 2700.0, "file": "particles.csv"},
        "contact": {"stiffness": 100.0, "damping": 0.001},
        "fluid": {"model": "darcy", "cells": [W // 2, H // 2], "void_mapping": "slab",
                  "darcy": {"viscosity": MU, "rho_min": rho_min, "background_pressure": 1e5},
                  "boundaries": {"bottom": {"pressure": DP}, "top": {"pressure": 0.0},
                                 "left": "closed", "right": "closed"}},
        "time": {"dt": 1e-4, "end": 2e-3, "fluid_every": 1},
        "output": {"interval": 1e9},
    }
    return case, {"particles.csv": csv}


def grains_csv(xs, y):
    rows = "".join(f"{x},{y},0,0,{D / 2},1\n" for x in xs)
    return "x,y,vx,vy,radius,fixed\n" + rows


def formula(rho_min):
    """F / (3 pi mu d q) of a grain in gas at the cut-off (module docstring), Re -> 0."""
    eps = float(void_fraction_3d(1 - rho_min, "slab", D, D))
    kappa = (D / 2) ** 2 / 45 * float(porosity_term(eps))
    return D * np.pi * D**2 / 4 / (kappa * rho_min) / (3 * np.pi * D)


def measure(rho_min, spacing=None):
    y0 = 30.2 * D
    xs = [20.3 * D] if spacing is None else list(np.arange(0.5 * spacing, W, spacing) * D)
    case, files = darcy_case(rho_min, grains_csv(xs, y0))
    sim = run_dict(case, files, {})
    q = float(section_flux(sim, 0.5 * H * D)) / (W * D)
    fy = sim.particles.fluid_force[:, 1]
    f_sn = 3 * np.pi * MU * D * q      # Re = rho q d / mu ~ 1e-3 here: Stokes
    # pressure drop of the row: the x-mean pressure 10 d below and above it, less the
    # clear gas's drop over those 20 d (the gradient far above the row)
    g = sim.fluid.grid
    P = sim.fluid.pressure.mean(axis=0)
    yc = g.cell_centers()[1][0]
    below, above = np.interp(y0 - 10 * D, yc, P), np.interp(y0 + 10 * D, yc, P)
    grad_clear = (np.interp(55 * D, yc, P) - np.interp(45 * D, yc, P)) / (10 * D)
    dp_row = (below - above) + grad_clear * 20 * D
    balance = fy.sum() / (dp_row * W * D * D) if abs(dp_row) > 1e-12 * DP else np.inf
    return float(fy.mean() / f_sn), float(balance), len(xs)


def main():
    for rho_min in (0.25, 0.05):
        f, _, _ = measure(rho_min)
        print(f"\nrho_min = {rho_min:g}: lone grain F / F_Stokes(q) = {f:.3f} "
              f"(formula {formula(rho_min):.3f})\n")
        print("| spacing / d | 2-D solid fraction of a 1 d band | F / F_Stokes(q) per grain "
              "| sum F / (dP_row Lx D) |")
        print("|---|---|---|---|")
        for s in (1.05, 1.5, 2.0, 4.0, 8.0):
            f, bal, n = measure(rho_min, s)
            print(f"| {s:g} | {np.pi / 4 / s:.3f} | {f:.3f} | {bal:.3f} |")


if __name__ == "__main__":
    main()
