"""The ``[fluid.simple]`` section of the SIMPLE model (seed 2.2.2 table, 3.3.3)."""

from __future__ import annotations

import dataclasses

from fvdem.schema.keys import option
from fvdem.coupling import drag as dragmod

#: pressure-velocity coupling algorithms of :class:`~fvdem.models.simple.solver.SimpleGas`
ALGORITHMS = ("simple", "simplec", "piso")
#: momentum convection schemes
CONVECTION = ("upwind", "van-leer")


@dataclasses.dataclass
class CouplingOptions:
    """The ``[fluid.simple.coupling]`` table: how grains and gas see each other
    (docs/coupling.md; :mod:`fvdem.coupling.smoothing`)."""

    void_fraction: str = option("cell", choices=("cell", "smoothed"),
                                doc="cell: the seed's exact disc-cell areas (seed 3.3.2); "
                                    "smoothed: a Gaussian kernel of fixed physical width "
                                    "(Sun & Xiao 2015) for the void fraction, the momentum "
                                    "source and the gas velocity a grain sees")
    width: float | None = option(None, unit="m", min=0, min_open=True,
                                 doc="void_fraction = smoothed: kernel bandwidth b (Sun & "
                                     "Xiao; Gaussian sigma = b / sqrt 2); default "
                                     "6 mean grain diameters")
    slip: str = option("cell", choices=("cell", "undisturbed"),
                       doc="cell: the slip of the gas a grain sees (seed); undisturbed: "
                           "corrected for the grain's own disturbance of the gas "
                           "(self-induced velocity: the inviscid estimate, or the viscous "
                           "one with viscous = true; docs/coupling.md), for dilute grains")
    grain_velocity: str = option("own", choices=("own", "cell-average"),
                                 doc="the grain velocity in a grain's slip and in the gas's "
                                     "drag source: own (each grain's); cell-average: the "
                                     "seed's (seed eq. 2.20's U, 'the particle velocity "
                                     "vector averaged in a cell'; fixed grains at rest), "
                                     "void_fraction = cell only (docs/studies/falling-layer.md)")


#: default kernel bandwidth, in mean grain diameters (docs/coupling.md)
DEFAULT_WIDTH = 6.0


@dataclasses.dataclass
class SimpleOptions:
    """The ``[fluid.simple]`` section."""

    density: float = option(1.205, unit="kg/m^3", doc="gas density", min=0, min_open=True)
    viscosity: float = option(1.8e-5, unit="Pa s", doc="gas dynamic viscosity", min=0,
                              min_open=True)
    viscous: bool = option(False, doc="viscous gas: the locally averaged Navier-Stokes "
                           "equations with the stress div(eps tau) (model A), walls "
                           "closed = free slip, no-slip or {wall_velocity}; false: the seed's "
                           "inviscid gas (seed 2.3), every wall free slip (docs/simple.md)")
    convection: str = option("upwind", choices=CONVECTION,
                             doc="momentum convection: upwind (first order, the seed's) or "
                                 "van-leer (a deferred correction to van Leer's limited second-"
                                 "order face values; docs/simple.md)")
    drag: str = option("ergun-wen-yu", doc="drag closure (fvdem.coupling.drag)",
                       choices=tuple(dragmod.CLOSURES))
    algorithm: str = option("auto", choices=ALGORITHMS + ("auto",),
                            doc="pressure-velocity coupling: simple (seed), simplec (no "
                                "pressure relaxation), piso (two corrections per iteration); "
                                "auto: simplec for the viscous gas and where the cells are at "
                                "least one grain diameter wide, else simple (fewer iterations, "
                                "docs/simple.md)")
    relax_velocity: float = option(0.9, doc="under-relaxation of the momentum equations",
                                   min=0, max=1, min_open=True)
    relax_pressure: float = option(0.8, doc="under-relaxation of the pressure correction "
                                   "(algorithm = simple only)", min=0, max=1, min_open=True)
    tolerance: float = option(1e-5, doc="tolerance on the normalised mass residual "
                              "(seed 3.3.3)", min=0, min_open=True)
    max_iterations: int = option(100, doc="outer iterations per gas step", min=1)
    solver_tol: float = option(1e-6, doc="relative tolerance of the momentum solves", min=0,
                               min_open=True)
    pressure_tol: float = option(1e-3, doc="relative tolerance of each pressure-correction "
                                 "solve", min=0, max=1, min_open=True, max_open=True)
    pressure_solver: str = option("auto", choices=("auto", "direct", "amg", "cg"),
                                  doc="pressure-correction solver: direct = band L D L^T (reused "
                                      "as CG preconditioner), amg = AMG-CG, cg = Jacobi-CG; "
                                      "auto: direct below direct_below cells, else amg")
    direct_below: int = option(20000, min=0, doc="pressure_solver = auto: cells below which "
                               "the direct solver is used (crossover of benchmarks/simple.py "
                               "part 3)")
    min_void_fraction: float = option(0.2, doc="lower clip of the 3-D void fraction",
                                      min=0, max=1, min_open=True, max_open=True)
    gas_gravity: bool = option(True, doc="include the weight of the gas (domain.gravity)")
    coupling: CouplingOptions = dataclasses.field(default_factory=CouplingOptions)
    ramp_time: float = option(0.0, unit="s", min=0, doc="prescribed inflow velocities and "
                              "fluxes grow linearly from 0 over this time (0: no ramp)")
