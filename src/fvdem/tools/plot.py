"""Monitor plots of a case: ``fvdem plot CASE``.

PNG figures of the ``postProcessing/`` series into ``CASE/plots/``, made with
matplotlib's Agg backend (no display needed), from what :func:`fvdem.read` reads,
so a finished or a running case can be plotted:

* ``energy.png``: kinetic energy (log scale) and the change of kinetic +
  potential energy since the start (dissipation by the dashpots, seed eq. 2.2);
* ``overlaps.png``: the largest overlap (fraction of the smaller radius; the
  blow-up limit ``time.max_overlap``) and the number of contacts;
* ``gas_solver.png``: every gas-solver residual (log scale) and iteration count;
* ``pressure_drop.png``: the gas pressure drop across the domain, with the bed
  weight per area W / (Lx D) where free grains are carried by the gas (a fluidised
  bed's mean pressure drop equals it by the momentum balance);
* ``probes.png``: every column of ``probes.csv`` (the case's ``[[output.probe]]``);
* ``reinsertions.png``: reinsertions (seed 3.4) counted against time;
* ``<name>.png`` for any other series: all its columns.

Columns are found by name (``kinetic_energy``, ``pressure_drop``, names with
``residual`` or ``iterations``), so plots follow the series whatever the gas model.
"""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np

from fvdem.errors import CaseError
from fvdem.io.read import Results

__all__ = ["bed_weight_per_area", "monitor_plots"]


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _label(name: str, units: dict) -> str:
    u = units.get(name) or ("s" if name == "time" else "")
    return f"{name} [{u}]" if u and u != "1" else name


def _time(df):
    return df["time"].to_numpy() if "time" in df.columns else np.arange(len(df), dtype=float)


