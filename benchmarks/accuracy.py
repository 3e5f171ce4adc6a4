"""Speed against accuracy on the falling layers (issue 10 item 7, seed 7.2).

The seed (7.2): "the Darcy model takes about 3-5 times as long as the SIMPLE model ...
a more detailed examination of running speed versus accuracy and stability for both
models could be useful". This script runs the two falling-layer cases
(``cases/darcy-falling-layer``: explicit and implicit Darcy; ``cases/simple-falling-layer``:
SIMPLE) across gas meshes (``fluid.cells``) and gas steps (``time.fluid_every`` DEM
steps per gas step; explicit Darcy with the fewest stable ``fluid.darcy.substeps``),
times every run and measures its error against a fine reference run of the same model.

Error (docs/performance.md, "Speed against accuracy"): at every sample time t_k (the
case's output interval: 1 tau for Darcy, 2.5 ms for SIMPLE) the distribution of the free
grains' centre heights is compared with the reference's by the Wasserstein-1 distance
W1(t_k) (the mean distance between the sorted heights: an ensemble measure, blind to
which grain is where), in grain diameters d; the error of a run is the RMS over the
samples, E = sqrt(mean_k W1(t_k)^2) / d. Also printed: the RMS difference of the mean
height and of the 5 % height (the front), in d. Individual grain paths diverge
chaotically; the floor below which errors mean nothing is the error of a second
reference run whose layer is shifted down by 1e-3 d (and, for Darcy, one with another
``case.seed``: another draw of the grain sizes).

Timing: every run in this one process, one after another, the methods interleaved
(load from other work hits them alike), one untimed first step (numba kernels); the
main thread's CPU time of the stepping is the figure compared (the cases step on one
thread; on an idle machine it equals the wall time, printed beside it). Runs cheaper
than ``--repeat-below`` s are repeated ``--repeat`` times and the fastest kept.

The plan (:func:`plan`): references on 60^2 cells (1 d; Darcy implicit with a gas step
every DEM step, SIMPLE every 5), their floors, two DEM-only runs (the DEM cost per step,
subtracted to give the gas cost per gas step), then for every method a mesh series at
the case's gas step and a gas-step series on 30^2 cells, a few points on 50^2, 60^2 and
80^2, explicit Darcy with 4x its sub-steps and with the seed's stepping (the DEM step
cut to the explicit gas limit). Both layers run until just before they land (END): a
first sweep to the Darcy case's end (30 tau) measured floors of 0.12 d dominated by the
chaotic landing. The full sweep, 57 runs, took 12 min of wall time on one thread at load
average 3-7 on 2 cores: nothing had to be trimmed for time.

Run: ``python benchmarks/accuracy.py`` (the full sweep), ``--quick`` (a smoke run of a
minute: shorter runs, few points), ``--resume`` (keep the runs of the checkpoint, run the
rest of the plan), ``--replot`` (no runs: plot and tables from the CSV), ``--table runs|matched``
(no runs: one table from the CSV, for docs/generate.py). Writes
``benchmarks/results/accuracy.csv`` (after every run), ``accuracy_w1.csv`` (W1 against
time), ``accuracy.checkpoint.pkl`` (every finished run with its heights; git-ignored) and
``docs/figures/accuracy.png`` (``--out``/``--plot`` to change) and prints two Markdown
tables: every run, and CPU time at matched error. Nothing here is asserted.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import pickle  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fvdem  # noqa: E402

CASES = {"explicit": "darcy-falling-layer", "implicit": "darcy-falling-layer",
         "simple": "simple-falling-layer"}
MODEL = {"explicit": "darcy", "implicit": "darcy", "simple": "simple"}
# phi / Phi is smallest at rho_s = rho_min: (1 - rho_min) = 0.75 of its value in an empty
# cell (phi = 1), the limit max_dt() computes; so h <= 0.75 max_dt holds for any grains
EXPLICIT_MARGIN = 0.75 * (1.0 - 1e-6)


@dataclass
class Config:
    """One run: a method on a mesh with a gas step, and its role in the study."""

    method: str                 # explicit | implicit | simple
    cells: int                  # gas cells along x and y
    fluid_every: int            # DEM steps per gas step
    substeps: float = 1.0       # explicit: multiple of the fewest stable sub-steps
    role: str = "sweep"  # sweep | reference | floor-shift | floor-seed | dem-only | seed-like
    extra: dict = field(default_factory=dict)

    @property
    def model(self) -> str:
        return MODEL[self.method]

    @property
    def label(self) -> str:
        s = f"{self.method} {self.cells}^2 every {self.fluid_every}"
        if self.method == "explicit" and self.substeps != 1:
            s += f" x{self.substeps:g} substeps"
        return s if self.role == "sweep" else f"{s} ({self.role})"


def _raw(method):
    return tomllib.loads((ROOT / "cases" / CASES[method] / "case.toml").read_text())


def shifted_layer(method, fraction=1e-3):
    """``particles.region`` of the case with every fill box moved down by ``fraction``
    of the mean grain diameter (in the case's own units): a tiny perturbation."""
    raw = _raw(method)
    d = raw["particles"]["diameter"]
    d = 0.5 * (d[0] + d[1]) if isinstance(d, list) else float(d)
    regions = []
    for reg in raw["particles"]["region"]:
        reg = dict(reg)
        x0, y0, x1, y1 = reg["box"]
        reg["box"] = [x0, y0 - fraction * d, x1, y1 - fraction * d]
        regions.append(reg)
    return regions


def overrides(cfg: Config, end=None) -> dict:
    """Dotted case overrides of a configuration (``end`` in the case's units)."""
    ov = {"fluid.cells": [cfg.cells, cfg.cells], "time.fluid_every": cfg.fluid_every}
    if cfg.model == "darcy":
        ov["fluid.darcy.scheme"] = cfg.method
    if end is not None:
        ov["time.end"] = end
    if cfg.role == "floor-shift":
        ov["particles.region"] = shifted_layer(cfg.method)
    if cfg.role == "floor-seed":
        ov["case.seed"] = int(_raw(cfg.method)["case"]["seed"]) + 1
    ov.update(cfg.extra)
    if cfg.role == "seed-like":  # the seed's stepping: DEM step = the explicit gas limit
        ov["time.dt"] = seed_dt(ov)
    if cfg.method == "explicit":
        ov["fluid.darcy.substeps"] = explicit_substeps(ov, cfg.substeps)
    return ov


def explicit_substeps(ov, factor=1.0) -> int:
    """The fewest sub-steps that keep explicit Darcy stable for any grains, times
    ``factor``: ceil(factor dt_gas / (0.75 max_dt)) (docs/darcy.md, stability)."""
    from fvdem.models.darcy.model import DarcyModel
    probe = dict(ov, **{"fluid.darcy.substeps": 10 ** 9})  # passes the load-time check
    case = fvdem.load_case(ROOT / "cases" / CASES["explicit"], overrides=probe)
    lim = DarcyModel.max_dt(case) * EXPLICIT_MARGIN
    return max(1, math.ceil(factor * case.time.dt * case.time.fluid_every / lim - 1e-9))


def seed_dt(ov) -> float:
    """The seed's time step for explicit Darcy (3.2.3: one explicit pressure update per
    DEM step): the stable explicit step for any grains, in the case's units (tau)."""
    from fvdem.models.darcy.model import DarcyModel
    probe = dict(ov, **{"fluid.darcy.substeps": 10 ** 9})
    case = fvdem.load_case(ROOT / "cases" / CASES["explicit"], overrides=probe)
    per_unit = case.time.end / float(probe.get("time.end", _raw("explicit")["time"]["end"]))
    return DarcyModel.max_dt(case) * EXPLICIT_MARGIN / per_unit


def run_once(cfg: Config, end=None):
    """Run one configuration; return its timing and the sorted free-grain heights.

    Returns dict: ``cpu`` and ``wall`` (s, the stepping after one untimed step),
    ``steps``, ``grains``, ``d`` (mean free-grain diameter, m), ``cell`` (gas cell, m),
    ``dt_gas`` (s),
    ``substeps``, ``times`` (K,) s and ``heights`` (list of K sorted arrays, m),
    ``status`` ("done" or the error's class and message).
    """
    case = fvdem.load_case(ROOT / "cases" / CASES[cfg.method], overrides=overrides(cfg, end))
    sim = fvdem.Simulation(case, write=False)
    dt = sim.dt
    every = max(1, int(round(float(case.output.interval) / dt)))
    n_samples = int(round(float(case.time.end) / (every * dt)))
    free = ~sim.particles.fixed
    out = {"steps": n_samples * every, "grains": int(sim.particles.n),
           "d": float(2 * sim.particles.radius[free].mean()), "dt_gas": dt * sim.fluid_every,
           "cell": float(case.domain.size[0]) / cfg.cells,
           "substeps": getattr(getattr(sim.fluid, "options", None), "substeps", 1)
           if cfg.method == "explicit" else 0, "times": [], "heights": [], "status": "done"}
    sim.step(1)  # kernels, the first neighbour list (untimed)
    c0, w0 = time.thread_time(), time.perf_counter()
    try:
        for k in range(n_samples):
            sim.step(every - (k == 0))
            out["times"].append(sim.time)
            out["heights"].append(np.sort(sim.particles.position[free, 1]))
    except fvdem.FvdemError as exc:  # unstable / not converged: a point of the study too
        out["status"] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:100]}"
        out["steps"] = max(1, int(round(sim.time / dt)))  # the steps it made
    out["cpu"], out["wall"] = time.thread_time() - c0, time.perf_counter() - w0
    return out


