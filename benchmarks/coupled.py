"""Coupled runs against the DEM alone (issues 7, 18): ns per particle-step and their ratio.

Each ready coupled case runs to the time of the issue's table with its gas model, with
each gas coupling of ``--coupling`` (the SIMPLE cases' ``[fluid.simple.coupling]``,
docs/coupling.md; the Darcy case has one coupling and runs once) and with
``fluid.model = "none"``, in the same process, alternately (so that load from other
work on a shared machine hits all alike), ``--repeat`` times each; the best run of each
is reported. One untimed DEM step (and blow-up check) before the clock starts loads the
numba kernels: with an empty numba cache nothing compiles in the timed part. Where the
model keeps ``timings`` (docs/performance.md) the gas time is split into deposition,
assembly, solve and coupling, and given per gas step. The ratio is given from wall times
and from the main thread's CPU times (the cases step on one thread): on a machine shared
with other work the CPU-time ratio is the steadier figure.

With more than one coupling a second table gives one SIMPLE gas step alone of each
SIMPLE case (CPU time, the couplings alternately in one process, best of
``--gas-repeat``; ``coupling_mesh.gas_step_cost``) and its ratio to the ``cell``
coupling's: the issue-18 budget is 1.3x (the whole runs' gas seconds also differ by the
trajectories, which the couplings change).

Couplings: ``cell`` (the seed's, default), ``smoothed`` (the kernel with the slip seen:
docs/coupling.md's recipe for beds, which all three cases are), ``smoothed-undisturbed``
(the kernel with the undisturbed-slip estimate: the recipe for dilute grains).

Run: ``python benchmarks/coupled.py [--cases tsuji ...] [--repeat 2] [--coupling cell
smoothed smoothed-undisturbed] [--md FILE] [--csv FILE]``. Prints Markdown tables;
nothing here is asserted. docs/coupling.md ("Cost") includes
benchmarks/results/coupled_coupling.md, written by ``python benchmarks/coupled.py
--repeat 3 --coupling cell smoothed smoothed-undisturbed --md
benchmarks/results/coupled_coupling.md --csv benchmarks/results/coupled_coupling.csv``.
"""

from __future__ import annotations

import os

# the cases step on one thread (below 4000 grains, docs/performance.md); coupling_mesh,
# imported for the gas step alone, pins NUMBA_NUM_THREADS too, which must not change later
if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from fragment import tee  # noqa: E402  (benchmarks/fragment.py, beside this script)

import fvdem  # noqa: E402
from fvdem.tools.sweep.cli import positive_int  # noqa: E402  (argparse type: an integer >= 1)

# case, end time in the case's units, label
CASES = {
    "tsuji": ("tsuji-fluidized-bed", 0.3, "0.3 s"),
    "darcy": ("darcy-falling-layer", 8.0, "8 tau"),
    "simple": ("simple-falling-layer", 0.1, "0.1 s"),
}


#: ``--coupling``: the SIMPLE cases' coupling overrides (docs/coupling.md)
COUPLINGS = {
    "cell": {},
    "smoothed": {"fluid.simple.coupling.void_fraction": "smoothed"},
    "smoothed-undisturbed": {"fluid.simple.coupling.void_fraction": "smoothed",
                             "fluid.simple.coupling.slip": "undisturbed"},
}
SIMPLE_CASES = ("tsuji", "simple")   # the cases with a [fluid.simple.coupling]


