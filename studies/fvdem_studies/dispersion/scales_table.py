"""The scales study's outputs (``fvdem_studies.dispersion.scales``): its table, its figures
and the merging of new runs into the committed CSVs, all from the CSV rows.

A run of some of the study's runs (``--runs``) replaces their rows in
``dispersion_scales.csv`` and ``dispersion_scales_profiles.csv`` and keeps the others
(:func:`merged`), so a variant is added without rerunning the rest; the figures and the
table are drawn from the merged rows (:func:`figure`, :func:`table`).
"""

from __future__ import annotations

import numpy as np

from fvdem_studies.dispersion.figures import STYLE

#: the pairs of the figure and the table: (label, Darcy run, SIMPLE run)
PAIRS = (("seed's scales: Darcy 42 um, SIMPLE 4 mm", "darcy-seed", "simple-seed"),
         ("100 um, before: SIMPLE cell / cell", "darcy-matched", "simple-matched-cell"),
         ("100 um, after: SIMPLE smoothed / undisturbed", "darcy-matched", "simple-matched"),
         ("100 um, SIMPLE smoothed / cell (the bed recipe)", "darcy-matched",
          "simple-matched-bed"),
         ("100 um, dP held for both: SIMPLE smoothed / undisturbed", "darcy-matched",
          "simple-matched-dp"),
         ("100 um, dP held for both: SIMPLE smoothed / cell", "darcy-matched",
          "simple-matched-bed-dp"),
         ("100 um, dP held for both: SIMPLE smoothed / undisturbed, viscous",
          "darcy-matched", "simple-matched-dp-viscous"),
         ("100 um, inflow held for both: SIMPLE smoothed / undisturbed",
          "darcy-matched-q", "simple-matched"),
         ("100 um, inflow held for both: SIMPLE smoothed / cell",
          "darcy-matched-q", "simple-matched-bed"))


def committed(folder):
    """The rows of the committed CSVs under ``folder`` (scales, profiles; [] where none)."""
    import csv
    from pathlib import Path
    out = []
    for name in ("dispersion_scales.csv", "dispersion_scales_profiles.csv"):
        path = Path(folder) / name
        if not path.exists():
            out.append([])
            continue
        with open(path, newline="") as fh:
            out.append(list(csv.DictReader(fh)))
    return out


def merged(old, new, order) -> list:
    """The rows of ``old`` whose (run, total) is not in ``new``, and ``new``, sorted by the
    run's place in ``order`` (names; others last) and then by the total."""
    key = lambda r: (r["run"], int(float(r["total"])))  # noqa: E731
    fresh = {key(r) for r in new}
    rows = [r for r in old if key(r) not in fresh] + list(new)
    rank = {n: i for i, n in enumerate(order)}
    return sorted(rows, key=lambda r: (rank.get(r["run"], len(rank)), key(r)[1]))


def _profile(profiles, run, total):
    return [r for r in profiles if r["run"] == run and int(float(r["total"])) == total]