def wasserstein_1(a, b) -> float:
    """W1 distance of two 1-D samples (sorted arrays), in their units."""
    if len(a) == len(b):
        return float(np.mean(np.abs(a - b)))
    from scipy.stats import wasserstein_distance
    return float(wasserstein_distance(a, b))


def errors(run, ref) -> dict:
    """RMS over the common samples of W1, the mean-height and the 5 %-height differences,
    in mean grain diameters of the reference; NaN for a run that did not finish."""
    k = min(len(run["heights"]), len(ref["heights"]))
    if run["status"] != "done" or k == 0:
        return {"E_w1": math.nan, "E_mean": math.nan, "E_front": math.nan}
    w1, dm, df = [], [], []
    for a, b in zip(run["heights"][:k], ref["heights"][:k], strict=True):
        w1.append(wasserstein_1(a, b))
        dm.append(a.mean() - b.mean())
        df.append(np.percentile(a, 5) - np.percentile(b, 5))
    d = ref["d"]
    rms = lambda v: float(np.sqrt(np.mean(np.square(v)))) / d  # noqa: E731
    return {"E_w1": rms(w1), "E_mean": rms(dm), "E_front": rms(df)}


# -- the study ------------------------------------------------------------------------
# end of the runs, in the case's units: both layers up to just before they land, where the
# gas decides what happens and the runs are not yet chaotic. Darcy: 16 tau (fingers form
# from ~7 tau, the front reaches the floor at ~17 tau). A first full sweep to 30 tau (the
# whole case) gave a floor (shifted layer) growing from 0.001 d to 0.29 d after the landing,
# 0.12 d as an RMS: the landing and the settling of the bed are chaotic and would have hidden
# every gas-step error. SIMPLE: 0.165 s (it lands at 0.175 s; after that contacts, not the
# gas, decide, and the almost elastic bounce, restitution 0.974, is chaotic: floor 0.15 d
# against 0.003 d before).
END = {"darcy": 16.0, "simple": 0.165}
END_QUICK = {"darcy": 5.0, "simple": 0.03}
# the DEM-only baselines (the DEM cost per step, subtracted to give the gas cost per gas
# step): without its gas the Darcy layer falls freely and lands at ~11 tau at 11 sqrt(g l0),
# which its soft contacts (500 m g / l0) cannot stop (StabilityError): it runs to 8 tau,
# still falling as a block; the SIMPLE layer falls almost freely anyway (to 0.165 s, before
# it lands)
DEM_ONLY_END = {"darcy": 8.0, "simple": math.inf}