def one_run(cdir, end, model=None, extra=None):
    """Wall time and ns per particle-step of one run to ``end``; gas timings if any."""
    ov = {"time.end": end, **(extra or {})}
    if model is not None:
        ov["fluid.model"] = model
        if model == "none":
            ov["output.probe"] = []  # the gas probes need a gas model; nothing is written
    case = fvdem.load_case(cdir, overrides=ov)
    sim = fvdem.Simulation(case, write=False)
    n_steps = int(round(case.time.end / case.time.dt))
    sim.step(1)  # numba kernels, first neighbour list (untimed)
    sim.engine.health(1.0)  # and the blow-up check's kernel, first used at step check_every
    t_before = dict(getattr(sim.fluid, "timings", {}) or {})
    t0, c0 = time.perf_counter(), time.thread_time()
    sim.step(n_steps - 1)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    tm = getattr(sim.fluid, "timings", {}) or {}
    gas = {k: tm[k] - t_before.get(k, 0.0) for k in tm}
    per = 1e9 / max((n_steps - 1) * sim.particles.n, 1)
    every = int(getattr(case.time, "fluid_every", 1) or 1)
    return {"wall": wall, "ns": wall * per, "cpu_ns": cpu * per, "steps": n_steps - 1,
            "n": sim.particles.n, "gas": gas, "gas_steps": (n_steps - 1) // every}


def gas_ms(run):
    """Gas milliseconds per gas step of a run (wall, the model's timings), or None."""
    g, n = run["gas"], run["gas_steps"]
    return 1e3 * sum(g.values()) / n if g and n else None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--repeat", type=positive_int, default=1, help="runs of each (best kept)")
    ap.add_argument("--coupling", nargs="+", choices=list(COUPLINGS), default=["cell"],
                    help="SIMPLE cases: the gas couplings to run (docs/coupling.md)")
    ap.add_argument("--gas-repeat", type=positive_int, default=15,
                    help="gas steps alone of each coupling (best kept; with 2+ couplings)")
    ap.add_argument("--md", type=Path, metavar="FILE",
                    help="also write the tables to FILE (benchmarks/results/coupled.md is "
                         "the one docs/performance.md includes, coupled_coupling.md the one "
                         "of docs/coupling.md)")
    ap.add_argument("--csv", type=Path, metavar="FILE", help="also write the rows to FILE")
    a = ap.parse_args(argv)
    cmd = "python benchmarks/coupled.py " + " ".join(argv if argv is not None else sys.argv[1:])
    couplings = list(dict.fromkeys(a.coupling))
    rows = []
    with tee(a.md, cmd):
        print(f"load average at start: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()})\n")
        print("| case (to) | coupling | grains | steps | coupled ns | no gas ns | ratio "
              "| ratio of CPU times | gas ms per gas step | gas s: deposition / assembly / "
              "solve / coupling |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---|")
        for key in a.cases:
            name, end, label = CASES[key]
            cdir = ROOT / "cases" / name
            runs = couplings if key in SIMPLE_CASES else ["-"]
            best = {}
            for _ in range(a.repeat):   # alternately: no gas, then every coupling
                for c in ["none", *runs]:
                    r = (one_run(cdir, end, "none") if c == "none"
                         else one_run(cdir, end, extra=COUPLINGS.get(c)))
                    b = best.setdefault(c, dict(r))
                    if r["ns"] < b["ns"]:
                        b.update({k: v for k, v in r.items() if k != "cpu_ns"})
                    b["cpu_ns"] = min(b["cpu_ns"], r["cpu_ns"])
            n = best["none"]
            for c in runs:
                r = best[c]
                g = r["gas"]
                split = " / ".join(f"{g[k]:.2f}" if k in g else "-"
                                   for k in ("deposition", "assembly", "solve", "coupling"))
                gm = gas_ms(r)
                row = {"case": name, "to": label, "coupling": c if c != "-" else "(Darcy)",
                       "grains": r["n"], "steps": r["steps"], "coupled_ns": round(r["ns"], 1),
                       "nogas_ns": round(n["ns"], 1), "ratio_wall": round(r["ns"] / n["ns"], 3),
                       "ratio_cpu": round(r["cpu_ns"] / n["cpu_ns"], 3),
                       "gas_ms_per_step": None if gm is None else round(gm, 3)}
                rows.append(row)
                print(f"| {name} ({label}) | {row['coupling']} | {r['n']} | {r['steps']} | "
                      f"{r['ns']:.0f} | {n['ns']:.0f} | {row['ratio_wall']:.2f} | "
                      f"{row['ratio_cpu']:.2f} | {'-' if gm is None else f'{gm:.2f}'} | "
                      f"{split} |", flush=True)
        simple = [k for k in a.cases if k in SIMPLE_CASES]
        if len(couplings) > 1 and simple:
            from coupling_mesh import gas_step_cost  # benchmarks/coupling_mesh.py, beside
            print(f"\nOne gas step alone (CPU ms, best of {a.gas_repeat}, the couplings "
                  "alternately in one process; the deposition alone likewise)\n")
            print("| case | coupling | gas step ms | over cell's | outer iterations per step "
                  "| deposition ms | over cell's |")
            print("|---|---|---:|---:|---:|---:|---:|")
            for key in simple:
                t = gas_step_cost(a.gas_repeat, CASES[key][0],
                                  {c: COUPLINGS[c] for c in couplings}, quiet=True)
                ref = t.get("cell")
                for c in couplings:
                    x = t[c]
                    over = (x["s"] / ref["s"], x["deposition"] / ref["deposition"]) if ref \
                        else (float("nan"),) * 2
                    print(f"| {CASES[key][0]} | {c} | {x['s'] * 1e3:.2f} | {over[0]:.2f} | "
                          f"{x['iterations']:.1f} | {x['deposition'] * 1e3:.2f} | "
                          f"{over[1]:.2f} |", flush=True)
                    for row in rows:
                        if row["case"] == CASES[key][0] and row["coupling"] == c:
                            row.update(gas_step_cpu_ms=round(x["s"] * 1e3, 3),
                                       gas_step_over_cell=round(over[0], 3),
                                       outer_iterations=round(x["iterations"], 2),
                                       deposition_cpu_ms=round(x["deposition"] * 1e3, 3),
                                       deposition_over_cell=round(over[1], 3))
        print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
    if a.csv is not None:
        write_csv(a.csv, rows)


def write_csv(path, rows):
    """The rows (dicts) as CSV, the union of their keys as the header."""
    import csv
    keys = list(dict.fromkeys(k for r in rows for k in r))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
