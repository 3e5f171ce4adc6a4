"""The regime map's figure: lone-grain maps (Re x cell size), beds and Darcy rows."""

from __future__ import annotations

import numpy as np

from fvdem_studies import plots
from fvdem_studies.regimes import data
from fvdem_studies.regimes.classify import BED_TOL, TOL, passes

#: the lone-grain panels: (coupling, title)
LONE_PANELS = (("cell", "SIMPLE inviscid, seed coupling (cell)"),
               ("smoothed", "SIMPLE inviscid, kernel + undisturbed slip"),
               ("viscous-smoothed", "SIMPLE viscous, kernel + viscous slip"))
GRAINS = (20e-6, 42e-6, 1e-4, 3e-4, 1e-3)      # m: the top axis (terminal Re in air)


def _lone_panel(ax, lone, title):
    """F / F_SN on the measured (Re, cell) grid, one square each (black edge: within 5 %)."""
    ax.set_title(title, fontsize=8)
    if lone is None:
        ax.text(0.5, 0.5, "pending\n(no benchmarks/results file yet)", ha="center",
                va="center", transform=ax.transAxes, fontsize=9, color="grey")
        ax.set_xticks([])
        ax.set_yticks([])
        return
    re, cells, r = lone["Re"], lone["cells"], lone["ratio"]
    im = ax.imshow(np.log10(np.clip(r.T, 1e-2, 1e2)), origin="lower", cmap="coolwarm",
                   vmin=-1, vmax=1, aspect="auto")
    ok = passes(r)
    for i in range(re.size):
        for j in range(cells.size):
            ax.text(i, j, f"{r[i, j]:.2f}", ha="center", va="center", fontsize=6)
            if ok[i, j]:
                ax.add_patch(plots.plt.Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False,
                                                 ec="k", lw=1.5))
    ax.set_xticks(range(re.size), [f"{x:g}" for x in re], fontsize=7)
    ax.set_yticks(range(cells.size), [f"{c:g}" for c in cells], fontsize=7)
    ax.set_xlabel("grain Reynolds number Re = rho U d / mu")
    ax.set_ylabel("gas cell size / d")
    cb = plots.plt.colorbar(im, ax=ax, shrink=0.8)
    cb.set_label("log10 F / F_SN (black edge: within 5 %)", fontsize=6)
    # the grain size whose terminal Re in air is that Re, on the same (index) axis
    top = ax.twiny()
    top.set_xlim(ax.get_xlim())
    lre = np.log10(re)
    ticks = [(np.interp(np.log10(data.terminal_reynolds(d)), lre, np.arange(re.size)), d)
             for d in GRAINS if lre[0] <= np.log10(data.terminal_reynolds(d)) <= lre[-1]]
    top.set_xticks([t for t, _ in ticks],
                   [f"{d * 1e6:g} µm" if d < 1e-3 else f"{d * 1e3:g} mm" for _, d in ticks],
                   fontsize=6)
    top.set_xlabel("sphere (2700 kg/m^3) with that terminal Re in air", fontsize=6)


def _bed_panel(ax, beds):
    style = {"cell": ("tab:red", "o"), "smoothed-cell-slip": ("tab:blue", "s"),
             "seed": ("k", "^")}
    for name in sorted({b["coupling"] for b in beds if not b["coupling"].startswith("viscous")}):
        col, m = style.get(name, ("tab:green", "D"))
        for phi, ls in ((0.73, "--"), (0.86, "-")):
            sel = sorted((b for b in beds if b["coupling"] == name
                          and abs(b["porosity_2d"] - phi) < 0.02
                          and "permeability_mesh" in str(b["source"])),
                         key=lambda b: b["cell_d"])
            if sel:
                ax.loglog([b["cell_d"] for b in sel], [b["ratio_closure"] for b in sel], ls,
                          color=col, marker=m, label=f"{name}, porosity {phi:.2f}")
    ax.axhspan(1 - BED_TOL, 1 + BED_TOL, color="0.85")
    ax.set_xlabel("gas cell size / d")
    ax.set_ylabel("kappa (eq. 5.3) / the closure's bed kappa")
    ax.set_title("SIMPLE inviscid, random beds (seed 5.3)", fontsize=8)
    ax.legend(fontsize=6)


def _darcy_panel(ax, rows):
    ax.set_title("Darcy, rows of fixed grains (cells 2 d)", fontsize=8)
    ax.axhspan(1 - TOL, 1 + TOL, color="0.85")
    ax.axhline(data.darcy_lone_grain(0.25), color="tab:red", ls=":",
               label="lone grain F / F_Stokes, rho_min 0.25")
    if rows:
        for rm, col in ((0.25, "tab:red"), (0.05, "tab:blue")):
            sel = sorted((r for r in rows if r["rho_min"] == rm), key=lambda r: r["solid_fraction"])
            x = [r["solid_fraction"] for r in sel]
            ax.semilogy(x, [r["balance"] for r in sel], "o-", color=col,
                        label=f"sum F / (dP_row A), rho_min {rm:g}")
            ax.semilogy(x, [r["force_over_stokes"] for r in sel], "s--", color=col, mfc="none",
                        label=f"F per grain / F_Stokes, rho_min {rm:g}")
    else:
        ax.text(0.5, 0.5, "pending", transform=ax.transAxes, ha="center")
    ax.set_yscale("log")
    ax.set_xlabel("2-D solid fraction of a 1 d band (row spacing d..8 d)")
    ax.set_ylabel("ratio (1 = the reference)")
    ax.legend(fontsize=5)


def figure(lone, beds, darcy_rows, path):
    """Two rows of three panels; returns the saved path."""
    fig, axes = plots.figure(3, 3.6, 0.85, nrows=2)
    for ax, (name, title) in zip(axes[0], LONE_PANELS):
        _lone_panel(ax, lone.get(name), title)
    _bed_panel(axes[1, 0], beds)
    viscous = [b for b in beds if b["coupling"].startswith("viscous")]
    ax = axes[1, 1]
    if viscous:
        for name, col in zip(sorted({b["coupling"] for b in viscous}),
                             ("tab:orange", "tab:cyan", "tab:green")):
            for phi in sorted({round(b["porosity_2d"], 2) for b in viscous}):
                sel = sorted((b for b in viscous if b["coupling"] == name
                              and round(b["porosity_2d"], 2) == phi), key=lambda b: b["cell_d"])
                if sel:
                    ax.plot([b["cell_d"] for b in sel], [b["ratio_closure"] for b in sel],
                            "--" if phi < 0.8 else "-", color=col, marker="o",
                            label=f"{name}, porosity {phi:.2f}")
        ax.set_xscale("log")
        ax.legend(fontsize=6)
        ax.axhspan(1 - BED_TOL, 1 + BED_TOL, color="0.85")
    else:
        ax.text(0.5, 0.5, "pending\n(viscous permeability\nnot measured yet)", ha="center",
                va="center", transform=ax.transAxes, fontsize=9, color="grey")
    ax.set_xlabel("gas cell size / d")
    ax.set_ylabel("kappa / the closure's bed kappa")
    ax.set_title("SIMPLE viscous, random beds (seed 5.3)", fontsize=8)
    _darcy_panel(axes[1, 2], darcy_rows)
    return plots.save(fig, path)