def plan(quick=False):
    """The runs: references, floors, DEM alone, then mesh and gas-step series per method."""
    C = Config
    if quick:
        refs = [C("implicit", 30, 5, role="reference"), C("implicit", 30, 5, role="floor-shift"),
                C("simple", 30, 10, role="reference"), C("simple", 30, 10, role="floor-shift")]
        series = {"explicit": [C("explicit", 15, 10), C("explicit", 20, 10)],
                  "implicit": [C("implicit", 15, 10), C("implicit", 20, 10),
                               C("implicit", 30, 20), C("implicit", 30, 100)],
                  "simple": [C("simple", 15, 20), C("simple", 30, 100)]}
    else:
        refs = [C("implicit", 60, 1, role="reference"), C("implicit", 60, 1, role="floor-shift"),
                C("implicit", 60, 1, role="floor-seed"),
                C("simple", 60, 5, role="reference"), C("simple", 60, 5, role="floor-shift")]
        series = {
            "explicit": [C("explicit", n, 10) for n in (15, 20, 30, 40, 60)]
            + [C("explicit", 30, k) for k in (1, 2, 5, 20, 50)]
            + [C("explicit", 30, 10, substeps=4.0), C("explicit", 30, 1, role="seed-like"),
               C("explicit", 60, 1), C("explicit", 50, 10)],
            "implicit": [C("implicit", n, 10) for n in (15, 20, 30, 40)]
            + [C("implicit", 30, k) for k in (1, 2, 5, 20, 50, 100)]
            + [C("implicit", 60, k) for k in (10, 20, 50)] + [C("implicit", 40, 20)]
            + [C("implicit", 50, 10), C("implicit", 50, 20), C("implicit", 80, 10)],
            "simple": [C("simple", n, 20) for n in (10, 15, 20, 30, 40, 60)]
            + [C("simple", 30, k) for k in (2, 5, 10, 50, 100, 500, 2000)]
            + [C("simple", 60, k) for k in (100, 500)] + [C("simple", 40, 100)]
            + [C("simple", 50, 20), C("simple", 50, 100), C("simple", 80, 20)],
        }
    dem = [C("implicit", 30, 10, role="dem-only"), C("simple", 30, 20, role="dem-only")]
    order = refs + dem
    longest = max(len(v) for v in series.values())
    for i in range(longest):  # the methods interleaved: load drifts hit all of them
        order += [v[i] for v in series.values() if i < len(v)]
    return order


