"""The one small interface every gas model implements (the registry: fluids.registry).

The driver (:mod:`fvdem.run.simulation`) picks a model by ``[fluid] model = "..."``
(docs/architecture.md rule 3) and talks to it only through :class:`FluidModel`:

1. ``model = cls(case, particles)`` once; the model reads ``case.fluid``
   (``cells``, ``boundaries``, ``void_mapping``, ``options`` = its own
   ``[fluid.<name>]`` section as an instance of ``cls.Options``) and
   ``case.domain``.
2. every ``case.time.fluid_every`` DEM steps: ``model.advance(particles, dt_gas, time)``
   brings the gas to ``time + dt_gas`` using the current grain state, then
   ``particles.fluid_force[:] = model.grain_forces(particles)``; the driver holds
   that force over the next ``fluid_every`` DEM sub-steps (docs/architecture.md, coupling).
3. ``model.on_reinsert(indices, old_positions, particles)`` after grains were
   moved by the reinsertion boundary (seed 3.4.2).
4. ``model.cell_data()`` for ``VTK/fluid.pvd``, ``model.diagnostics()`` for
   ``postProcessing/fluid.csv`` (units of both in ``model.UNITS``, one vocabulary for
   every model: docs/output.md), ``model.state()`` / ``model.set_state()`` for
   exact restarts, ``model.report()`` for ``fvdem check``, ``model.timings``
   (cumulative wall seconds by phase) for the run log.

The registry lives in :mod:`fvdem.models.registry`; this module imports no model.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fvdem.models.registry import get_model, model_names, register  # noqa: F401  (the public names)

TIMING_KEYS = ("deposition", "assembly", "solve", "coupling")


@dataclasses.dataclass
class NoOptions:
    """A model without a coefficient section."""


class FluidModel:
    """Base class of the gas models.

    Class attributes
    ----------------
    name : str, set by :func:`register`.
    Options : dataclass type of the ``[fluid.<name>]`` section (see
        :mod:`fvdem.schema.keys`); its fields carry units, defaults and bounds.

    Attributes every model provides (docs/architecture.md public API, contract C1)
    --------------------------------------------------------------------
    timings : dict, cumulative wall seconds in "deposition", "assembly", "solve",
        "coupling" (the loop reads differences)
    grid : StaggeredGrid or None
    pressure : (nx, ny) ndarray, Pa (gauge: relative to the background pressure)
    void_fraction : (nx, ny) ndarray, the void fraction the closures used
    velocity : tuple (u, v) of (nx, ny) ndarrays at cell centres, interstitial, m/s
    """

    name = "base"
    Options = NoOptions
    grid = None
    #: unit of every key of :meth:`diagnostics` and :meth:`cell_data` ("1": dimensionless)
    UNITS: dict[str, str] = {}

    def __init__(self, case, particles):
        self.case = case
        #: cumulative wall seconds since the model was built, by phase (never reset)
        self.timings = dict.fromkeys(TIMING_KEYS, 0.0)

    # -- time stepping -------------------------------------------------------
    def advance(self, particles, dt: float, time: float) -> None:
        """Advance the gas from ``time`` to ``time + dt`` (s) with the current grains."""

    def grain_forces(self, particles) -> np.ndarray:
        """Total force of the gas on every grain, (N, 2), N."""
        return np.zeros((particles.n, 2))

    def refresh(self, particles) -> None:
        """Recompute the fields derived from the grains (after a restart restored them)."""

    def on_reinsert(self, indices, old_positions, particles) -> None:
        """Grains ``indices`` were moved from ``old_positions`` (k, 2) to their new places."""

    def on_remove(self, keep, particles) -> None:
        """Grains where ``keep`` (N,) is False leave the run (an outlet), before
        ``particles`` drop them: shrink the model's per-grain state."""

    def on_insert(self, first, particles) -> None:
        """Grains ``first`` .. ``particles.n - 1`` were appended (``[[particles.insert]]``),
        after ``particles`` and the DEM engine grew: grow the model's per-grain state (the
        reverse of :meth:`on_remove`)."""

    def face_flux(self):
        """Superficial gas velocity ``(qx (nx+1, ny), qy (nx, ny+1))`` on the faces, m/s."""
        raise NotImplementedError(f"model {self.name!r} has no gas mesh")

    # -- output, restarts, reports -----------------------------------------
    def cell_data(self) -> dict:
        """Cell fields for VTK: name -> (nx, ny) array, or (nx, ny, 2) for vectors."""
        return {}

    def diagnostics(self) -> dict:
        """Scalars for the time series ``postProcessing/fluid.csv``."""
        return {}

    def state(self) -> dict:
        """Arrays that restore the gas exactly (numpy arrays or scalars)."""
        return {}

    def set_state(self, state: dict) -> None:
        """Restore what :meth:`state` returned."""

    def report(self) -> list[str]:
        """Lines for ``fvdem check``: scales, stability limits, solver settings."""
        return []

    @classmethod
    def validate(cls, case, problems: list) -> None:
        """Add one line per problem of ``case`` that this model cannot run (no raise)."""

    @classmethod
    def max_dt(cls, case) -> float:
        """Largest stable gas step for ``case``, s (inf when unconditionally stable)."""
        return float("inf")


def pressure_drop(P, sides) -> float:
    """Mean gas pressure on the inflow side minus the outflow side, Pa.

    The flow axis is y (bottom -> top) unless bottom and top are both closed and a side
    across x is not (left -> right). A pressure side gives its value; any other side the
    mean of the adjacent cell row (where the grains next to it push on the gas).

    Parameters
    ----------
    P : (nx, ny) cell pressures, Pa.  sides : dict side -> (kind, value).
    """
    kinds = {s: sides.get(s, ("closed", None))[0] for s in ("left", "right", "bottom", "top")}
    axis_y = not (kinds["bottom"] == kinds["top"] == "closed"
                  and (kinds["left"], kinds["right"]) != ("closed", "closed"))
    lo, hi = ("bottom", "top") if axis_y else ("left", "right")
    rows = {"bottom": P[:, 0], "top": P[:, -1], "left": P[0], "right": P[-1]}

    def value(side):
        kind, val = sides.get(side, ("closed", None))
        return float(np.mean(val)) if kind == "pressure" else float(rows[side].mean())

    return value(lo) - value(hi)
