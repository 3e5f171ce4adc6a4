"""The sections of ``case.toml`` as strict dataclasses (docs/architecture.md "A case directory").

Each field carries its unit, default, bounds and one line of documentation
(:func:`fvdem.schema.keys.option`); :mod:`fvdem.case.load` validates a TOML file against
them and :mod:`fvdem.case.reference` turns them into docs/case-reference.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from fvdem.schema.keys import option
from fvdem.particles.sizes import check_spec as _size
from fvdem.io.state import check_state as _state

SIDES = ("left", "right", "bottom", "top")
PARTICLE_SIDES = ("wall", "reflect", "periodic", "reinsert", "grains", "outlet")


# --------------------------------------------------------------------------- sections
@dataclass
class CaseInfo:
    title: str = option("", doc="Free text shown in logs and plots.")
    seed: int = option(0, min=0, doc="Seed of the one random generator of the run.")
    units: str = option("SI", choices=("SI", "darcy"),
                        doc="SI, or the seed's Darcy units (lengths l0, times tau, pressures P0).")
    description: str = option("", doc="Longer free text.")


_GRAIN_SIDE_DOC = ('"wall", "reflect", "periodic", "reinsert", "grains", "outlet", or a '
                   'list of patches [{ span = [s0, s1], kind = "wall" }, ...] covering the '
                   'side (docs/case-reference.md, "Patches")')


@dataclass
class ParticleBoundaries:
    left: str | list[dict] | dict = option("wall", doc="Grain boundary on the left side: "
                                    + _GRAIN_SIDE_DOC + ".")
    right: str | list[dict] | dict = option("wall", doc="Grain boundary on the right side.")
    bottom: str | list[dict] | dict = option("wall", doc="Grain boundary at the bottom.")
    top: str | list[dict] | dict = option("wall", doc="Grain boundary at the top "
                                          "(reinsert: seed 3.4).")


@dataclass
class Domain:
    size: list[float] = option(unit="m", min=0, min_open=True, length=2,
                               doc="Width and height [lx, ly].")
    origin: list[float] = option([0.0, 0.0], unit="m", length=2, doc="Lower-left corner.")
    depth: float | None = option(None, unit="m", min=0, min_open=True,
                                 doc="Slab thickness of the gas (default: mean grain diameter).")
    gravity: list[float] = option([0.0, -9.81], unit="m/s^2", length=2, doc="Gravity vector.")
    boundaries: ParticleBoundaries = dataclasses.field(default_factory=ParticleBoundaries)


@dataclass
class Region:
    fill: str = option(choices=("random", "square", "hex", "pour"),
                       doc="How to fill the box: random (sequential addition, no overlap), "
                           "square or hex lattice, or pour (dropped from above and settled "
                           "under gravity without gas before the run; docs/running.md "
                           "\"Filling\").")
    box: list[float] = option(unit="m", length=4, doc="[x0, y0, x1, y1] of the region.")
    count: int | None = option(None, min=1, doc="Random or pour fill: number of grains.")
    fraction: float | None = option(None, min=0, max=0.91, min_open=True,
                                    doc="Random or pour fill: area fraction of the box the "
                                        "grains' discs cover (instead of count). Random: "
                                        "refused above 0.55; equal discs jam at 0.53 (measured; "
                                        "the jamming limit of random sequential addition is "
                                        "0.547), so 0.52 is safe; pour: the settled bed's, "
                                        "~0.8 (its height follows); 0.91 bounds both.")
    pitch: float | None = option(None, unit="m", min=0, min_open=True,
                                 doc="Lattice spacing (default: 1.0001 largest diameter).")
    fixed: bool = option(False, doc="The grains of this region never move.")
    velocity: list[float] = option([0.0, 0.0], unit="m/s", length=2, doc="Initial velocity.")
    diameter: float | list[float] | dict | None = option(
        None, unit="m", min=0, min_open=True, check=_size,
        doc="Override of particles.diameter (the same forms).")


@dataclass
class Particles:
    diameter: float | list[float] | dict = option(
        unit="m", min=0, min_open=True, check=_size,
        doc="Grain diameter; [min, max] (uniform by number); { normal = [mean, std], bounds = "
            "[min, max] } or { lognormal = [mean, std], bounds = [min, max] } (by number, "
            "truncated to the bounds); { sizes = [d1, ...], mass_fractions = [w1, ...] } "
            "(discrete, fractions of the mass). docs/running.md \"Size distributions\".")
    density: float = option(unit="kg/m^3", min=0, min_open=True, doc="Grain material density.")
    file: str | None = option(None, doc="CSV of grains: x, y, vx, vy, radius, fixed.")
    max_initial_overlap: float = option(0.05, min=0, max=1,
                                        doc="Largest overlap at start (between grains, and of a "
                                            "grain with a spring wall), fraction of the radius.")
    state: dict | None = option(None, check=_state,
                                doc="The grains (and gas) to start from, written by `fvdem new "
                                    "NAME --from CASE --at TIME`: { file = CSV, gas = npz, "
                                    "case, time, model, cells }; replaces the walls of grains, "
                                    "file and regions (docs/running.md \"Start from a state\").")


def _wall_material(where):
    @dataclass
    class WallMaterial:
        stiffness: float | None = option(None, unit="N/m", min=0, min_open=True,
                                         doc=f"Spring stiffness k_w of {where} (default: "
                                             "contact.wall_stiffness, else stiffness; model = "
                                             "hooke).")
        restitution: float | None = option(None, min=0, max=1, min_open=True,
                                           doc=f"Restitution e_w of a grain on {where} "
                                               "(instead of damping; default: the grains'; "
                                               "hertz: Tsuji's damping of e_w).")
        damping: float | None = option(None, unit="kg/s", min=0,
                                       doc=f"Dashpot eta_w of {where} (default: the grains'; "
                                           "model = hooke).")
        friction: float | None = option(None, min=0,
                                        doc=f"Coulomb friction mu_w of {where} (default: "
                                            "contact.friction; > 0 turns the grains).")
    return WallMaterial


WallSide = _wall_material("this side's spring wall")


@dataclass
class Walls(_wall_material("every spring wall")):
    """``[contact.walls]``: the spring walls' material; ``[contact.walls.<side>]``
    overrides it for one side (src/fvdem/particles/walls.py)."""

    left: WallSide = dataclasses.field(default_factory=WallSide)
    right: WallSide = dataclasses.field(default_factory=WallSide)
    bottom: WallSide = dataclasses.field(default_factory=WallSide)
    top: WallSide = dataclasses.field(default_factory=WallSide)


@dataclass
class Contact:
    model: str = option("hooke", choices=("hooke", "hertz"),
                        doc="Contact model: hooke = linear spring-dashpot (seed eqs. 2.1-2.2), "
                            "hertz = Hertz-Mindlin with Tsuji's damping (docs/dem.md section 13).")
    stiffness: float | None = option(None, unit="N/m", min=0, min_open=True,
                                     doc="Spring constant k (eq. 2.1); required for model = "
                                         "hooke.")
    damping: float | None = option(None, unit="kg/s", min=0,
                                   doc="Dashpot coefficient eta (eq. 2.2).")
    restitution: float | None = option(None, min=0, max=1, min_open=True,
                                       doc="Coefficient of restitution (instead of damping).")
    damping_mode: str = option("relative", choices=("relative", "normal"),
                               doc="Damp the full relative velocity (seed eq. 2.2) or its "
                                   "normal part.")
    wall_stiffness: float | None = option(None, unit="N/m", min=0, min_open=True,
                                          doc="Spring walls' stiffness (default: stiffness).")
    edge_correction: bool = option(True, doc="Sub-step location of contact onset and end.")
    friction: float = option(0.0, min=0,
                             doc="Coulomb friction coefficient mu of grains and walls; > 0 adds "
                                 "Cundall-Strack tangential springs and rotation (docs/dem.md "
                                 "section 12), 0 keeps the seed's frictionless discs.")
    tangential_stiffness: float | None = option(None, unit="N/m", min=0, min_open=True,
                                                doc="Tangential spring k_t (default: "
                                                    "tangential_stiffness_ratio x stiffness).")
    tangential_stiffness_ratio: float | None = option(
        None, min=0, min_open=True,
        doc="k_t / k (default 2/7: a stuck contact then oscillates tangentially at the normal "
            "frequency, so dt from t_c still holds); walls use k_t,w = k_w k_t / k.")
    tangential_damping: float | None = option(None, unit="kg/s", min=0,
                                              doc="Tangential dashpot eta_t, the same for every "
                                                  "pair (default: tangential_damping_ratio).")
    tangential_damping_ratio: float | None = option(
        None, min=0, doc="eta_t / eta_ij (default sqrt((2/7) k_t / k), 2/7 for the default k_t: "
                         "the normal damping ratio, so a stuck contact rebounds tangentially "
                         "with the normal restitution).")
    rolling_friction: float = option(0.0, min=0,
                                     doc="Rolling-resistance coefficient mu_r (EPSD2 spring "
                                         "k_r = k_t R*^2, torque limit mu_r R* F_n); needs "
                                         "friction > 0.")
    walls: Walls = dataclasses.field(default_factory=Walls)
    youngs_modulus: float | None = option(None, unit="Pa", min=0, min_open=True,
                                          doc="Young's modulus E of grains and walls (model = "
                                              "hertz).")
    poisson_ratio: float | None = option(None, min=0, max=0.5, max_open=True,
                                         doc="Poisson ratio nu of grains and walls (model = "
                                             "hertz).")
    impact_velocity: float = option(1.0, unit="m/s", min=0, min_open=True,
                                    doc="Impact speed at which model = hertz sizes the contact "
                                        "time t_c (t_c ~ v^-1/5) and so dt = auto.")


@dataclass
class Fluid:
    model: str = option("none", doc="Gas model: none | darcy | simple.")
    cells: list[int] | None = option(None, min=1, length=2, doc="Gas cells [nx, ny]; the "
                                     "darcy and simple models need at least 2 along x and y.")
    void_mapping: str = option("slab", choices=("slab", "hoomans", "none"),
                               doc="2-D area fraction to 3-D void fraction mapping "
                                   "(docs/simple.md): slab = the spheres' volume in the slab.")


@dataclass
class Time:
    end: float = option(unit="s", min=0, min_open=True, doc="End time.")
    dt: float | str = option("auto", unit="s", doc='DEM step, or "auto" = t_c / steps_per_contact.')
    steps_per_contact: float = option(50.0, min=10, doc="dt = t_c / this when dt = auto.")
    fluid_every: int = option(10, min=1, doc="DEM steps per gas step.")
    integrator: str = option("verlet", choices=("verlet", "seed"),
                             doc="Velocity Verlet, or the seed's scheme (3.1.2-3.1.3).")
    check_every: int = option(100, min=1, doc="Steps between blow-up checks.")
    max_overlap: float = option(0.5, min=0, max=2, min_open=True,
                                doc="Blow-up if an overlap exceeds this fraction of a radius.")


@dataclass
class Output:
    interval: float | None = option(None, unit="s", min=0, min_open=True,
                                    doc="Simulated time between VTK outputs (default: end / 100, "
                                        "rounded to whole steps).")
    series_interval: float | None = option(None, unit="s", min=0, min_open=True,
                                           doc="Simulated time between rows of the CSV series "
                                               "dem.csv, fluid.csv, probes.csv (default: "
                                               "interval).")
    log_interval: float = option(10.0, unit="s", min=0, min_open=True,
                                 doc="Wall-clock time between table lines of log.fvdem (and of "
                                     "stdout when it is not a terminal).")
    vtk: bool = option(True, doc="Write VTK/particles.pvd (and VTK/fluid.pvd).")
    checkpoint_interval: float | None = option(None, unit="s", min=0, min_open=True,
                                               doc="Simulated time between checkpoints "
                                                   "(default: end / 10, at least interval, "
                                                   "rounded to whole steps).")
    checkpoint_keep: int = option(3, min=1, doc="Checkpoints kept on disk.")
    precision: str = option("float64", choices=("float64", "float32"),
                            doc="Floating type of the VTK arrays (float32: half the size; "
                                "fvdem.read then returns float32 roundings).")


PROBE_KINDS = ("pressure", "pressure_difference", "bed_height", "solid_fraction",
               "grain_velocity", "flux")


def _column_name(name):
    if not name or not all(c.isalnum() or c == "_" for c in name) or name[0].isdigit():
        raise ValueError("must be a column name: letters, digits and _, not starting with a "
                         "digit")
    return name


def _two_points(points):
    if any(len(pt) != 2 or not all(math.isfinite(c) for c in pt) for pt in points):
        raise ValueError("must be two points [[x0, y0], [x1, y1]] in m")
    return points


@dataclass
class Probe:
    """`[[output.probe]]`: one column (two for `grain_velocity`) of
    `postProcessing/probes.csv`, written every `output.series_interval`. Kinds and the key
    each needs: `pressure` (`point`; Pa, bilinear between cell centres),
    `pressure_difference` (`points`; p(first) - p(second), Pa), `bed_height` (`box`,
    `quantile`; m), `solid_fraction` (`box`; area fraction of the grains' cross-sections,
    1), `grain_velocity` (`box`; mass-weighted mean velocity of the free grains centred in
    the box, columns `<name>_x`, `<name>_y`, m/s), `flux` (`line`, horizontal or vertical;
    gas volume flow per unit depth through it, m^2/s, positive along +y or +x). `box`
    defaults to the domain. The gas kinds need a gas model. See docs/running.md."""

    name: str = option(check=_column_name,
                       doc="Column name in probes.csv (letters, digits, _; unique).")
    kind: str = option(choices=PROBE_KINDS, doc="What the probe measures.")
    point: list[float] | None = option(None, unit="m", length=2, doc="pressure: [x, y].")
    points: list[list[float]] | None = option(None, unit="m", length=2, check=_two_points,
                                              doc="pressure_difference: [[x0, y0], [x1, y1]].")
    box: list[float] | None = option(None, unit="m", length=4,
                                     doc="bed_height, solid_fraction, grain_velocity: "
                                         "[x0, y0, x1, y1] (default: the domain).")
    line: list[float] | None = option(None, unit="m", length=4,
                                      doc="flux: [x0, y0, x1, y1], horizontal (y0 = y1) or "
                                          "vertical (x0 = x1).")
    quantile: float = option(0.99, min=0, max=1, min_open=True,
                             doc="bed_height: fraction of the grain tops (y + r) below the "
                                 "height (1: the highest top).")


STOP_KINDS = ("reinsertions", "column", "steady")
SERIES = ("dem", "fluid", "probes")


@dataclass
class Stop:
    """`[[time.stop]]`: end the run before `time.end` (outputs and a checkpoint are written
    at the step it stops). Kinds: `reinsertions` (`count`: when any one grain has reached
    the top `count` times), `column` (`series`, `column`, `above` or `below`: at the first
    row written during the run whose value is above / below), `steady` (`series`,
    `column`, `window`, `tol`: when (max - min) / |mean| of the column over the last
    `window` seconds is below `tol`). `column` is a bare column name (no unit) of
    `postProcessing/<series>.csv`. See docs/running.md."""

    kind: str = option(choices=STOP_KINDS, doc="What ends the run.")
    count: int | None = option(None, min=1, doc="reinsertions: passes of one grain.")
    series: str | None = option(None, choices=SERIES, doc="column, steady: the CSV series.")
    column: str | None = option(None, doc="column, steady: a column of the series (bare name).")
    above: float | None = option(None, doc="column: stop when the value is above this.")
    below: float | None = option(None, doc="column: stop when the value is below this.")
    window: float | None = option(None, unit="s", min=0, min_open=True,
                                  doc="steady: the time window.")
    tol: float | None = option(None, min=0, min_open=True,
                               doc="steady: relative change over the window.")


GRAIN_AVERAGES = ("solid_fraction", "velocity", "temperature")
#: the cell fields of each gas model that [[output.average]] may average (its cell_data())
GAS_AVERAGES = {
    "simple": ("pressure", "void_fraction", "solid_fraction", "gas_velocity",
               "superficial_velocity"),
    "darcy": ("pressure", "void_fraction", "solid_fraction", "gas_velocity",
              "superficial_velocity", "permeability", "porosity_term", "relative_velocity",
              "grain_velocity"),
    "none": ()}


@dataclass
class Average:
    """`[[output.average]]`: time averages on the gas mesh over a window, written as
    `VTK/average_<name>.pvd` when the window ends (or the run ends inside it) and read
    back by `fvdem.read(case).average(name)`. `gas` fields are the gas model's cell
    fields (`pressure`, `void_fraction`, `solid_fraction`, `gas_velocity`,
    `superficial_velocity`; Darcy also `permeability`, `porosity_term`,
    `relative_velocity`, `grain_velocity`), each the mean of its samples; `grains` fields
    bin the grains by their centres on the mesh: `solid_fraction` (area of the discs over
    the cell area, all grains), `velocity` (free grains, mass-weighted over the window:
    sum m v / sum m) and `temperature` (granular temperature (<m |v|^2> / <m> -
    |<v>|^2) / 2 of the free grains about that mean, m^2/s^2), written as
    `grains_solid_fraction`, `grains_velocity`, `granular_temperature`. The running sums
    are in the checkpoints (a resumed run gives the same averages). See docs/running.md."""

    name: str = option(check=_column_name,
                       doc="VTK/average_<name>.pvd (letters, digits, _; unique).")
    start: float = option(0.0, unit="s", min=0, doc="Start of the window.")
    end: float | None = option(None, unit="s", min=0, min_open=True,
                               doc="End of the window (default: time.end).")
    every: float | None = option(None, unit="s", min=0, min_open=True,
                                 doc="Time between samples (default: output.series_interval).")
    gas: list[str] | None = option(None, doc="Gas fields to average (default: all of the "
                                             "model's; [] for none).")
    grains: list[str] = option(list(GRAIN_AVERAGES),
                               doc="Grain fields: solid_fraction, velocity, temperature.")
    cells: list[int] | None = option(None, min=1, length=2,
                                     doc="Mesh [nx, ny] of the grain fields (default and, with "
                                         "a gas model, required: fluid.cells).")


@dataclass
class Insert:
    """`[[particles.insert]]`: grains inserted during the run, at `rate` grains per second
    from `start` to `end` (or until `count` grains), at random places of `box` where they
    overlap no grain (wholly inside it), with `velocity` and the sizes of `diameter`
    (default `particles.diameter`, every form). At each insertion time (every `every`
    s) the grains owed, floor(rate (t - start)), are placed; one that finds no free place
    waits for the next time. Each grain is a row of `postProcessing/inserted.csv`
    (time, id, x, y, vx, vy, diameter); the count placed is in the checkpoints, so a
    resumed run inserts the same grains. Every gas model takes the new grains (SIMPLE
    from its next gas step on, with no continuity source from their appearance; Darcy at
    once). See docs/running.md "Insertion during the run"."""

    box: list[float] = option(unit="m", length=4, doc="[x0, y0, x1, y1] of the region the "
                                                      "grains are placed in.")
    rate: float = option(unit="1/s", min=0, min_open=True, doc="Grains inserted per second.")
    start: float = option(0.0, unit="s", min=0, doc="Time the insertion starts.")
    end: float | None = option(None, unit="s", min=0, min_open=True,
                               doc="Time it ends (default: never, the run's end).")
    count: int | None = option(None, min=1, doc="At most this many grains in all.")
    every: float | None = option(None, unit="s", min=0, min_open=True,
                                 doc="Time between insertions (default 1/rate: one grain "
                                     "each).")
    velocity: list[float] = option([0.0, 0.0], unit="m/s", length=2,
                                   doc="Velocity of the grains inserted.")
    diameter: float | list[float] | dict | None = option(
        None, unit="m", min=0, min_open=True, check=_size,
        doc="Override of particles.diameter (the same forms).")


#: arrays of tables inside a section: dotted name -> dataclass of one table
ARRAY_TABLES = {"particles.insert": Insert, "output.probe": Probe, "time.stop": Stop,
                "output.average": Average}


SECTIONS = {"case": CaseInfo, "domain": Domain, "particles": Particles, "contact": Contact,
            "fluid": Fluid, "time": Time, "output": Output}
