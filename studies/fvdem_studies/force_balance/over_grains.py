"""Seed Figs 4.2/4.3 against the pressure difference over the grains (issue 18 item 7).

The seed's test of the Darcy force (seed 4.1, eq. 4.1): at steady state the summed
vertical gas force on a layer of grains at rest equals the pressure drop times the
width (times the slab depth D here), ``sum F_y = -dP Lx D``. The seed sets the grains in
a row "to ensure the validity of the test ... The pressure difference over the particles
has to be the same", and plots (Figs 4.2: a block of chains, 4.3: one chain) the
deviation against the drop imposed between the boundaries. In the Darcy model the gas
outside the grains is held at the cut-off ``rho_min`` and has a finite permeability, so
it takes part of the imposed drop: the seed's measure mixes the force's error with the
empty gas's resistance. The force must balance the pressure difference *over the
grains*. :func:`over_grains` measures three drops for every layout, width, cut-off and
box size of the seed (:func:`fvdem.analysis.force_balance.force_balance`):

* ``imposed``: between the boundaries, as the seed (its figures);
* ``grains``: across the grains themselves, the row-mean cell-centre pressure
  interpolated linearly to their lowest and highest surface (y_min - r, y_max + r) and
  extrapolated from the nearest two rows where a surface lies in a boundary half-cell;
* ``support``: across the nodes the grains deposit on (the cell rows just below and
  above them: :func:`fvdem.analysis.force_balance.pressure_drop_across`), the discrete
  form of eq. 4.1, exact wherever those nodes are above ``rho_min``.

``python -m fvdem_studies.force_balance.over_grains`` writes ``force_balance_over_grains.csv``
and ``fig4_2_4_3_over_grains.png`` under docs/studies/figures/ (docs/studies/force-balance.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from fvdem_studies import checkout_root

BOXES = (10 / 9, 2.0, 2.5, 4.0, 5.0)     # l0 (seed 4.1)
WIDTHS = (40.0, 80.0, 160.0)            # l0
RHO_MIN = (0.05, 0.25)
LAYOUTS = ("block", "chain")
MEASURES = ("imposed", "grains", "support")


def drop_over_grains(model, particles):
    """Row-mean pressure at the grains' lowest surface minus at their highest, Pa."""
    g = model.grid
    y = np.asarray(particles.position)[:, 1]
    r = np.asarray(particles.radius)
    yc = g.origin[1] + (np.arange(g.ny) + 0.5) * g.dy
    P = np.asarray(model.pressure).mean(axis=0)

    def at(q):
        j = int(np.clip(np.searchsorted(yc, q) - 1, 0, g.ny - 2))
        t = (q - yc[j]) / g.dy
        return (1.0 - t) * P[j] + t * P[j + 1]

    return float(at((y - r).min()) - at((y + r).max()))


def over_grains(boxes=BOXES, widths=WIDTHS, rho_mins=RHO_MIN, layouts=LAYOUTS):
    """Rows (layout, width_l0, rho_min, box_l0, force_N, and per measure the drop x Lx D
    in N and the relative deviation ``error_<measure>`` of the summed force from it)."""
    from fvdem.analysis.force_balance import force_balance
    rows = []
    for layout in layouts:
        for width in widths:
            for rho_min in rho_mins:
                for box in boxes:
                    r = force_balance(box, layout, rho_min, width=width)
                    m, p = r["model"], r["particles"]
                    area = r["expected_boundaries"] / m.P0   # Lx D (dP = 1 P0)
                    exp = {"imposed": r["expected_boundaries"], "support": r["expected"],
                           "grains": drop_over_grains(m, p) * area}
                    row = {"layout": layout, "width_l0": width, "rho_min": rho_min,
                           "box_l0": round(box, 6), "force_N": r["force"]}
                    for k in MEASURES:
                        row[f"expected_{k}_N"] = exp[k]
                        row[f"error_{k}"] = r["force"] / exp[k] - 1.0
                    rows.append(row)
    return rows


def figure(rows, path, width=40.0):
    """Figs 4.2 (block) and 4.3 (chain): the deviation of the summed force against the
    box size, with the seed's drop (imposed) and the drop over the grains, both cut-offs
    (the seed's dotted line: rho_min = 0.05, solid: 0.25)."""
    from fvdem_studies import plots
    fig, axes = plots.figure(2, 4.4, 0.8)
    for ax, layout, no in zip(axes[0], LAYOUTS, ("4.2", "4.3")):
        for measure, col in (("imposed", "tab:blue"), ("grains", "tab:red"),
                             ("support", "0.5")):
            for rho_min, ls in ((0.05, ":"), (0.25, "-")):
                sel = [r for r in rows if r["layout"] == layout and r["rho_min"] == rho_min
                       and r["width_l0"] == width]
                ax.plot([r["box_l0"] for r in sel], [100 * r[f"error_{measure}"] for r in sel],
                        ls, marker="o" if ls == ":" else "s", ms=3, color=col,
                        label=f"dP {measure}, rho_min = {rho_min}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("box size / l0")
        ax.set_ylabel("(sum F - dP Lx D) / (dP Lx D)  [%]")
        ax.set_title(f"{layout}, L = {width:g} l0 (seed Fig. {no})", fontsize=9)
        ax.legend(fontsize=6)
    return plots.save(fig, path)


def study(out=None):
    """:func:`over_grains` for the seed's set; writes the CSV and the figure under ``out``
    (default docs/studies/figures)."""
    from fvdem_studies.runs import write_table
    out = Path(out) if out is not None else checkout_root() / "docs" / \
        "studies" / "figures"
    rows = over_grains()
    return rows, [write_table(out / "force_balance_over_grains.csv", rows),
                  figure(rows, out / "fig4_2_4_3_over_grains.png")]


def table(rows, width=40.0) -> str:
    """Markdown: the deviation (%) against each drop, a row per layout and cut-off, a
    column per box size (``width``)."""
    out = []
    for measure in MEASURES:
        out += [f"Against the drop **{measure}** (L = {width:g} l0):", "",
                "| layout | rho_min | " + " | ".join(f"box {b:.3g}" for b in BOXES) + " |",
                "|---|---:|" + "---:|" * len(BOXES)]
        for layout in LAYOUTS:
            for rho_min in RHO_MIN:
                sel = {float(r["box_l0"]): r for r in rows if r["layout"] == layout
                       and float(r["rho_min"]) == rho_min and float(r["width_l0"]) == width}
                out.append(f"| {layout} | {rho_min} | " + " | ".join(
                    f"{100 * float(sel[round(b, 6)][f'error_{measure}']):+.2f} %"
                    for b in BOXES) + " |")
        out.append("")
    spread = max(abs(float(a[f"error_{k}"]) - float(b[f"error_{k}"])) for k in MEASURES
                 for a in rows for b in rows
                 if (a["layout"], float(a["rho_min"]), float(a["box_l0"])) ==
                 (b["layout"], float(b["rho_min"]), float(b["box_l0"])))
    out.append(f"Largest difference between the widths 40, 80 and 160 l0: {100 * spread:.2g} %.")
    return "\n".join(out)


def main(argv=None):
    import csv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("--table", action="store_true",
                    help="print the tables of the committed CSV (runs nothing)")
    a = ap.parse_args(argv)
    if a.table:
        path = Path(a.out or checkout_root() / "docs" / "studies" /
                    "figures") / "force_balance_over_grains.csv"
        with open(path, newline="") as fh:
            print(table(list(csv.DictReader(fh))))
        return
    rows, paths = study(a.out)
    print(table(rows))
    for p in paths:
        print(p)


if __name__ == "__main__":
    main()
