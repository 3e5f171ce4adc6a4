"""The criteria of the regime map and the table they give (docs/studies/regimes.md).

Every boundary of the map is a measurement against one criterion: a force or a
permeability within :data:`TOL` of its reference. The lone-grain reference is the
isolated sphere's drag at the undisturbed slip, 3 pi mu d U (1 + 0.15 Re^0.687)
(Schiller & Naumann 1933); the bed reference is the model's own closure permeability at
the bed's mean void fraction (how far Ergun or Wen-Yu are from a real bed is the
closure's error, the same for every mesh, docs/studies/permeability.md); the Darcy rows'
reference is the seed's own force balance (eq. 4.1: the summed force equals the
pressure drop times the area).
"""

from __future__ import annotations

import numpy as np

from fvdem_studies.regimes import data

TOL = 0.05
#: a random bed's tolerance on its closure: a sample of finite height sits 3-5 % below
#: the closure at its mean void fraction (cells in series, smeared edges:
#: docs/studies/permeability.md), so 10 %; and the meshes within :data:`TOL` of each other
BED_TOL = 0.10
#: (model, coupling name of benchmarks/coupling_mesh.py, what it is)
ROWS = (("SIMPLE, inviscid", "cell", "seed coupling: cell-area void fraction, own cells' slip"),
        ("SIMPLE, inviscid", "smoothed", "Gaussian kernel (6 d) + undisturbed slip"),
        ("SIMPLE, inviscid", "smoothed-cell-slip", "Gaussian kernel (6 d), slip seen"),
        ("SIMPLE, inviscid", "seed", "seed coupling, closure on the 2-D area fraction"),
        ("SIMPLE, viscous", "viscous-cell", "seed coupling, viscous gas"),
        ("SIMPLE, viscous", "viscous-smoothed", "kernel + viscous undisturbed slip"),
        ("SIMPLE, viscous", "viscous-smoothed-cell-slip", "kernel, slip seen, viscous gas"))
#: uniform beds of the test suite, asserted on every CI run (test, what, where it holds)
SUITE = (
    ("SIMPLE, cell", "tests/physics/test_simple.py::test_fixed_bed_pressure_drop_is_ergun",
     "uniform lattice, 1 - eps = 0.29, cells 1.33 d, Re 10-400: Ergun's gradient within 1 %"),
    ("SIMPLE, cell",
     "tests/physics/test_simple.py::test_finite_bed_force_is_ergun_times_bed_volume",
     "uniform lattice between clear gas, 1 - eps = 0.52, cells = d, Re 13-535: 1e-6"),
    ("SIMPLE, cell", "tests/physics/test_simple_coupling.py::"
     "test_single_grain_reaches_drag_law_terminal_velocity",
     "one 0.1 mm grain on cells of 500 d, Re ~ 5: the closure's terminal velocity, 1 %"),
    ("SIMPLE, cell",
     "tests/physics/test_simple_fluidisation.py::test_ramp_fluidises_at_ergun_velocity",
     "packed bed one grain per cell (cells = d): U_mf of Ergun within 15 %"),
    ("Darcy",
     "tests/physics/test_permeability_darcy.py::test_uniform_sample_returns_carman_kozeny",
     "node-commensurate lattices, 2-D solid fraction 0.44, 0.79 (>= rho_min): CK, 1e-9"),
)


def passes(ratio, tol=TOL):
    """Boolean array: ``|ratio - 1| <= tol`` (NaN fails)."""
    r = np.asarray(ratio, float)
    return np.isfinite(r) & (np.abs(r - 1.0) <= tol)


def _fmt(values, unit=""):
    v = [f"{x:g}" for x in values]
    return (v[0] if len(v) == 1 else f"{v[0]}–{v[-1]}") + unit if v else "none"


