"""Do the gas models' pressure solvers converge on long, thin cells? (issue 21, probe 12)

``fvdem check --set 'fluid.cells=[1000000, 2]'`` on a 2:1 box (cells of aspect ratio 1e6)
ran 323 s and then failed its first AMG solve. This script measures where the solvers
stop: the ``bed`` test case (a fixed square-lattice bed of 4 mm grains in an 88 x 176
mm box, gas flowing up at 0.01 m/s; tests/conftest.py; Darcy implicit) on meshes of 2
cells across one axis and as many as the aspect ratio asks along the other, cells long
in x (``[2, n]``) and in y (``[n, 2]``), for each pressure solver of each model; three
gas steps each, the mesh check (``fvdem.case.checks.MAX_CELL_ASPECT``) lifted.

Printed: one row per (model, solver, aspect, orientation): converged or the failure, the
pressure solver's Krylov iterations per solve (0 for a fresh band factorisation), and
the wall seconds of the three gas steps (an upper bound on a loaded machine). The limit
``MAX_CELL_ASPECT`` (300) is the largest aspect ratio measured at which every solver
of both models converged (table: benchmarks/results/sliver_cells.md). ::

    python benchmarks/sliver_cells.py                 # both models, both solvers
    python benchmarks/sliver_cells.py --aspects 100 1000 --models simple
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import tomli_w

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

SOLVER_KEY = {"simple": "pressure_solver", "darcy": "solver"}


def case_dir(root, model, cells, solver):
    from conftest import BASES, _merge_dotted
    raw = _merge_dotted(BASES["bed"], {"time.end": 0.01, "fluid.model": model,
                                       "fluid.cells": list(cells)})
    raw["fluid"].setdefault(model, {})[SOLVER_KEY[model]] = solver
    if model == "darcy":
        raw["fluid"]["darcy"].update(background_pressure=101325.0, scheme="implicit")
    d = Path(root) / f"{model}-{solver}-{cells[0]}x{cells[1]}"
    d.mkdir()
    (d / "case.toml").write_text(tomli_w.dumps(raw))
    return d


def trial(root, model, cells, solver, gas_steps=3):
    import fvdem
    import fvdem.linsolve.solver as ls
    from fvdem.run.simulation import Simulation
    its = []
    real = ls.LinearSolver.solve

    def counted(self, A, b, x0=None):
        x, info = real(self, A, b, x0)
        if self.symmetric:  # the pressure (correction) solve
            its.append(info.iterations)
        return x, info
    ls.LinearSolver.solve = counted
    try:
        case = fvdem.load_case(case_dir(root, model, cells, solver))
        sim = Simulation(case, write=False)
        t0 = time.perf_counter()
        sim.step(case.time.fluid_every * gas_steps)
        return "converged", its, time.perf_counter() - t0
    except fvdem.FvdemError as exc:
        return f"FAILED: {str(exc).split(';')[0][:90]}", its, float("nan")
    finally:
        ls.LinearSolver.solve = real


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", default=["simple", "darcy"])
    ap.add_argument("--solvers", nargs="+", default=["direct", "amg"])
    ap.add_argument("--aspects", nargs="+", type=float,
                    default=[1, 10, 100, 300, 1000, 3000, 10000])
    a = ap.parse_args(argv)
    import fvdem.case.checks as checks
    checks.MAX_CELL_ASPECT = float("inf")  # measure past the limit
    print("| model | solver | aspect | cells | result | iterations per pressure solve | "
          "3 gas steps, s |")
    print("|---|---|---:|---|---|---|---:|")
    with tempfile.TemporaryDirectory() as root:
        for model in a.models:
            for solver in a.solvers:
                for aspect in a.aspects:
                    # bed: 88 x 176 mm; [n, 2]: dy/dx = n; [2, n]: dx/dy = n / 4
                    for cells in ((int(aspect), 2), (2, int(4 * aspect))):
                        if aspect == 1 and cells[0] != 2:
                            cells = (10, 20)
                        elif aspect == 1:
                            continue
                        result, its, wall = trial(root, model, cells, solver)
                        mean = f"{sum(its) / len(its):.1f} (max {max(its)})" if its else "-"
                        print(f"| {model} | {solver} | {aspect:g} | {cells[0]} x {cells[1]} | "
                              f"{result} | {mean} | {wall:.2f} |", flush=True)


if __name__ == "__main__":
    main()