def _save(fig, path: Path, title: str) -> Path:
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def _columns(df, names, title, path, logy=(), ylabel=None):
    """One panel per column of ``names`` (present ones), shared time axis."""
    names = [n for n in names if n in df.columns]
    if not names or df.empty:
        return None
    plt = _pyplot()
    units = df.attrs.get("units", {})
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 + 1.5 * n), sharex=True, squeeze=False)
    t = _time(df)
    for ax, name in zip(axes[:, 0], names):
        y = df[name].to_numpy(dtype=float)
        ax.plot(t, y, lw=1.0)
        if name in logy and np.any(y > 0):
            ax.set_yscale("log")
        ax.set_ylabel(ylabel or _label(name, units), fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(_label("time", units) if "time" in df.columns else "row")
    return _save(fig, path, title)


def bed_weight_per_area(results: Results) -> float | None:
    """Weight of the free grains per unit area of the gas cross-section, W / (Lx D), Pa.

    From the first grain output (radii: spheres of ``particles.density``) and the
    case as run (``case.resolved.toml``: gravity, width, slab depth). None when the
    case has no gas model, no free grain, no output yet, or gravity along x.
    """
    cfg = results.config
    if not cfg or cfg.get("fluid", {}).get("model", "none") == "none" or not len(results.times):
        return None
    p = results.particles(0)
    free = ~p["fixed"] if "fixed" in p else np.ones(len(p["radius"]), bool)
    if not free.any():
        return None
    dom = cfg["domain"]
    g = float(np.hypot(*dom["gravity"]))
    mass = 4.0 / 3.0 * math.pi * float(np.sum(p["radius"][free] ** 3)) * cfg["particles"]["density"]
    return mass * g / (dom["size"][0] * dom["depth"]) if g > 0 else None


def _energy(r, df, out):
    if "kinetic_energy" not in df.columns or df.empty:
        return None
    plt = _pyplot()
    t, ke = _time(df), df["kinetic_energy"].to_numpy(float)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.plot(t, ke, lw=1.0)
    if np.any(ke > 0):
        a1.set_yscale("log")
    a1.set_ylabel("kinetic energy [J]")
    if "potential_energy" in df.columns:
        e = ke + df["potential_energy"].to_numpy(float)
        a2.plot(t, e - e[0], lw=1.0, color="tab:red")
        a2.set_ylabel("E - E(0) [J]\n(kinetic + potential)", fontsize=8)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a2.set_xlabel("time [s]")
    return _save(fig, out / "energy.png", f"{r.path.name}: energy")


def _pressure_drop(r, df, out):
    if "pressure_drop" not in df.columns or df.empty:
        return None
    plt = _pyplot()
    t, dp = _time(df), df["pressure_drop"].to_numpy(float)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(t, dp, lw=1.0, label="pressure drop")
    w = bed_weight_per_area(r)
    if w is not None:
        ax.axhline(w, color="k", ls="--", lw=1.0, label=f"bed weight / area = {w:.4g} Pa")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pressure drop [Pa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, out / "pressure_drop.png", f"{r.path.name}: gas pressure drop")


def _reinsertions(r, df, out):
    if df.empty:
        return None
    plt = _pyplot()
    t = _time(df)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.step(t, np.arange(1, len(t) + 1), where="post")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("reinsertions")
    ax.grid(alpha=0.3)
    return _save(fig, out / "reinsertions.png", f"{r.path.name}: reinsertions (seed 3.4)")


def not_a_case(path: Path, command: str) -> CaseError | None:
    """The error for a folder without ``case.toml`` (a sweep's or compare's folder, a
    typo), naming the case directories inside it; None for a case directory."""
    if (path / "case.toml").is_file():
        return None
    runs = sorted(p.name for p in path.iterdir() if (p / "case.toml").is_file()) \
        if path.is_dir() else []
    inside = (f"; the case directories in it: {', '.join(runs[:6])}"
              f"{', ...' if len(runs) > 6 else ''} (e.g. `fvdem {command} "
              f"{shlex.quote(str(path / runs[0]))}`)") if runs else ""
    return CaseError(f"{path}: not a case directory (no case.toml){inside}")


def monitor_plots(case_dir, out=None) -> list[Path]:
    """Write the monitor plots of ``case_dir`` (module docstring) and return their paths.

    Parameters
    ----------
    case_dir : str or Path
        A case directory with ``postProcessing/*.csv`` (finished or running).
    out : str or Path, optional
        Folder for the PNGs (default ``case_dir/plots``).
    """
    r = Results(case_dir)
    if not r.series_names:  # nothing to plot: say so, and leave no empty plots/ behind
        if (err := not_a_case(r.path, "plot")) is not None:
            raise err
        raise CaseError(f"{r.path}: no postProcessing/*.csv series to plot (run the case "
                        f"first: fvdem run {shlex.quote(str(r.path))})")
    frames = {s: r.series(s) for s in r.series_names}
    if all(df.empty for df in frames.values()):  # header lines or 0-byte files only
        files = ", ".join(f"postProcessing/{s}.csv" for s in frames)
        from fvdem.io.casedir import existing_outputs
        held = [o for o in existing_outputs(r.path) if not o.startswith("postProcessing")]
        how = (f"the case holds a run ({'; '.join(held)}) whose series are empty or cut: "
               "restore them from a copy, or rerun it with `fvdem run "
               f"{shlex.quote(str(r.path))} --overwrite`" if held else
               f"run the case first: fvdem run {shlex.quote(str(r.path))}")
        raise CaseError(f"{r.path}: no rows to plot in {files} (a header line or an empty "
                        f"file; {how})")
    out = Path(out) if out is not None else r.path / "plots"
    out.mkdir(parents=True, exist_ok=True)
    made = []
    name = r.path.name
    for series, df in frames.items():
        if df.empty:
            continue
        cols = [c for c in df.columns if c != "time"]
        if series == "dem":
            made.append(_energy(r, df, out))
            made.append(_columns(df, ["max_overlap", "contacts"], f"{name}: overlaps and "
                                 "contacts", out / "overlaps.png"))
        elif series == "fluid":
            solver = [c for c in cols if "residual" in c] + [c for c in cols if "iteration" in c]
            made.append(_columns(df, solver, f"{name}: gas solver", out / "gas_solver.png",
                                 logy=[c for c in cols if "residual" in c]))
            made.append(_pressure_drop(r, df, out))
        elif series == "reinsertions":
            made.append(_reinsertions(r, df, out))
        else:
            made.append(_columns(df, cols[:12], f"{name}: {series}", out / f"{series}.png"))
    return [p for p in made if p is not None]
