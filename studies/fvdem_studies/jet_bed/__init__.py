"""Penetration of a gas jet into a 2-D bed, against Merry (1975) (issue 20; cases/jet-bed).

J. M. D. Merry, "Penetration of vertical jets into fluidized beds", AIChE J. 21 (1975)
507-510, correlates the time-averaged penetration L of a vertical jet from an orifice of
diameter d0 at velocity u0 into a bed of grains d_p, rho_p, gas rho_g::

    L / d0 = 5.2 (rho_g d0 / (rho_p d_p))^0.3 [1.3 (u0^2 / (g d0))^0.2 - 1]

(round orifices into 3-D beds; here the orifice is a slot of width d0 in a slab, so the
comparison is of magnitude, docs/studies/jet-bed.md says how far it can go).

The measured L: the time-mean gas void fraction over the frames at t >= ``t_start`` (s)
in the cell columns above the jet patch; the jet's top is the lowest height above the
orifice where it falls below the midpoint between 1 and the bed's mean void fraction at
that height away from the jet (the columns a jet width or more beside it), linearly
interpolated between cell centres.

:data:`TOLERANCE` is the agreement asserted (tests/studies/test_jet_spout.py): the
measured L within a factor of two of Merry's, the looseness docs/studies/jet-bed.md
states for this comparison (a slot across the slab's depth against round orifices into
3-D beds; the threshold alone moves L by 0.55-0.95 of Merry's). :func:`figure` draws
the void fraction up the jet and beside it with both penetrations
(docs/studies/figures/jet-bed-penetration.png).

Command line::

    python -m fvdem_studies.jet_bed cases/jet-bed [--t-start 0.2] [--figure PNG]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import fvdem
from fvdem.grid.operators.faces import gas_side_faces

__all__ = ["TOLERANCE", "figure", "jet_penetration", "merry_penetration"]

#: L_measured / L_merry asserted within [1 / TOLERANCE, TOLERANCE] (module docstring)
TOLERANCE = 2.0


def merry_penetration(d0, u0, d_p, rho_p, rho_g, g=9.81) -> float:
    """Merry (1975) time-mean jet penetration L, m (module docstring)."""
    return d0 * 5.2 * (rho_g * d0 / (rho_p * d_p)) ** 0.3 * (
        1.3 * (u0 * u0 / (g * d0)) ** 0.2 - 1.0)


def _jet_patch(case, grid):
    """(first face, last face + 1, velocity) of the fastest velocity patch at the bottom."""
    spec = case.fluid.boundaries["bottom"]
    f = gas_side_faces(spec, grid, 1e9)
    w = f["inflow"]
    on = np.flatnonzero(w == w.max())
    return int(on[0]), int(on[-1]) + 1, float(w.max())


def jet_penetration(case_dir, t_start=0.2) -> dict:
    """Measured and correlated jet penetration of a finished run (module docstring).

    Returns
    -------
    dict: L_measured, L_merry (m), d0 (m), u0 (m/s), d_p (m), frames, eps_jet (the mean
    void fraction up the jet columns, (ny,)), eps_bed (beside the jet), y (cell centres).
    """
    r = fvdem.read(case_dir)
    case = fvdem.load_case(case_dir)
    ks = [k for k, t in enumerate(r.times) if t >= t_start - 1e-12]
    if not ks:
        raise ValueError(f"no output frame at t >= {t_start} s in {case_dir}")
    eps = np.mean([r.fluid(k)["void_fraction"] for k in ks], axis=0)
    from fvdem.grid.mesh import StaggeredGrid
    nx, ny = eps.shape
    grid = StaggeredGrid(nx, ny, *case.domain.size, tuple(case.domain.origin))
    i0, i1, u0 = _jet_patch(case, grid)
    d0 = (i1 - i0) * grid.dx
    width = i1 - i0
    beside = np.r_[0:max(i0 - width, 0), min(i1 + width, nx):nx]
    e_jet = eps[i0:i1].mean(axis=0)
    e_bed = eps[beside].mean(axis=0)
    y = grid.y_centers - grid.origin[1]
    thr = 0.5 * (1.0 + e_bed)
    below = np.flatnonzero(e_jet < thr)
    if below.size == 0 or below[0] == 0:
        L = float(y[0]) if below.size else math.nan
    else:
        k = below[0]
        a, b = e_jet[k - 1] - thr[k - 1], e_jet[k] - thr[k]
        L = float(y[k - 1] + (y[k] - y[k - 1]) * a / (a - b))
    d_p = case.mean_diameter
    rho_g = case.fluid.options.density
    g = abs(case.domain.gravity[1])
    return {"L_measured": L, "L_merry": merry_penetration(d0, u0, d_p, case.particles.density,
                                                          rho_g, g),
            "d0": d0, "u0": u0, "d_p": d_p, "frames": len(ks), "eps_jet": e_jet,
            "eps_bed": e_bed, "y": y}


def figure(res, path) -> None:
    """The mean void fraction up the jet's columns and beside them against the height
    above the orifice, with the measured penetration, Merry's and the band of
    :data:`TOLERANCE` (a PNG at ``path``)."""
    from fvdem_studies.plots import plt
    y = res["y"] * 1e3
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    ax.plot(res["eps_jet"], y, "o-", ms=3, label="over the jet's columns")
    ax.plot(res["eps_bed"], y, "s-", ms=3, label="a jet width or more beside it")
    ax.plot(0.5 * (1.0 + res["eps_bed"]), y, ":", color="grey", label="threshold (midpoint)")
    lm, lo = res["L_merry"] * 1e3, res["L_measured"] * 1e3
    ax.axhspan(lm / TOLERANCE, lm * TOLERANCE, color="tab:green", alpha=0.12,
               label=f"Merry (1975) x [1/{TOLERANCE:g}, {TOLERANCE:g}]")
    ax.axhline(lm, color="tab:green", label=f"Merry (1975): L = {lm:.3g} mm")
    ax.axhline(lo, color="tab:red", ls="--", label=f"measured: L = {lo:.3g} mm")
    ax.set_xlabel("time-mean gas void fraction")
    ax.set_ylabel("height above the orifice, mm")
    ax.set_ylim(0, min(float(y.max()), 120.0))
    ax.set_title(f"jet {res['u0']:.3g} m/s through {res['d0'] * 1e3:.3g} mm "
                 f"({res['frames']} frames)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--t-start", type=float, default=0.2)
    ap.add_argument("--figure", default=None, help="write the figure to this PNG")
    a = ap.parse_args(argv)
    res = jet_penetration(a.case, a.t_start)
    if a.figure:
        figure(res, a.figure)
    print(f"jet: d0 = {res['d0'] * 1e3:.3g} mm, u0 = {res['u0']:.3g} m/s, d_p = "
          f"{res['d_p'] * 1e3:.3g} mm; {res['frames']} frames from t = {a.t_start:g} s")
    print(f"penetration: measured {res['L_measured'] * 1e3:.3g} mm, Merry (1975) "
          f"{res['L_merry'] * 1e3:.3g} mm (ratio {res['L_measured'] / res['L_merry']:.3g})")
    print("y_mm  eps_jet  eps_beside")
    for yy, ej, eb in zip(res["y"], res["eps_jet"], res["eps_bed"]):
        if yy < 0.12:
            print(f"{yy * 1e3:5.1f}  {ej:.3f}  {eb:.3f}")


if __name__ == "__main__":
    main()