def figure(rows, profiles, total, path):
    """Seed Figs 6.5-6.10 at every pairing of :data:`PAIRS`: Darcy and SIMPLE on one plot,
    the grains exited once at y or higher against y (``rows``, ``profiles``: the CSVs')."""
    from fvdem_studies import plots
    by = {(r["run"], int(float(r["total"]))): r for r in rows}
    ncols = -(-len(PAIRS) // 2)
    fig, axes = plots.figure(ncols, 3.8, 0.85, nrows=2)
    for ax in axes.flat[len(PAIRS):]:
        ax.set_visible(False)
    for ax, (title, *names) in zip(axes.flat, PAIRS):
        for name in names:
            prof = _profile(profiles, name, total)
            if not prof or (name, total) not in by:
                continue
            s = by[(name, total)]
            col, ls = STYLE[name.split("-")[0]]
            how = "stop" if _done(s) else "FAILED (no free spot at the bottom)"
            y = [float(r["y0_d"]) for r in prof] + [float(prof[-1]["y1_d"])]
            ax.stairs([float(r["cumulative"]) for r in prof], y, color=col,
                      ls=ls if _done(s) else ":", lw=1.4,
                      label=f"{name} ({int(float(s['first_exits']))} exited, "
                            f"{how} {1e3 * float(s['t_end']):.3g} ms)")
        ax.set_xlabel("y (grain diameters)")
        ax.set_ylabel("grains exited once, at y or higher")
        ax.set_title(f"{total} grains: {title}", fontsize=7)
        ax.legend(fontsize=6)
    return plots.save(fig, path)


def _done(r) -> bool:
    return r.get("status", "done") in ("done", "")


def shape_gap(profiles, a, b, total) -> float:
    """Largest difference between two runs' cumulative profiles (``profiles`` rows of the
    profiles CSV), each divided by its number of exited grains."""
    def cum(run):
        c = np.array([float(r["cumulative"]) for r in _profile(profiles, run, total)])
        return c / c[0] if c.size and c[0] > 0 else c
    ca, cb = cum(a), cum(b)
    return float(np.abs(ca - cb).max()) if ca.size == cb.size and ca.size else float("nan")


def _exits(r) -> str:
    """The run's exits at its stop, or, for a run that failed, at its failure."""
    n = int(float(r["first_exits"]))
    return str(n) if _done(r) else f"{n} when it failed ({r['status'].rsplit(': ', 1)[-1]})"


def _drive(r) -> str:
    """The run's drive: the imposed pressure difference (Pa) or the inflow (m/s)."""
    dp = float(r.get("dp_imposed_Pa") or "nan")
    u = float(r.get("inflow_m_s") or "nan")
    return f"dP {dp:.4g} Pa" if dp == dp else (f"inflow {u:.4g} m/s" if u == u else "")


def table(rows, profiles=()) -> str:
    """Markdown: a row per run (grains, d, drive, coupling, stop, exits, the drive's
    response) and per pair (:data:`PAIRS`) the SIMPLE / Darcy ratio of the exits and, with
    ``profiles``, :func:`shape_gap`."""
    by = {(r["run"], int(float(r["total"]))): r for r in rows}
    out = ["| grains | run | d | drive | SIMPLE coupling | stop (ms) | stop (tau) "
           "| exited once | fraction of the mobile | median height (d) | dp (Pa) "
           "| flow (U0) | gas force on the mobile / their weight | wall (s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (name, total), r in by.items():
        coup = f"{r['coupling']} / {r['slip']}" if r["coupling"] else ""
        out.append(f"| {total} | {name} | {float(r['d_m']) * 1e6:.4g} um | {_drive(r)} | "
                   f"{coup} | {1e3 * float(r['t_end']):.3g} | "
                   f"{float(r['t_end_tau']):.4g} | "
                   f"{_exits(r)} | {float(r['exited_fraction']):.3f} | "
                   f"{float(r['median_height_d']):.3g} | {float(r['dp_Pa']):.4g} | "
                   f"{float(r['flux_U0']):.3g} | {float(r['force_over_weight']):.3g} | "
                   f"{float(r['wall_s']):.0f} |")
    out += ["", "| grains | pairing | Darcy | SIMPLE | SIMPLE / Darcy | largest gap of the "
            "normalised cumulative curves |", "|---|---|---|---|---|---|"]
    for total in sorted({t for _, t in by}):
        for label, a, b in PAIRS:
            if (a, total) in by and (b, total) in by:
                ra, rb = by[(a, total)], by[(b, total)]
                if not (_done(ra) and _done(rb)):
                    out.append(f"| {total} | {label} | {_exits(ra)} | {_exits(rb)} | "
                               f"no stop | |")
                    continue
                na, nb = int(float(ra["first_exits"])), int(float(rb["first_exits"]))
                gap = shape_gap(profiles, a, b, total)
                out.append(f"| {total} | {label} | {na} | {nb} | {nb / na:.2f} | "
                           f"{'' if gap != gap else f'{gap:.3f}'} |")
    return "\n".join(out)
