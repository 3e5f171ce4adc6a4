"""Mass balances of a running bed, for the jet and spouted-bed studies (issue 20).

:class:`Balance` is a callback run after every gas step (every ``time.fluid_every``
DEM steps): it records the gas volume balance of that step,

    residual = (inflow - outflow through the sides) - d/dt (sum of eps V over the cells)

(m^3/s, the superficial face fluxes of the SIMPLE gas times the face areas; the gain of
gas volume over the step ``fluid_every dt``), relative to the inflow, and the grains'
count and total mass. An incompressible gas with grains that only move conserves the
first to the pressure solve's tolerance (``fluid.simple.tolerance``, per cell) and the
second exactly.
"""

from __future__ import annotations

import numpy as np

from fvdem.run.activities import IterationInterval

__all__ = ["Balance"]


class Balance:
    """Attach with ``sim.add_callback("balance", b, b.schedule(sim))``."""

    def __init__(self):
        self.gas = []      # residual / inflow of each gas step
        self.count = []    # grains after each gas step
        self.mass = []     # their total mass, kg

    @staticmethod
    def schedule(sim):
        return IterationInterval(sim.fluid_every)

    def __call__(self, sim):
        m = sim.fluid
        g = m.grid
        fx, fy = m.face_flux()
        dy, dx, depth = g.dy, g.dx, m.depth
        sides = (fx[0].sum() * dy, -fx[-1].sum() * dy, fy[:, 0].sum() * dx,
                 -fy[:, -1].sum() * dx)
        inflow = sum(q for q in (fx[0][fx[0] > 0].sum() * dy, -fx[-1][fx[-1] < 0].sum() * dy,
                                 fy[:, 0][fy[:, 0] > 0].sum() * dx,
                                 -fy[:, -1][fy[:, -1] < 0].sum() * dx)) * depth
        gain = float(((m.void_fraction - m.eps0) * dx * dy * depth).sum()) / (
            sim.dt * sim.fluid_every)
        if inflow > 0:
            self.gas.append((sum(sides) * depth - gain) / inflow)
        self.count.append(sim.particles.n)
        self.mass.append(float(sim.particles.mass.sum()))

    def worst_gas(self) -> float:
        """The largest |residual| / inflow over the gas steps."""
        return float(np.max(np.abs(self.gas))) if self.gas else float("nan")