def run_config(cfg, end, repeat=1, repeat_below=10.0):
    """:func:`run_once`, repeated while cheap; the fastest CPU and wall times kept."""
    if cfg.role == "dem-only":
        cfg = Config(cfg.method, cfg.cells, cfg.fluid_every, role=cfg.role,
                     extra={"fluid.model": "none"})
        end = min(end, DEM_ONLY_END[cfg.model])
    load = os.getloadavg()[0]
    r = run_once(cfg, end)
    for _ in range(repeat - 1):
        if r["cpu"] >= repeat_below or r["status"] != "done":
            break
        again = run_once(cfg, end)
        r["cpu"], r["wall"] = min(r["cpu"], again["cpu"]), min(r["wall"], again["wall"])
    r["load"] = load
    return r


def rows(cfgs, results):
    """One dict per run: settings, times, gas cost per gas step, errors (CSV columns)."""
    refs = {c.model: results[i] for i, c in enumerate(cfgs) if c.role == "reference"}
    dem = {c.model: results[i] for i, c in enumerate(cfgs) if c.role == "dem-only"}
    out = []
    for c, r in zip(cfgs, results, strict=True):
        tau = 1.4608e-3 if c.model == "darcy" else None  # s (docs/darcy.md, the seed's tau)
        n_gas = r["steps"] // c.fluid_every
        base = dem.get(c.model)
        gas_ms = (1e3 * (r["cpu"] - base["cpu"] * r["steps"] / base["steps"]) / n_gas
                  if base is not None and c.role != "dem-only" and r["status"] == "done"
                  else math.nan)
        e = (errors(r, refs[c.model]) if c.role != "dem-only" and c.model in refs
             else dict.fromkeys(("E_w1", "E_mean", "E_front"), math.nan))
        out.append({"method": "none" if c.role == "dem-only" else c.method,
                    "case": CASES[c.method], "role": c.role, "cells": c.cells,
                    "cell_d": r["cell"] / r["d"], "fluid_every": c.fluid_every,
                    "dt_gas_s": r["dt_gas"], "dt_gas_tau": r["dt_gas"] / tau if tau else math.nan,
                    "substeps": r["substeps"], "status": r["status"], "cpu_s": r["cpu"],
                    "wall_s": r["wall"], "ns_particle_step": 1e9 * r["cpu"] / (r["steps"]
                                                                            * r["grains"]),
                    "gas_ms_per_gas_step": gas_ms, **e, "load": r["load"]})
    return out


