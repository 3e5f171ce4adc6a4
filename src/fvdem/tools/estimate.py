"""Run-time estimate of a case for ``fvdem check``, the gas included.

The cost of a coupled step depends on things no formula knows well (contacts, the
gas model's outer and Krylov iterations, the solver chosen for the mesh), so the
estimate is *measured*: the case is built in memory (no files written), a first step
loads the numba kernels, then the run's own loop is timed on a short stretch of
whole gas intervals (``fluid_every`` DEM steps and one gas step each) for about
``budget`` seconds, and the wall time per DEM step and per gas step is scaled to the
run's step counts. Output (VTK frames, checkpoints) is modelled per written byte.
Cases too large to step in that budget fall back to a model: ns per particle-step of
the DEM engine (docs/performance.md) and, for the gas, microseconds per cell and step.

The first stretch of a run is not always typical: grains falling through empty space
cost a third of a settled bed per step. So, with gravity, the free grains are also
packed into a bed at rest whose every grain has the contacts of a dense bed (_pack)
and stepped, and the dearer state counts (estimate_run).
Numba's compilations are left out (a :class:`_CompileClock` counts them): the check
compiles into the cache that the run it estimates then loads, so on a fresh install the
first check would otherwise count ~15 s of compiling that the run never pays; a stretch
during which something compiled is measured again.
The estimate is checked against full runs of every ready case by
benchmarks/estimate.py (docs/performance.md, "Run-time estimate").
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from time import perf_counter

import numpy as np
from numba.core import event as nb_event

DEM_NS = 60.0  # ns per particle-step on one core (benchmarks/dem.py)
GAS_US_PER_CELL = {"darcy": 2.0, "simple": 15.0}  # per gas step, large meshes (benchmarks)
OUTPUT_BYTES_PER_S = 50e6  # VTK + CSV writes, compressed XML through meshio
FRAME_S = 0.01  # fixed cost of one output frame (two VTK pieces, their indexes, CSV rows)
CHECKPOINT_S = 0.005  # fixed cost of one checkpoint (an uncompressed .npz, fsync)
MAX_MEASURED = 2e5  # grains (or cells) above which the cost is modelled
#: cells longer than wide (or wider than long) by more than this: the per-cell costs of
#: the model (measured on near-square cells) do not hold (``fluid.cells = [1000000, 2]``:
#: modelled 19 s, the run took 323 s and then failed its first AMG solve; such meshes,
#: beyond ``fvdem.case.checks.MAX_CELL_ASPECT``, are now refused at load), so a mesh too
#: large to measure gets no figure; one small enough is measured on itself as any other
MAX_ASPECT = 100.0


@dataclass
class Estimate:
    """Predicted wall time of a run, s, and how it was obtained."""

    total_s: float
    dem_s: float
    gas_s: float
    output_s: float
    method: str  # "measured" or "modelled"
    startup_s: float
    steps: int
    gas_steps: int
    measured_steps: int = 0
    measured_gas_steps: int = 0


def _counts(case):
    steps = max(int(math.ceil(case.time.end / case.time.dt - 1e-9)), 1)
    every = int(getattr(case.time, "fluid_every", 1) or 1)
    gas = 0 if case.fluid.model == "none" else int(math.ceil(steps / every))
    return steps, every, gas


def _output_s(case, n, ncells, measured=None):
    """Cost of the VTK frames and checkpoints, s: ``measured`` (s per frame, s per
    checkpoint) or modelled per file and byte."""
    o = case.output
    frames = max(int(round(case.time.end / o.interval)), 1) + 1
    if not getattr(o, "vtk", True):
        frames = 0
    ckpt = max(int(round(case.time.end / (getattr(o, "checkpoint_interval", None)
                                          or case.time.end))), 1) + 1
    if measured is not None:
        return frames * measured[0] + ckpt * measured[1]
    return (frames * (FRAME_S + (150.0 * n + 80.0 * ncells) / OUTPUT_BYTES_PER_S)
            + ckpt * (CHECKPOINT_S + 100.0 * n / OUTPUT_BYTES_PER_S))


def _measure_output(sim):
    """Wall s of one output frame (both VTK pieces) and of one checkpoint of ``sim``,
    written into a temporary directory; None where the writers are not available."""
    import tempfile

    try:
        from fvdem.io.checkpoint import save_checkpoint
        from fvdem.io.vtk import VTKSeries
        p, fl = sim.particles, sim.fluid
        arrays = {"radius": p.radius, "velocity": p.velocity, "force": p.force,
                  "fluid_force": p.fluid_force, "id": p.id, "fixed": p.fixed}
        with tempfile.TemporaryDirectory() as tmp:
            times = []
            for k in range(2):  # the second one: modules loaded, files exist
                t0 = perf_counter()
                VTKSeries(tmp, "particles", fresh=k == 0).write_particles(k, p.position, arrays)
                if fl.name != "none":
                    VTKSeries(tmp, "fluid", fresh=k == 0).write_fluid(k, fl.grid, fl.cell_data())
                times.append(perf_counter() - t0)
            t0 = perf_counter()
            save_checkpoint(tmp, 0, {"particles": p.state(), "fluid": fl.state()}, {"time": 0.0})
            return times[-1], perf_counter() - t0
    except Exception:  # noqa: BLE001  (an estimate never fails a check)
        return None


def _since_process_start() -> float:
    """Seconds since this process started (interpreter, imports, case loading), or 1."""
    try:
        with open("/proc/self/stat") as fh:
            start = float(fh.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as fh:
            up = float(fh.read().split()[0])
        return max(up - start / os.sysconf("SC_CLK_TCK"), 0.0)
    except (OSError, ValueError, IndexError, AttributeError):
        return 1.0


def _modelled(case, n, ncells):
    steps, _, gas_steps = _counts(case)
    dem = DEM_NS * 1e-9 * n * steps
    gas = GAS_US_PER_CELL.get(case.fluid.model, 10.0) * 1e-6 * ncells * gas_steps
    out = _output_s(case, n, ncells)
    return Estimate(1.0 + dem + gas + out, dem, gas, out, "modelled", 1.0, steps, gas_steps)


class _CompileClock(nb_event.Listener):
    """Seconds numba spends compiling (outermost ``numba:compile`` events), while
    installed (``with clock:``)."""

    def __init__(self):
        super().__init__()
        self.total, self._depth, self._t0 = 0.0, 0, 0.0

    def on_start(self, event):
        if self._depth == 0:
            self._t0 = perf_counter()
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            self.total += perf_counter() - self._t0

    def __enter__(self):
        nb_event.register("numba:compile", self)
        return self

    def __exit__(self, *exc):
        nb_event.unregister("numba:compile", self)


def _measure_warm(sim, every, left, budget, clock, tries=3):
    """:func:`_measure`, again while numba compiled something during the stretch (a
    kernel first used there); the step counts of all stretches."""
    done = gas_done = 0
    for _ in range(tries):
        c0 = clock.total
        dem_per, gas_per, d, g = _measure(sim, every, max(left - done, 1), budget)
        done, gas_done = done + d, gas_done + g
        if clock.total == c0 or done >= left:
            break
    return dem_per, gas_per, done, gas_done


def _measure(sim, every, left, budget):
    """Step whole gas intervals for ~budget s: (DEM s per step, gas s per gas step,
    DEM steps, gas steps)."""
    fl = sim.fluid
    g0 = sum(getattr(fl, "timings", {}).values())
    done = chunks = gas_done = 0
    t0 = perf_counter()
    while done < left and (perf_counter() - t0 < budget or chunks < 3):
        s0 = sim.step_count
        k = min(every - s0 % every if s0 % every else every, left - done)
        sim.step(k)  # whole gas intervals (the first one completes the warm-up's)
        done += k
        chunks += 1
        gas_done += (s0 + k - 1) // every - (s0 - 1) // every  # gas steps among them
    wall = perf_counter() - t0
    gas_done = gas_done if fl.name != "none" else 0
    gas_per = (sum(getattr(fl, "timings", {}).values()) - g0) / gas_done if gas_done else 0.0
    dem_per = max(wall / max(done, 1) - (gas_per / every if gas_done else 0.0), 0.0)
    return dem_per, gas_per, done, gas_done


def _pack(sim, case) -> bool:
    """Move the free grains into a hexagonal bed at rest, piled against gravity and clear
    of the fixed grains; False (grains untouched) where that cannot be done.

    Every free grain takes the largest free radius (masses kept) so that all lattice
    neighbours touch: 3 contacts per grain, the dearer bound of a settled bed (a
    polydisperse bed settled under gravity has ~2: 1.86 on cases/settling-box, where a
    lattice of the true radii had none and cost half a settled bed's per-step time).
    The estimate's simulation is thrown away afterwards.
    """
    from scipy.spatial import cKDTree

    p = sim.particles
    free = ~p.fixed
    g = np.asarray(case.domain.gravity, dtype=float)
    if not free.any() or not np.hypot(*g) > 0:
        return False
    d = 2.0 * float(p.radius[free].max()) * 0.9995  # the largest grains just in contact
    (x0, y0), (lx, ly) = case.domain.origin, case.domain.size
    rows = np.arange(int((ly - d) / (d * math.sqrt(3) / 2)) + 1)
    xs = np.arange(int((lx - 1.5 * d) / d) + 1)
    X = x0 + d / 2 + xs[None, :] * d + (rows[:, None] % 2) * d / 2
    Y = np.broadcast_to(y0 + d / 2 + rows[:, None] * d * math.sqrt(3) / 2, X.shape)
    sites = np.column_stack([X.ravel(), Y.ravel()])
    if p.fixed.any():
        dist, _ = cKDTree(p.position[p.fixed]).query(sites)
        sites = sites[dist > float(p.radius[p.fixed].max()) + d / 2]
    if len(sites) < free.sum():
        return False
    order = np.argsort(sites @ (g / np.hypot(*g)) * -1.0, kind="stable")
    p.position[free] = sites[order[:free.sum()]]
    p.radius[free] = 0.5 * d / 0.9995
    p.velocity[free] = 0.0
    p.fluid_force[...] = 0.0
    sim.engine.invalidate()
    if sim.fluid.name != "none":  # a fresh gas around the bed, not the old gas's history
        sim.fluid = type(sim.fluid)(case, p)
    return True


def estimate_run(case, budget=2.0) -> Estimate:
    """Estimate the wall time of ``fvdem run`` on ``case`` (measured for ~``budget`` s).

    The case's own start is stepped for half the budget; with gravity, its free grains
    are then packed into a bed at rest (:func:`_pack`) and stepped for the other half,
    and the dearer of the two states is taken per DEM step and per gas step: grains
    that fall and settle cost up to 3 times more per step at the end than at the start
    (measured on cases/settling-box), and most runs end with a bed.
    """
    n = len(case.initial["radius"])
    cells = case.fluid.cells if case.fluid.model != "none" else None
    ncells = int(cells[0]) * int(cells[1]) if cells else 0
    if n > MAX_MEASURED or ncells > MAX_MEASURED:
        return _modelled(case, n, ncells)
    from fvdem.errors import FvdemError
    from fvdem.run.simulation import Simulation

    steps, every, gas_steps = _counts(case)
    with _CompileClock() as clock:
        t_start = perf_counter()
        sim = Simulation(case, write=False)
        sim.step(1)  # numba kernels and the first neighbour list (not typical)
        # the process's age already holds the time since t_start (it is measured now);
        # what numba compiled is cached for the run, which only loads it
        startup = max(_since_process_start(), perf_counter() - t_start)
        startup = max(startup - clock.total, perf_counter() - t_start - clock.total, 0.0)
        written = _measure_output(sim)
        dem_per, gas_per, done, gas_done = _measure_warm(sim, every, steps - 1, budget / 2,
                                                         clock)
        try:
            if done < steps - 1 and _pack(sim, case):
                sim.step(every)  # the bed forms its contacts
                dem2, gas2, done2, gas_done2 = _measure_warm(sim, every, steps, budget / 2,
                                                             clock)
                dem_per, gas_per = max(dem_per, dem2), max(gas_per, gas2)
                done, gas_done = done + done2, gas_done + gas_done2
        except FvdemError:  # a packed bed the case's contacts cannot hold: keep the start
            pass
    dem = dem_per * steps
    gas = gas_per * gas_steps
    out = _output_s(case, n, ncells, written)
    return Estimate(startup + dem + gas + out, dem, gas, out, "measured", startup, steps,
                    gas_steps, done, gas_done)


def cell_aspect(case) -> float:
    """Aspect ratio of the gas cells (>= 1; 1 without a gas model)."""
    if case.fluid.model == "none":
        return 1.0
    (lx, ly), (nx, ny) = case.domain.size, case.fluid.cells
    dx, dy = lx / int(nx), ly / int(ny)
    return max(dx / dy, dy / dx)


def estimate_lines(case, budget=2.0) -> list[str]:
    """The ``fvdem check`` line(s) of the run-time estimate."""
    aspect = cell_aspect(case)
    n = len(case.initial["radius"])
    ncells = 0 if case.fluid.model == "none" else int(np.prod(case.fluid.cells))
    if aspect > MAX_ASPECT and max(n, ncells) > MAX_MEASURED:
        (lx, ly), (nx, ny) = case.domain.size, case.fluid.cells
        return [f"estimate  none: warning: 'fluid.cells' = {list(case.fluid.cells)!r} makes "
                f"cells of aspect ratio {aspect:.3g} (dx = {lx / nx:.3g} m, dy = "
                f"{ly / ny:.3g} m) on a mesh too large to measure quickly; the modelled "
                f"costs of near-square cells do not hold there and the pressure solves need "
                f"more iterations (above aspect {MAX_ASPECT:g} no modelled figure is given): "
                "choose fluid.cells in proportion to domain.size"]
    e = estimate_run(case, budget)
    how = (f"measured on {e.measured_steps} DEM and {e.measured_gas_steps} gas steps"
           if e.method == "measured" else "modelled: too large to measure quickly, from "
           "per-grain and per-cell costs of near-square meshes (a rough figure)")
    gas = f" + gas {e.gas_s:.3g} s" if e.gas_steps else ""
    lines = [f"estimate  ~{e.total_s:.3g} s wall: start-up {e.startup_s:.2g} s + DEM "
             f"{e.dem_s:.3g} s{gas} + output {e.output_s:.2g} s, {e.steps} steps ({how})"]
    if getattr(case, "stops", None):
        kinds = ", ".join(s.kind for s in case.stops)
        rate = (e.total_s - e.startup_s) / case.time.end if case.time.end > 0 else 0.0
        end, per = f"{case.time.end:.6g} s", f"~{rate:.3g} s of wall per simulated second"
        tau = (getattr(case, "scales", None) or {}).get("tau")
        if tau:  # a darcy-units case: its file gives times in tau
            end = f"{case.time.end / tau:.6g} tau ({case.time.end:.4g} s)"
            per = f"~{rate * tau:.3g} s of wall per tau"
        lines.append(f"          an upper bound: the run to time.end = {end}; its "
                     f"[[time.stop]] ({kinds}) may end it sooner ({per})")
    return lines
