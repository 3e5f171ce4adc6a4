"""Per-phase CPU time of a DEM step: every kernel the engine calls, timed by wrapping it.

numba's compiled loops are invisible to sampling profilers such as py-spy, so each kernel
entry point of :mod:`fvdem.particles.kernels`, :mod:`fvdem.particles.friction.kernels`
and :mod:`fvdem.particles.pairs.kernels` is wrapped with ``time.process_time`` for the
timed steps (after one untimed step), on the workload of ``benchmarks/dem.py``.

Usage::

    python benchmarks/dem_profile.py 10000 0      # N discs, friction mu (0: frictionless)
    python benchmarks/dem_profile.py 100000 0.5 --steps 200

Prints ns per particle-step for each kernel and the number of calls (list builds are
amortised over the steps); run with NUMBA_NUM_THREADS=1 for one-thread figures.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

KERNELS = {"particles.kernels": ("verlet_first", "hooke_pairs", "hooke_sums", "pack_rows",
                                 "build_cells", "gather", "max_disp2"),
           "particles.friction.kernels": ("verlet_first", "pair_forces", "grain_sums", "pack"),
           "particles.pairs.kernels": ("half_count", "half_fill", "grain_entries",
                                       "permute_rows", "canonical", "carry")}


def wrap(mod, name, tag, times):
    """Replace ``mod.name`` by a timed call that adds its CPU time to ``times[tag]``."""
    f = getattr(mod, name)

    def timed(*a, **k):
        t = time.process_time()
        r = f(*a, **k)
        times[tag] = times.get(tag, 0.0) + time.process_time() - t
        times[tag + "#"] = times.get(tag + "#", 0) + 1
        return r
    setattr(mod, name, timed)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("n", type=int)
    ap.add_argument("mu", type=float)
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args(argv)
    import importlib

    import dem  # benchmarks/dem.py: the workload
    times = {}
    for modname, names in KERNELS.items():
        mod = importlib.import_module(f"fvdem.{modname}")
        short = {"particles.kernels": "K", "particles.friction.kernels": "FK",
                 "particles.pairs.kernels": "PK"}[modname]
        for name in names:
            wrap(mod, name, f"{short}.{name}", times)
    # the engine and the friction pass hold the modules under these names
    import fvdem.particles.engine as E
    wrap(E.DEMEngine, "_build_list", "list build (total)", times)
    p, eng = dem.build(a.n, a.mu)
    eng.start(dem.DT)
    eng.step(dem.DT)
    times.clear()
    c0 = time.process_time()
    for _ in range(a.steps):
        eng.step(dem.DT)
    total = time.process_time() - c0

    def ns(s):
        return s / (a.n * a.steps) * 1e9
    print(f"N = {a.n}, mu = {a.mu:g}, {a.steps} steps: {ns(total):.1f} ns per particle-step "
          f"(CPU), {eng.builds - 1} list builds, load average {os.getloadavg()[0]:.1f}")
    for k in sorted(t for t in times if not t.endswith("#")):
        print(f"  {k:22s} {ns(times[k]):7.2f} ns   calls {times[k + '#']}")


if __name__ == "__main__":
    main()