def floors(table) -> dict:
    """model -> {role: E_w1} of the floor runs."""
    out = {}
    for r in table:
        if r["role"].startswith("floor"):
            out.setdefault("darcy" if r["method"] != "simple" else "simple", {})[r["role"]] = \
                r["E_w1"]
    return out


def fmt(v, spec=".3g"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def markdown(table) -> str:
    """The table of every run (Markdown)."""
    lines = ["| method | role | cells | cell / d | every | dt_gas | substeps | CPU s | wall s "
             "| ns/particle-step | gas ms/step | E_w1 (d) | E_mean (d) | E_front (d) | status |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in table:
        dt = (f"{r['dt_gas_tau']:.3g} tau" if not math.isnan(r["dt_gas_tau"])
              else f"{r['dt_gas_s'] * 1e3:.3g} ms")
        lines.append(
            f"| {r['method']} | {r['role']} | {r['cells']}^2 | {r['cell_d']:.2f} | "
            f"{r['fluid_every']} | {dt} | {r['substeps'] or '-'} | {r['cpu_s']:.2f} | "
            f"{r['wall_s']:.2f} | {r['ns_particle_step']:.0f} | {fmt(r['gas_ms_per_gas_step'])} "
            f"| {fmt(r['E_w1'])} | {fmt(r['E_mean'])} | {fmt(r['E_front'])} | "
            f"{'ok' if r['status'] == 'done' else r['status'].split(':')[0]} |")
    return "\n".join(lines)


# errors E_w1 / d at which the methods are compared (Darcy's span 0.01-0.5 d, SIMPLE's
# 0.003-0.2 d)
TARGETS = (0.5, 0.32, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01, 0.005, 0.003)


def cheapest(table, method, target, roles=("sweep",)):
    """The finished run of ``method`` with E_w1 <= ``target`` and the least CPU time."""
    ok = [r for r in table if r["method"] == method and r["role"] in roles
          and r["status"] == "done" and r["E_w1"] <= target]
    return min(ok, key=lambda r: r["cpu_s"]) if ok else None


def matched(table) -> str:
    """CPU time at matched error (Markdown): per target error, each method's cheapest run
    that reaches it (mesh and gas step in brackets) and the ratios of those times; a target
    below the model's floor (the shifted reference layer) is marked "< floor"."""
    names = (("explicit", ("sweep",)), ("implicit", ("sweep",)), ("simple", ("sweep",)),
             ("explicit", ("seed-like",)))
    lines = ["| E_w1 <= (d) | explicit Darcy | implicit Darcy | SIMPLE | explicit, seed's "
             "stepping | explicit / implicit | explicit / SIMPLE | implicit / SIMPLE |",
             "|---:|---|---|---|---|---:|---:|---:|"]
    for e in TARGETS:
        best = [cheapest(table, m, e, roles) for m, roles in names]
        low = [e < floors(table).get(MODEL[m], {}).get("floor-shift", 0) for m, _ in names]
        cell = [("-" if b is None else f"{b['cpu_s']:.3g} s ({b['cells']}^2, every "
                 f"{b['fluid_every']})") + (" < floor" if lo else "")
                for b, lo in zip(best, low, strict=True)]
        ratio = [fmt(a["cpu_s"] / b["cpu_s"]) if a and b else "-"
                 for a, b in ((best[0], best[1]), (best[0], best[2]), (best[1], best[2]))]
        lines.append(f"| {e:g} | " + " | ".join(cell + ratio) + " |")
    return "\n".join(lines)


def pareto(points):
    """The points not beaten in both time and error, sorted by time."""
    best, out = math.inf, []
    for t, e in sorted(points):
        if e < best:
            out.append((t, e))
            best = e
    return out


def plot(table, path):
    """Three panels, log-log: CPU time against error (every run; lines: each method's
    Pareto front); error against the gas cell size at the case's gas step (the mesh
    series); error against the gas step in DEM steps on 30^2 cells (the gas-step series,
    runs that blew up marked at the top)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter
    colors = {"explicit": "tab:red", "implicit": "tab:blue", "simple": "tab:green"}
    style = {"explicit": "--s", "implicit": "-o", "simple": "-^"}
    names = {"explicit": "explicit Darcy", "implicit": "implicit Darcy", "simple": "SIMPLE"}
    every = {"explicit": 10, "implicit": 10, "simple": 20}  # the cases' gas steps
    fl = floors(table)
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 4.9))
    sweep = [r for r in table if r["role"] == "sweep"]
    for m, col in colors.items():
        pts = [(r["cpu_s"], r["E_w1"]) for r in sweep if r["method"] == m and r["E_w1"] > 0]
        if not pts:
            continue
        ax.scatter(*zip(*pts, strict=True), s=18, color=col, alpha=0.55)
        ax.plot(*zip(*pareto(pts), strict=True), style[m], ms=4, color=col, label=names[m])
        ref = [r["cpu_s"] for r in table if r["method"] == m and r["role"] == "reference"]
        if ref:
            ax.axvline(ref[0], color=col, ls=":", lw=0.8)
        ser = sorted((r["cell_d"], r["E_w1"]) for r in sweep if r["method"] == m
                     and r["fluid_every"] == every[m] and r["E_w1"] > 0)
        if ser:
            bx.plot(*zip(*ser, strict=True), style[m], ms=4, color=col)
        ser = sorted((r["fluid_every"], r["E_w1"]) for r in sweep if r["method"] == m
                     and r["cells"] == 30 and r["E_w1"] > 0)
        if ser:
            cx.plot(*zip(*ser, strict=True), style[m], ms=4, color=col)
        bad = [r["fluid_every"] for r in sweep if r["method"] == m and r["cells"] == 30
               and r["status"] != "done"]
        if bad:
            cx.plot(bad, [0.9] * len(bad), "x", ms=9, mew=2, color=col,
                    transform=cx.get_xaxis_transform())
    seed = [(r["cpu_s"], r["E_w1"]) for r in table if r["role"] == "seed-like" and r["E_w1"] > 0]
    if seed:
        ax.plot(*zip(*seed, strict=True), "*", ms=11, color="tab:red", ls="none",
                label="explicit Darcy, the seed's stepping (DEM step = gas limit)")
    for model, col in (("darcy", "tab:blue"), ("simple", "tab:green")):
        for role, ls in (("floor-shift", "--"), ("floor-seed", "-.")):
            v = fl.get(model, {}).get(role)
            if v:
                what = "layer shifted by 1e-3 d" if role == "floor-shift" else "another seed"
                for a in (ax, bx, cx):
                    a.axhline(v, color=col, ls=ls, lw=0.9,
                              label=f"{'Darcy' if model == 'darcy' else 'SIMPLE'} floor "
                                    f"({what})" if a is ax else None)
    ax.set(xscale="log", yscale="log", xlabel="run time, main-thread CPU s (dotted: the "
           "references)", ylabel="error E = RMS_t W1(heights) / d",
           title="speed against accuracy (lines: Pareto fronts)")
    bx.set(xscale="log", yscale="log", xlabel="gas cell size / grain diameter",
           ylabel="E / d", title="mesh series (Darcy every 10, SIMPLE every 20)")
    cx.set(xscale="log", yscale="log", xlabel="gas step / DEM step (time.fluid_every)",
           ylabel="E / d", title="gas-step series, 30^2 cells (x: blew up)")
    for a in (ax, bx, cx):
        a.grid(True, which="both", alpha=0.3)
    bx.set_xticks([0.75, 1, 1.5, 2, 3, 4, 6])
    bx.xaxis.set_major_formatter(ScalarFormatter())
    bx.xaxis.set_minor_formatter(NullFormatter())
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8,
               frameon=False)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def w1_series(cfgs, results):
    """One row per run and sample time: W1 against the model's reference, in d."""
    refs = {c.model: r for c, r in zip(cfgs, results, strict=False) if c.role == "reference"}
    return [{"method": c.method, "role": c.role, "cells": c.cells, "fluid_every": c.fluid_every,
             "time_s": t, "W1_d": wasserstein_1(h, refs[c.model]["heights"][k])
             / refs[c.model]["d"]}
            for c, r in zip(cfgs, results, strict=False)
            if c.role != "dem-only" and c.model in refs
            for k, (t, h) in enumerate(zip(r["times"], r["heights"], strict=False))
            if k < len(refs[c.model]["heights"])]


def write_csv(cfgs, results, out):
    """Write the table and the W1 series of the runs done so far (after every run)."""
    import pandas as pd
    done = [(c, r) for c, r in zip(cfgs, results, strict=True) if r is not None]
    cfgs, results = [c for c, _ in done], [r for _, r in done]
    table = rows(cfgs, results)
    pd.DataFrame(table).to_csv(out, index=False, float_format="%.6g")
    pd.DataFrame(w1_series(cfgs, results)).to_csv(out.with_name(out.stem + "_w1.csv"),
                                                  index=False, float_format="%.6g")
    return table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run: short runs, few points")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each cheap configuration")
    ap.add_argument("--repeat-below", type=float, default=10.0,
                    help="CPU s below which a configuration is repeated")
    ap.add_argument("--methods", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs of an interrupted sweep (its checkpoint) and go on")
    res = ROOT / "benchmarks" / "results"
    ap.add_argument("--out", type=Path, default=None,
                    help="CSV (default benchmarks/results/accuracy[-quick].csv)")
    ap.add_argument("--plot", type=Path, default=None,
                    help="PNG (default docs/figures/accuracy.png; "
                         "benchmarks/results/accuracy-quick.png with --quick)")
    ap.add_argument("--replot", action="store_true",
                    help="no runs: read the CSV, redraw the plot, print the tables")
    ap.add_argument("--table", choices=("runs", "matched"),
                    help="no runs, no plot: print one table from the CSV (docs/performance.md "
                         "includes them through docs/generate.py)")
    a = ap.parse_args(argv)
    tag = "-quick" if a.quick else ""
    out = a.out or res / f"accuracy{tag}.csv"
    png = a.plot or (res / "accuracy-quick.png" if a.quick
                     else ROOT / "docs" / "figures" / "accuracy.png")
    # every finished run (with its heights) is kept here (git ignores it): a crash or a
    # kill loses at most the run in progress, and --resume adds new points of the plan
    # to a finished sweep
    ckpt = out.with_name(out.stem + ".checkpoint.pkl")
    if a.replot or a.table:
        import pandas as pd
        table = pd.read_csv(out, keep_default_na=False, na_values=[""]).to_dict("records")
        for r in table:
            r["substeps"] = int(r["substeps"])
        if a.table:
            print(markdown(table) if a.table == "runs" else matched(table))
            return
        plot(table, png)
        print(markdown(table), matched(table), sep="\n\n")
        print(f"\nfloors (E_w1 of a perturbed reference, d): {floors(table)}")
        return
    end = END_QUICK if a.quick else END
    out.parent.mkdir(parents=True, exist_ok=True)
    cfgs = [c for c in plan(a.quick) if c.method in a.methods]
    results = [None] * len(cfgs)
    if a.resume and ckpt.exists():
        done = dict(pickle.loads(ckpt.read_bytes()))
        results = [done.get(c.label) for c in cfgs]
        print(f"resumed: {sum(r is not None for r in results)} runs from {ckpt}", flush=True)
    t0 = time.perf_counter()
    print(f"load average at start: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()}); "
          f"{len(cfgs)} runs; Darcy to {end['darcy']} tau, SIMPLE to {end['simple']} s",
          flush=True)
    for i, c in enumerate(cfgs):
        if results[i] is not None:
            continue
        r = results[i] = run_config(c, end[c.model], 1 if a.quick else a.repeat,
                                    a.repeat_below)
        ckpt.write_bytes(pickle.dumps([(x.label, y) for x, y in zip(cfgs, results, strict=True)
                                       if y is not None]))
        write_csv(cfgs, results, out)
        print(f"[{i + 1}/{len(cfgs)}] {c.label}: {r['status'].split(':')[0]}, CPU {r['cpu']:.2f} s"
              f", wall {r['wall']:.2f} s (load {r['load']:.1f}; {time.perf_counter() - t0:.0f} s "
              "so far)", flush=True)
    table = write_csv(cfgs, results, out)
    plot(table, png)
    print()
    print(markdown(table))
    print()
    print(matched(table))
    print(f"\nfloors (E_w1 of a perturbed reference, d): {floors(table)}")
    print(f"written: {out}, {out.with_name(out.stem + '_w1.csv')}, {png}; "
          f"{time.perf_counter() - t0:.0f} s in all, load average at end "
          f"{os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
