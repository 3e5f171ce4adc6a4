"""A 2-D spouted bed against the minimum spouting velocity of Mathur & Gishler (1955).

K. B. Mathur, P. E. Gishler, "A technique for contacting gases with coarse solid
particles", AIChE J. 1 (1955) 157-164, correlate the minimum spouting velocity (the
superficial gas velocity over the column) of cylindrical columns of diameter D_c with an
orifice D_i and a bed of height H::

    U_ms = (d_p / D_c) (D_i / D_c)^(1/3) sqrt(2 g H (rho_p - rho_g) / rho_g)

Applied here to a slab, with the column's width W for D_c and the orifice's width d0 for
D_i, and the flow per unit depth conserved: the jet velocity at U_ms is U_ms W / d0 (a 3-D
round orifice would need U_ms (D_c / D_i)^2: the correlation's geometry is not this one,
docs/studies/spouted-bed.md says what the comparison can mean).

:func:`run_spout` runs the case (no files written) at a jet velocity and measures, over
t >= ``t_start``, the time-mean void fraction up the orifice's columns and beside them,
the bed's surface (the height where the mean void fraction a jet width or more beside the
jet passes 0.75), whether the jet's columns stay open (mean void fraction above 0.75, the
same mark) from the orifice to that surface: a spout, and the mean height of the highest
grain over the orifice (the fountain's top when it spouts).

The model's minimum spouting jet is bracketed by the runs of docs/studies/spouted-bed.md
between :data:`BRACKET` times the correlation's (12.7 m/s does not spout, 17.3 m/s
does: 2.2-3 x); tests/studies/test_jet_spout.py asserts that bracket at its two ends
(1.6 x: no spout, 3 x: a spout), i.e. U_ms of the model within (1.6, 3] x Mathur &
Gishler's translated by the flow per unit depth. That is a statement of the disagreement
with a correlation fitted to another geometry, not an agreement (the docs page).
:func:`figure` draws the void fraction up the orifice of each run
(docs/studies/figures/spouted-bed-spout.png).

Command line::

    python -m fvdem_studies.spouted_bed cases/spouted-bed [--factors 0.6 1.6] [--figure PNG]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import fvdem
from fvdem.grid.operators.faces import gas_side_faces

__all__ = ["BRACKET", "figure", "mathur_gishler", "mathur_gishler_jet", "run_spout"]

#: the jet velocities, in multiples of Mathur & Gishler's, that bracket the model's
#: minimum spouting jet: the lower does not spout, the upper does (module docstring)
BRACKET = (1.6, 3.0)


def mathur_gishler(d_p, width, d0, height, rho_p, rho_g, g=9.81) -> float:
    """Mathur & Gishler (1955) minimum spouting velocity, m/s superficial over the column."""
    return (d_p / width) * (d0 / width) ** (1.0 / 3.0) * math.sqrt(
        2.0 * g * height * (rho_p - rho_g) / rho_g)


def _orifice(case, grid):
    f = gas_side_faces(case.fluid.boundaries["bottom"], grid, 1e9)
    on = np.flatnonzero(f["inflow"] > 0)
    return int(on[0]), int(on[-1]) + 1


def mathur_gishler_jet(case, height=None) -> dict:
    """Mathur & Gishler's U_ms of ``case`` (m/s over the column) and the jet velocity at
    the orifice that carries it (the flow per unit depth conserved); ``height`` H (m,
    default the initial stack's top). Keys: ums, jet, height, d0, width."""
    from fvdem.grid.mesh import StaggeredGrid
    g = StaggeredGrid(*case.fluid.cells, *case.domain.size, tuple(case.domain.origin))
    i0, i1 = _orifice(case, g)
    d0, width = (i1 - i0) * g.dx, g.lx
    h = height if height is not None else float(
        case.initial["position"][:, 1].max() + case.initial["radius"].max())
    ums = mathur_gishler(case.mean_diameter, width, d0, h, case.particles.density,
                         case.fluid.options.density)
    return {"ums": ums, "jet": ums * width / d0, "height": h, "d0": d0, "width": width}


def run_spout(case_dir, jet_velocity, t_start=0.15, every=0.01, callback=None) -> dict:
    """Run ``case_dir`` with the orifice patch at ``jet_velocity`` (m/s); measures above.
    ``callback``: an object with ``schedule(sim)`` and ``__call__(sim)`` (e.g.
    :class:`fvdem_studies.balance.Balance`), called on its schedule during the run."""
    base = fvdem.load_case(case_dir)
    patches = base.fluid.boundaries["bottom"].to_toml()
    k = next(i for i, p in enumerate(patches) if "velocity" in p)
    patches[k] = {**patches[k], "velocity": [0.0, float(jet_velocity)]}
    case = fvdem.load_case(case_dir, {"fluid.boundaries.bottom": patches})
    sim = fvdem.Simulation(case, write=False)
    g = sim.fluid.grid
    i0, i1 = _orifice(case, g)
    n_every = max(int(round(every / sim.dt)), 1)
    acc, frames, top = np.zeros(g.shape), 0, []
    cb = callback.schedule(sim).n if callback is not None else None  # its step interval
    while sim.time < case.time.end - 1e-12:
        k = sim.step_count
        nxt = (k // n_every + 1) * n_every  # the next frame; the callback's steps between
        while cb is not None and (k // cb + 1) * cb <= nxt:
            sim.step((k // cb + 1) * cb - k)
            callback(sim)
            k = sim.step_count
        if nxt > k:
            sim.step(nxt - k)
        if sim.time >= t_start - 1e-12:
            acc += sim.fluid.void_fraction
            frames += 1
            x, y = sim.particles.position.T
            over = (x > g.origin[0] + i0 * g.dx) & (x < g.origin[0] + i1 * g.dx)
            top.append(float(y[over].max()) if over.any() else 0.0)
    eps = acc / max(frames, 1)
    width = i1 - i0
    beside = np.r_[0:max(i0 - width, 0), min(i1 + width, g.nx):g.nx]
    e_jet, e_bed = eps[i0:i1].mean(axis=0), eps[beside].mean(axis=0)
    y = g.y_centers - g.origin[1]
    dense = np.flatnonzero(e_bed < 0.75)
    surface = float(y[dense[-1]]) if dense.size else 0.0
    below = y <= surface
    open_col = bool(np.all(e_jet[below] > 0.75)) if below.any() else False
    return {"jet_velocity": float(jet_velocity), "surface": surface, "spout": open_col,
            "frames": frames, "eps_jet": e_jet, "eps_bed": e_bed, "y": y,
            "fountain_mean_top": float(np.mean(top)) if top else 0.0,
            "d0": width * g.dx, "width": g.lx}


def figure(runs, mg, path) -> None:
    """The time-mean void fraction over the orifice against height for each run of
    ``runs`` (:func:`run_spout` results), labelled with the jet as a multiple of
    Mathur & Gishler's ``mg`` (:func:`mathur_gishler_jet`) and the verdict; the bed's
    surface of each run dotted (a PNG at ``path``)."""
    from fvdem_studies.plots import plt
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    for r in runs:
        f = r["jet_velocity"] / mg["jet"]
        line, = ax.plot(r["eps_jet"], r["y"] * 1e3, "o-", ms=3,
                        label=f"jet {r['jet_velocity']:.3g} m/s ({f:.2g} x): "
                              + ("spout" if r["spout"] else "no spout"))
        ax.axhline(r["surface"] * 1e3, color=line.get_color(), ls=":", lw=1)
    ax.axvline(0.75, color="grey", ls="--", lw=1, label="spout criterion 0.75")
    ax.set_xlabel("time-mean void fraction over the orifice")
    ax.set_ylabel("height, mm")
    ax.set_ylim(0, 110)
    ax.set_title(f"Mathur & Gishler (1955): U_ms = {mg['ums']:.3g} m/s over the column\n"
                 f"= a jet of {mg['jet']:.3g} m/s (H = {mg['height'] * 1e3:.3g} mm, flow per "
                 "depth kept); dotted: bed surface", fontsize=8)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--factors", type=float, nargs="+", default=[0.6, 1.6],
                    help="jet velocities as multiples of Mathur & Gishler's")
    ap.add_argument("--height", type=float, default=None,
                    help="bed height H for the correlation, m (default: the settled "
                         "bed's surface of the first run)")
    ap.add_argument("--figure", default=None, help="write the figure to this PNG")
    a = ap.parse_args(argv)
    case = fvdem.load_case(a.case)
    mg = mathur_gishler_jet(case, a.height)
    h, width, d0, ums, jet_ms = mg["height"], mg["width"], mg["d0"], mg["ums"], mg["jet"]
    print(f"Mathur & Gishler (1955): H = {h * 1e3:.3g} mm, W = {width * 1e3:.3g} mm, d0 = "
          f"{d0 * 1e3:.3g} mm: U_ms = {ums:.3g} m/s over the column = jet {jet_ms:.3g} m/s")
    runs = []
    from fvdem_studies.balance import Balance
    for f in a.factors:
        b = Balance()
        r = run_spout(a.case, f * jet_ms, callback=b)
        runs.append(r)
        print(f"   gas volume balance: worst |residual| {b.worst_gas():.3g} of the inflow over "
              f"{len(b.gas)} gas steps; grains {sorted(set(b.count))}, total mass "
              f"{'the same bits' if len(set(b.mass)) == 1 else 'CHANGED'} every gas step")
        print(f"jet {r['jet_velocity']:.3g} m/s ({f:g} x): spout {'yes' if r['spout'] else 'no'}"
              f", bed surface {r['surface'] * 1e3:.3g} mm, highest grain over the orifice "
              f"{r['fountain_mean_top'] * 1e3:.3g} mm (mean of {r['frames']} frames)")
        print("   y_mm eps_jet eps_beside: " + "; ".join(
            f"{yy * 1e3:.0f} {ej:.2f} {eb:.2f}" for yy, ej, eb in
            zip(r["y"], r["eps_jet"], r["eps_bed"]) if yy < 0.1))
    if a.figure:
        figure(runs, mg, a.figure)


if __name__ == "__main__":
    main()