def lone_text(lone, name=""):
    """One line: where a coupling's lone grain passes, per Re; 'pending' without data."""
    if lone is None:
        return "pending (no results file yet)" if name.startswith("viscous") else "not measured"
    ok = passes(lone["ratio"])
    cells = lone["cells"]
    every = [re for re, row in zip(lone["Re"], ok) if row.all()]
    parts = []
    if every:
        parts.append(f"Re {', '.join(f'{x:g}' for x in every)} on every cell "
                     f"{_fmt(cells, ' d')}")
    for re, row, rat in zip(lone["Re"], ok, lone["ratio"]):
        if row.all():
            continue
        lo, hi = np.nanmin(rat), np.nanmax(rat)
        where = f"only on {_fmt(cells[row], ' d')}" if row.any() else "on no cell"
        parts.append(f"Re {re:g} {where} ({lo:.2f}–{hi:.2f})")
    return "; ".join(parts)


def bed_text(rows, coupling):
    """One line: the cells on which a coupling's bed permeability passes, per porosity."""
    sel = [r for r in rows if r["coupling"] == coupling]
    if not sel:
        return "pending (no results file yet)" if coupling.startswith("viscous") else "not run"
    parts = []
    for phi in sorted({round(r["porosity_2d"], 2) for r in sel}):
        at = sorted((r for r in sel if round(r["porosity_2d"], 2) == phi),
                    key=lambda r: -r["cell_d"])
        good = [r["cell_d"] for r in at if passes(r["ratio_closure"], BED_TOL)]
        k = [r["ratio_closure"] for r in at]
        spread = max(k) / min(k) - 1.0
        rat = ", ".join(f"{r['ratio_closure']:.2f}" for r in at)
        cells = ", ".join(f"{r['cell_d']:g}" for r in at)
        where = ("cells " + ", ".join(f"{c:g}" for c in good) + " d") if good else "no cell"
        same = "within" if spread <= TOL else "not within"
        parts.append(f"porosity {phi:.2f}: {where} (κ/closure {rat} on {cells} d; meshes "
                     f"{same} 5 % of each other)")
    return "; ".join(parts)


def darcy_text(rows):
    """Darcy: the lone grain (closed form) and the sparse rows' force balance."""
    lone = data.darcy_lone_grain(0.25)
    out = [f"lone grain: F = {lone:.2f} × Stokes at ρ_min = 0.25, any d and cell (never)"]
    if rows:
        for rm in sorted({r["rho_min"] for r in rows}, reverse=True):
            sel = sorted((r for r in rows if r["rho_min"] == rm),
                         key=lambda r: -r["solid_fraction"])
            good = [r["solid_fraction"] for r in sel if passes(r["balance"])]
            bal = ", ".join(f"{r['balance']:.3g}" for r in sel)
            at = ", ".join(f"{r['solid_fraction']:.2f}" for r in sel)
            where = ", ".join(f"{x:.2f}" for x in good) if good else "none"
            out.append(f"rows at ρ_min = {rm:g}: eq. 4.1 within 5 % at band fraction "
                       f"{where} (ΣF/(ΔP·A) = {bal} at {at})")
    else:
        out.append("rows: pending (python -m fvdem_studies.regimes)")
    return out


def table(lone, beds, darcy_rows):
    """The Markdown table of the map: one row per (model, coupling)."""
    lines = ["| model | coupling | lone grain: force within 5 % of Schiller–Naumann "
             "(Re, cells) | random bed: κ within 10 % of the closure (cells / d) |",
             "|---|---|---|---|"]
    for model, name, what in ROWS:
        lines.append(f"| {model} | `{name}` ({what}) | {lone_text(lone.get(name), name)} | "
                     f"{bed_text(beds, name)} |")
    d = darcy_text(darcy_rows)
    lines.append(f"| Darcy (ρ_min = 0.25) | seed's halo deposit | {d[0]} | "
                 f"{'; '.join(d[1:])} |")
    return "\n".join(lines)


def suite_table():
    """The uniform-bed tests behind the map (asserted in CI)."""
    lines = ["| model | test | where it holds |", "|---|---|---|"]
    lines += [f"| {m} | `{t}` | {w} |" for m, t, w in SUITE]
    return "\n".join(lines)
