"""A picture of one output: ``fvdem snapshot CASE [--time T] [--field NAME]``.

Grains are drawn as discs of their true radius (a matplotlib EllipseCollection
in data units: fixed grains grey) over a gas field shown cell by cell
(``imshow`` of the (nx, ny) field on the mesh extent; a vector field by its
magnitude). Without gas output the grains are coloured by their speed.

Rendered with matplotlib's Agg backend, not pyvista: VTK's off-screen rendering
needs an OpenGL library from the operating system (EGL or OSMesa), which a pip
install cannot bring and which many headless cluster nodes lack, while Agg draws
in pure software everywhere. docs/output.md, "Pictures", gives the reasons;
pyvista remains an optional extra (``pip install fvdem[vtk]``) for users who want
it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fvdem.errors import CaseError
from fvdem.io.read import Results

__all__ = ["default_field", "draw", "snapshot"]

PREFERRED = ("pressure", "void_fraction", "solid_fraction", "gas_velocity")


def _tau_note(case_dir, times) -> str:
    """For a ``units = "darcy"`` case: the outputs' times in tau and that ``--time`` is in
    seconds (the case's own values are in tau); else ""."""
    try:
        from fvdem.case.load import load_case
        tau = (load_case(case_dir).scales or {}).get("tau")
    except Exception:  # noqa: BLE001  (only a hint in a warning)
        return ""
    if not tau:
        return ""
    return (f". This case is in darcy units: its outputs run from {float(times[0]) / tau:.6g} "
            f"to {float(times[-1]) / tau:.6g} tau, and --time is in seconds "
            f"(1 tau = {tau:.6g} s)")


def default_field(fields: dict) -> str | None:
    """The field a snapshot shows when none is asked for: pressure if written."""
    cells = [k for k, v in fields.items() if v.ndim >= 2]
    for name in PREFERRED:
        if name in cells:
            return name
    return cells[0] if cells else None


def draw(ax, part: dict, gas: dict, bounds, field=None, units=None):
    """Draw grains (and a gas field) into the matplotlib axes ``ax``.

    Parameters
    ----------
    part : dict
        Grain arrays of one output (:meth:`fvdem.Results.particles`).
    gas : dict
        Gas fields of the same output (:meth:`fvdem.Results.fluid`), or {}.
    bounds : (x0, y0, x1, y1)
        The mesh (or domain) extent, m.
    field : str or None
        Field of ``gas`` to draw under the grains; None: grains coloured by speed.
    units : dict, optional
        Units of the fields, for the colour bar.

    Returns
    -------
    (EllipseCollection, AxesImage or None, str)
        The grains, the field image and the colour-bar label.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection
    x0, y0, x1, y1 = bounds
    image, label = None, ""
    if field is not None:
        a = np.asarray(gas[field], float)
        label = field
        if a.ndim == 3:
            a, label = np.hypot(a[..., 0], a[..., 1]), f"|{field}|"
        image = ax.imshow(a.T, origin="lower", extent=(x0, x1, y0, y1), cmap="viridis",
                          interpolation="nearest", aspect="equal")
        unit = (units or {}).get(field, "")
        label = f"{label} [{unit}]" if unit not in ("", "1") else label
    rad = part["radius"]
    fixed = part.get("fixed", np.zeros(len(rad), bool))
    coll = EllipseCollection(2 * rad, 2 * rad, np.zeros_like(rad), units="xy",
                             offsets=part["position"], offset_transform=ax.transData,
                             linewidths=0.25, edgecolors="k")
    if field is None and "velocity" in part:
        coll.set_array(np.ma.masked_array(np.hypot(*part["velocity"].T), fixed))
        coll.set_cmap(plt.get_cmap("plasma").with_extremes(bad=(0.55, 0.55, 0.55, 1.0)))
        label = "grain speed [m/s]"
    else:
        coll.set_facecolor(np.where(fixed[:, None], [[0.55, 0.55, 0.55, 1.0]],
                                    [[1.0, 1.0, 1.0, 0.55]]))
    ax.add_collection(coll)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return coll, image, label


def snapshot(case_dir, time=None, field=None, out=None, dpi=130) -> Path:
    """Render grains and a gas field of one output of ``case_dir`` to a PNG.

    Parameters
    ----------
    case_dir : str or Path
        A case directory with VTK output (finished or running).
    time : float, optional
        Simulated time, s; the nearest output is drawn (default: the last).
    field : str, optional
        Gas field to draw (default: ``pressure``, else the first field); ``"none"``
        draws the grains alone, coloured by speed.
    out : str or Path, optional
        The PNG (default ``case_dir/plots/snapshot_t<time>.png``).

    Returns
    -------
    Path
        The PNG written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = Results(case_dir)
    if not len(r.times):
        from fvdem.tools.plot import not_a_case
        if (err := not_a_case(r.path, "snapshot")) is not None:
            raise err
        raise CaseError(f"{r.path}: no VTK output to draw (run the case first)")
    k = len(r.times) - 1 if time is None else r.index(time)
    t = float(r.times[k])
    if time is not None and len(r.times) > 1:
        spacing = float(r.times[-1] - r.times[0]) / (len(r.times) - 1)
        if abs(t - time) > spacing:  # not a nearby frame: outside the outputs
            import warnings

            from fvdem.errors import FvdemWarning
            warnings.warn(f"{r.path}: no output near t = {time:g} s (outputs from "
                          f"{float(r.times[0]):.6g} to {float(r.times[-1]):.6g} s); drawing "
                          f"the nearest, t = {t:.6g} s{_tau_note(case_dir, r.times)}",
                          FvdemWarning, stacklevel=2)
    part = r.particles(k)
    grid = r.grid
    gas = r.fluid(k) if grid is not None else {}
    if field is None:
        field = default_field(gas)
    elif field == "none":
        field = None
    elif field not in gas:
        have = ", ".join(sorted(gas)) or "none (no gas model)"
        raise CaseError(f"{r.path}: no gas field {field!r} at t = {t:.6g} s (fields: {have})")
    cfg = r.config or {}
    if grid is not None:
        bounds = (grid.origin[0], grid.origin[1], grid.origin[0] + grid.lx,
                  grid.origin[1] + grid.ly)
    elif cfg.get("domain"):
        (x0, y0), (lx, ly) = cfg["domain"]["origin"], cfg["domain"]["size"]
        bounds = (x0, y0, x0 + lx, y0 + ly)
    else:
        pos, rad = part["position"], part["radius"]
        bounds = (*(pos - rad[:, None]).min(axis=0), *(pos + rad[:, None]).max(axis=0))
    aspect = (bounds[3] - bounds[1]) / max(bounds[2] - bounds[0], 1e-300)
    width = 6.0 if aspect < 1.5 else 4.5
    fig, ax = plt.subplots(figsize=(width + 1.4, min(width * aspect, 10.0) + 0.8))
    coll, image, label = draw(ax, part, gas, bounds, field,
                              r.units("fluid") if grid is not None else {})
    if image is not None or field is None:
        fig.colorbar(image if image is not None else coll, ax=ax, label=label, shrink=0.85)
    title = cfg.get("case", {}).get("title") or r.path.name
    free = int((~part.get("fixed", np.zeros(len(part["radius"]), bool))).sum())
    ax.set_title(f"{title}: t = {t:.6g} s, {free} free grains", fontsize=9)
    out = Path(out) if out is not None else r.path / "plots" / f"snapshot_t{t:.6g}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
