"""The SIMPLE falling layer's wall currents with the seed's cell-averaged grain velocity.

The seed (4.2.1, after Figs 4.11-4.14) names the cause of the strong upward gas currents
by the walls of its SIMPLE falling layer: "the fluid is affected by the average velocity
of the particles. Near the walls this velocity will be lower than in the centre, since
the particles on the wall will drag it down with their contribution. This results in
enabling the fluid to more easily flow up along the walls". The seed's drag (seed 2.2.2,
eq. 2.20) uses U, "the particle velocity vector averaged in a cell"; fvdem's default uses
each grain's own velocity. ``[fluid.simple.coupling] grain_velocity = "cell-average"``
is the seed's (:func:`fvdem.models.simple.exchange.cell_averaged_velocity`: the fixed wall
grains count at rest).

:func:`profile` runs a case in memory and averages, over the fall, the gas's superficial
upward velocity across the width over the rows the layer occupies (the grains between
its 15 % and 85 % heights), in the columns of the gas cells; :func:`study` does it for
both values of the key on ``cases/simple-falling-layer`` and writes
``falling_layer_wall_currents.csv`` / ``.png`` under docs/studies/figures/::

    python -m fvdem_studies.falling_layer.wall_currents [CASE] [--until 0.15]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from fvdem_studies import checkout_root

OPTIONS = ("own", "cell-average")
KEY = "fluid.simple.coupling.grain_velocity"


def profile(case_dir, overrides=None, start=0.03, until=0.15):
    """Mean superficial upward gas velocity per cell column over the layer's rows.

    Parameters
    ----------
    case_dir : a SIMPLE falling-layer case (fixed grains as side walls).
    overrides : dotted overrides (e.g. ``{KEY: "cell-average"}``).
    start, until : the averaging window, s (the fall, before the layer lands).

    Returns
    -------
    dict: x (column centres, m), q (mean superficial upward velocity per column, m/s),
    v_layer (mean fall velocity of the free grains, m/s, negative), wall (mean q of the
    outermost column each side), middle (mean q of the middle half of the columns),
    contrast (wall - middle), samples, wall_s (the run, s).
    """
    import fvdem
    t0 = time.perf_counter()
    case = fvdem.load_case(case_dir, overrides)
    sim = fvdem.Simulation(case, write=False)
    p, g = sim.particles, sim.fluid.grid
    free = ~np.asarray(p.fixed, bool)
    acc, vl, n = np.zeros(g.nx), [], 0
    while sim.time < until - 1e-12:
        sim.step(case.time.fluid_every)
        if sim.time < start:
            continue
        y = p.position[free, 1]
        lo, hi = np.percentile(y, [15, 85])
        j0 = int(np.clip((lo - g.origin[1]) // g.dy, 0, g.ny - 1))
        j1 = int(np.clip((hi - g.origin[1]) // g.dy, j0, g.ny - 1))
        qy = sim.fluid.face_flux()[1]               # (nx, ny + 1): superficial, m/s
        acc += qy[:, j0:j1 + 2].mean(axis=1)
        vl.append(float(p.velocity[free, 1].mean()))
        n += 1
    q = acc / max(n, 1)
    mid = slice(g.nx // 4, g.nx - g.nx // 4)
    wall, middle = 0.5 * (q[0] + q[-1]), float(q[mid].mean())
    return {"x": g.origin[0] + (np.arange(g.nx) + 0.5) * g.dx, "q": q,
            "v_layer": float(np.mean(vl)) if vl else float("nan"), "wall": float(wall),
            "middle": middle, "contrast": float(wall - middle), "samples": n,
            "wall_s": time.perf_counter() - t0}


def study(case_dir="cases/simple-falling-layer", out=None, start=0.03, until=0.15,
          overrides=None):
    """:func:`profile` with ``grain_velocity`` = own (default) and cell-average; writes
    the CSV (a row per column) and the figure under ``out`` (docs/studies/figures)."""
    from fvdem_studies import plots
    from fvdem_studies.runs import write_table
    out = Path(out) if out is not None else checkout_root() / "docs" / \
        "studies" / "figures"
    res = {o: profile(case_dir, {**(overrides or {}), KEY: o}, start, until) for o in OPTIONS}
    rows = [{"x_m": float(x), **{f"q_{o.replace('-', '_')}": float(res[o]["q"][i])
                                 for o in OPTIONS}}
            for i, x in enumerate(res[OPTIONS[0]]["x"])]
    paths = [write_table(out / "falling_layer_wall_currents.csv", rows)]
    fig, axes = plots.figure(1, 5.0, 0.6)
    ax = axes[0][0]
    for o, style in zip(OPTIONS, ("o-", "s--")):
        r = res[o]
        ax.plot(r["x"] * 1e3, r["q"], style, ms=3,
                label=f"grain_velocity = {o}: wall {r['wall']:.3g}, middle {r['middle']:.3g} "
                      f"m/s (layer {r['v_layer']:.3g} m/s)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("superficial upward gas velocity\nover the layer's rows (m/s)")
    ax.set_title(f"SIMPLE falling layer, mean over {start:g}-{until:g} s (seed 4.2.1)",
                 fontsize=9)
    ax.legend(fontsize=6)
    paths.append(plots.save(fig, out / "falling_layer_wall_currents.png"))
    return {"results": res, "paths": paths}


def table(rows) -> str:
    """Markdown from the CSV rows (a row per column): per option the upward superficial gas
    velocity in the left and right wall columns, the middle half, and wall - middle."""
    out = ["| grain_velocity | left wall column (m/s) | right wall column (m/s) | middle half "
           "(m/s) | wall - middle (m/s) |", "|---|---|---|---|---|"]
    for o in OPTIONS:
        q = np.array([float(r[f"q_{o.replace('-', '_')}"]) for r in rows])
        mid = q[len(q) // 4: len(q) - len(q) // 4].mean()
        out.append(f"| {o} | {q[0]:.4f} | {q[-1]:.4f} | {mid:.4f} | "
                   f"{0.5 * (q[0] + q[-1]) - mid:.4f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true",
                    help="print the table of the committed CSV (runs nothing)")
    ap.add_argument("case", nargs="?", default="cases/simple-falling-layer")
    ap.add_argument("--start", type=float, default=0.03)
    ap.add_argument("--until", type=float, default=0.15)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.table:
        import csv
        path = Path(a.out or checkout_root() / "docs" / "studies" /
                    "figures") / "falling_layer_wall_currents.csv"
        with open(path, newline="") as fh:
            print(table(list(csv.DictReader(fh))))
        return
    r = study(a.case, a.out, a.start, a.until)
    for o, m in r["results"].items():
        print(f"grain_velocity = {o:12s}: wall columns {m['wall']:.4g} m/s, middle "
              f"{m['middle']:.4g} m/s, contrast {m['contrast']:.4g} m/s, layer "
              f"{m['v_layer']:.4g} m/s ({m['samples']} samples, {m['wall_s']:.0f} s)")
    for p in r["paths"]:
        print(p)


if __name__ == "__main__":
    main()
