"""The measurements behind the regime map, read from the files that hold them.

* lone grain (SIMPLE): ``benchmarks/results/coupling_mesh_<coupling>.csv``, written by
  ``python benchmarks/coupling_mesh.py`` (one fixed 1 mm grain in a uniform upflow of
  air, the total gas force over Schiller-Naumann's isolated-sphere drag, against Re and
  the cell size; docs/coupling.md). Every coupling whose file exists is read; the viscous
  gas's (``viscous-*``) are "pending" until their files exist;
* permeability against the mesh (SIMPLE beds): ``docs/studies/figures/permeability_mesh.csv``
  (``python -m fvdem_studies.permeability.mesh``) and
  ``benchmarks/results/coupling_mesh_<coupling>_perm.csv``;
* Darcy in the dilute limit: the lone grain's force in gas at the cut-off, in closed form
  (:func:`darcy_lone_grain`; ``benchmarks/darcy_dilute.py`` measures the same 2.880), and
  the sparse rows of ``benchmarks/darcy_dilute.py`` (:func:`darcy_rows`, run here: a few
  seconds of Darcy steps).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np

from fvdem_studies.runs import read_table
from fvdem_studies import checkout_root

ROOT = checkout_root()
RESULTS = ROOT / "benchmarks" / "results"
FIGURES = ROOT / "docs" / "studies" / "figures"
#: the lone-grain couplings of benchmarks/coupling_mesh.py, by gas model
INVISCID = ("cell", "smoothed", "smoothed-cell-slip")
VISCOUS = ("viscous-cell", "viscous-smoothed", "viscous-smoothed-cell-slip")
MU, RHO_G = 1.8e-5, 1.205          # air, Pa s and kg/m^3
#: fvdem_studies.permeability.mesh's variants under the lone-grain couplings' names
MESH_NAMES = {"cell": "cell", "smoothed": "smoothed-cell-slip", "seed": "seed",
              "viscous-cell": "viscous-cell", "viscous-smoothed": "viscous-smoothed-cell-slip"}


def lone_grain(name, results=RESULTS):
    """``{"Re": (nr,), "cells": (nc,) in d, "ratio": (nr, nc), "change": (nr, nc)}`` of one
    coupling's lone-grain file, or None when the file does not exist."""
    path = Path(results) / f"coupling_mesh_{name}.csv"
    if not path.exists():
        return None
    rows = read_table(path)
    cells = [k for k in rows[0] if k.endswith("d") and not k.startswith("change")]
    return {"Re": np.array([r["Re"] for r in rows], float),
            "cells": np.array([float(c[:-1]) for c in cells]),
            "ratio": np.array([[r[c] for c in cells] for r in rows], float),
            "change": np.array([[float(r[f"change_{c}"]) for c in cells] for r in rows]),
            "path": path}


def bed_permeability(results=RESULTS, figures=FIGURES, d=0.004):
    """Rows ``{coupling, porosity_2d, cell_d, ratio_closure, source}``: SIMPLE kappa of a
    random bed over its closure's own permeability at the bed's mean void fraction (the
    mesh study's couplings under the lone-grain names, :data:`MESH_NAMES`; a benchmark's
    ``_perm`` file for every other coupling)."""
    from fvdem.analysis.permeability import closure_permeability
    out = []
    mesh = Path(figures) / "permeability_mesh.csv"
    if mesh.exists():
        for r in read_table(mesh):
            out.append({"coupling": MESH_NAMES.get(r["variant"], r["variant"]),
                        "porosity_2d": 1.0 - r["fraction"], "cell_d": r["cell_d"],
                        "ratio_closure": r["ratio_closure"], "source": mesh})
    studied = {r["coupling"] for r in out}
    for path in sorted(Path(results).glob("coupling_mesh_*_perm.csv")):
        name = path.name[len("coupling_mesh_"):-len("_perm.csv")]
        if name in studied:             # the mesh study has it, on more meshes and samples
            continue
        eps = 1.0 - 0.14 * 2.0 / 3.0        # benchmarks/coupling_mesh.py: fill 0.14, D = d
        cl = float(closure_permeability(eps, d, MU))
        for r in read_table(path):
            out.append({"coupling": name, "porosity_2d": 0.86, "cell_d": r["cell_d"],
                        "ratio_closure": r["kappa"] / cl, "source": path})
    return out


def darcy_lone_grain(rho_min=0.25, mapping="slab"):
    """F / F_Stokes(q) of a lone grain in the Darcy gas (docs/coupling.md, "Darcy in the
    dilute limit"): ``D A mu q / (kappa(rho_min) rho_min)`` over ``3 pi mu d q``, with the
    slab depth D = d; independent of d, q and the cells."""
    from fvdem.analysis.permeability import carman_kozeny
    from fvdem.coupling.mapping import void_fraction_3d
    d = 1.0
    eps = float(void_fraction_3d(1.0 - rho_min, mapping, d, d))
    kappa = float(carman_kozeny(eps, d))
    return d * math.pi * d**2 / 4.0 / (kappa * rho_min) / (3.0 * math.pi * d)


def darcy_benchmark():
    """``benchmarks/darcy_dilute.py`` as a module, or None when this checkout has none.

    Importing it imports ``benchmarks/coupling_mesh.py``, which registers a constant drag
    closure for its own use; the registry is put back as it was, so that nothing else in
    this process (the case reference, its allowed closures) sees it.
    """
    path = ROOT / "benchmarks" / "darcy_dilute.py"
    if not path.exists():
        return None
    import sys

    from fvdem.coupling import drag
    saved = dict(drag.CLOSURES)
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    spec = importlib.util.spec_from_file_location("darcy_dilute", path)
    mod = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(mod)
    finally:
        drag.CLOSURES.clear()
        drag.CLOSURES.update(saved)
    return mod


def darcy_rows(spacings=(1.05, 1.5, 2.0, 4.0, 8.0), rho_mins=(0.25, 0.05)):
    """``[{rho_min, spacing, solid_fraction, force_over_stokes, balance}]`` of sparse rows of
    fixed grains in the Darcy gas, by ``benchmarks/darcy_dilute.py``'s ``measure``
    (balance: summed force over the row's pressure drop x area, 1 when the seed's eq. 4.1
    holds). None when the benchmark is not in this checkout."""
    mod = darcy_benchmark()
    if mod is None:
        return None
    out = []
    for rho_min in rho_mins:
        for s in spacings:
            f, bal, _ = mod.measure(rho_min, s)
            out.append({"rho_min": rho_min, "spacing": s, "solid_fraction": math.pi / 4 / s,
                        "force_over_stokes": f, "balance": bal})
    return out


def terminal_reynolds(d, rho_p=2700.0, rho_g=RHO_G, mu=MU, g=9.81):
    """Re = rho_g U d / mu of a sphere of diameter ``d`` (m) settling alone at its terminal
    velocity U in the gas (Schiller-Naumann drag, Re < 1000): the grain size behind a
    Reynolds number of the map."""
    from scipy.optimize import brentq
    weight = (rho_p - rho_g) * g * math.pi * d**3 / 6.0

    def f(re):
        return 3.0 * math.pi * mu * d * (re * mu / (rho_g * d)) * (1 + 0.15 * re**0.687) - weight
    return brentq(f, 1e-9, 1e5)
