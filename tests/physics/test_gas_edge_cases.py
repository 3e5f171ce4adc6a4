"""Gas-model edge cases found in review: inflow balance, grain flux at sides, gas velocity,
restarts through the driver. Cases: the "bed" base of tests/conftest.py with overrides."""

import math

import numpy as np
import pytest

import fvdem
import fvdem.case.checks

# the "bed" base of tests/conftest.py (a fixed lattice at mid-height in a 22 x 44 d box)
# under the Darcy model with an inflow u at the bottom, as tests/physics/test_model_comparison.py
DARCY_BED = {"fluid.model": "darcy", "time.dt": "auto"}


def inflow(u):
    return {"fluid.boundaries.bottom": {"velocity": [0.0, u]}}


def moving_bed(box, velocity=(0.0, -0.01)):
    """The bed's lattice over ``box``, free and moving at ``velocity``."""
    return {"particles.region": [{"fill": "square", "box": box, "pitch": 0.0044,
                                  "velocity": list(velocity)}]}


def test_simple_rejects_a_net_inflow_without_a_pressure_side(make_case):
    with pytest.raises(fvdem.CaseError, match="no pressure side"):
        make_case("bed", {**inflow(0.1), "fluid.boundaries.top": "closed"})
    # balanced inflow and outflow are fine
    make_case("bed", {**inflow(0.1), "fluid.boundaries.top": {"velocity": [0.0, 0.1]}},
              name="ok")


def test_darcy_grains_never_flow_through_a_pressure_side(make_case):
    """Grains moving down onto the bottom: the source -P0 div u of the bottom row is the
    same whether the gas bottom is closed or at a fixed pressure (no grain flux there)."""
    src = {}
    for name, bottom in (("closed", "closed"), ("pressure", {"pressure": 0.0})):
        case = make_case("bed", {**DARCY_BED, **moving_bed([0.0, 0.0, 0.088, 0.088]),
                                 "fluid.boundaries.bottom": bottom}, name=name)
        sim = fvdem.Simulation(case, write=False)
        sim.fluid.update_fields(sim.particles)
        src[name] = sim.fluid.fields.source.reshape(sim.fluid.grid.shape)
    assert np.abs(src["closed"][:, 0]).max() > 0  # the grains do compress the bottom row
    np.testing.assert_allclose(src["pressure"], src["closed"], rtol=1e-12, atol=0)


def test_darcy_velocity_is_the_gas_velocity(make_case):
    """A uniform bed filling a periodic box and moving at U drags no relative flow:
    the gas moves with it, v = u + q / phi = U."""
    periodic = {s: "periodic" for s in ("left", "right", "bottom", "top")}
    case = make_case("bed", {**DARCY_BED, **moving_bed([0.0, 0.0, 0.088, 0.176]),
                             "domain.boundaries": periodic, "fluid.boundaries": periodic})
    sim = fvdem.Simulation(case, write=False)
    sim.step(20)
    u, v = sim.fluid.velocity
    wu, wv = sim.fluid.relative_velocity
    np.testing.assert_allclose(v, -0.01, rtol=1e-6)
    assert np.abs(wv).max() < 1e-6 * 0.01


#: the bed's lattice free to move (no gravity: the gas lifts it)
FREE_BED = {"particles.region": [{"fill": "square", "box": [0.0, 0.044, 0.088, 0.132],
                                  "pitch": 0.0044}], "time.dt": "auto"}


@pytest.mark.parametrize("model", ["darcy", "simple"])
def test_resume_through_the_driver_is_bit_identical(case_dir, model):
    over = {**FREE_BED, **inflow(0.5), "fluid.model": model, "time.end": 0.004,
            "output.interval": 0.0005, "output.checkpoint_interval": 0.001,
            "output.vtk": False}
    full = fvdem.Simulation(fvdem.load_case(case_dir("bed", over, name="a"))).run()
    part = case_dir("bed", over, name="b")
    fvdem.Simulation(fvdem.load_case(part, {"time.end": 0.0025})).run()
    resumed = fvdem.Simulation(fvdem.load_case(part), resume=True)
    # the gas fields describe the restored grains, not the initial ones
    fresh = fvdem.Simulation(fvdem.load_case(part), write=False)
    assert not np.array_equal(resumed.fluid.void_fraction, fresh.fluid.void_fraction)
    resumed.run()
    assert np.array_equal(full.particles.position, resumed.particles.position)
    assert np.array_equal(full.fluid.pressure, resumed.fluid.pressure)
    assert (full.case.path / "postProcessing" / "fluid.csv").read_text() == \
        (part / "postProcessing" / "fluid.csv").read_text()


@pytest.mark.parametrize("solver", ["direct", "amg"])
def test_absurd_inflow_is_a_convergence_error_not_a_traceback(make_case, solver,
                                                               monkeypatch):
    """Issue 12: an inflow of 1e8 m/s ends in one ConvergenceError naming the time and what
    to change, whichever pressure solver (it used to be a pyamg traceback). The loader now
    refuses such inflows (fvdem.case.checks.MAX_GAS_SPEED); lifted here to reach the
    solver."""
    monkeypatch.setattr(fvdem.case.checks, "MAX_GAS_SPEED", math.inf)
    case = make_case("bed", {**FREE_BED, **inflow(1e8), "fluid.model": "simple",
                             "fluid.simple.pressure_solver": solver,
                             "fluid.simple.max_iterations": 20})
    sim = fvdem.Simulation(case, write=False)
    with pytest.raises(fvdem.errors.ConvergenceError, match=r"t = 0 s.*smaller gas step"):
        sim.step(50)


def test_one_cell_per_axis_is_refused_by_both_models(make_case):
    """fluid.cells: the schema takes >= 1 (model none), the gas models need 2 per axis;
    the docs say so (docs/case-reference.md) and both models refuse with the key."""
    for model in ("darcy", "simple"):
        with pytest.raises(fvdem.CaseError, match=r"'fluid.cells' = \[1, 20\].*at least 2"):
            make_case("bed", {**inflow(0.1), "fluid.cells": [1, 20], "fluid.model": model},
                      name=model)


@pytest.mark.parametrize("model", ["darcy", "simple"])
def test_diagnostics_survive_a_restart_between_gas_steps(make_case, model):
    """Issue 12.8: a model restored from state() between two gas steps reports the same
    diagnostics (iterations, residual, forces) and cell fields as the one it was saved
    from, although the grains have moved since the last gas step."""
    case = make_case("bed", {**FREE_BED, **inflow(0.5), "fluid.model": model})
    sim = fvdem.Simulation(case, write=False)
    sim.step(3 * case.time.fluid_every + 2)  # two DEM steps after a gas step
    saved = {k: np.copy(v) for k, v in sim.fluid.state().items()}
    again = fvdem.Simulation(case, write=False)
    again.particles.set_state(sim.particles.state())
    again.fluid.set_state(saved)
    again.fluid.refresh(again.particles)
    assert again.fluid.diagnostics() == sim.fluid.diagnostics()
    assert sim.fluid.diagnostics()["iterations"] >= 1
    a, b = again.fluid.cell_data(), sim.fluid.cell_data()
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize(("scheme", "solver"), [("implicit", "direct"), ("implicit", "amg"),
                                               ("crank-nicolson", "cg"), ("explicit", "auto")])
def test_darcy_non_finite_state_stops_at_once_with_the_time(scheme, solver):
    """Issue 12 (docs/reliability.md row 15): a non-finite Darcy pressure ends the gas step
    with a ConvergenceError naming the model, the time and what to change, whichever
    scheme and solver (the explicit scheme used to carry NaN on silently)."""
    from fvdem.models.darcy import DarcyModel
    from fvdem.analysis.force_balance import grains, stand_in_case
    case = stand_in_case((1e-3, 1e-3), (8, 8), 1e-5, scheme=scheme, solver=solver,
                         substeps=50, background_pressure=1e3,
                         boundaries={"bottom": ("pressure", 300.0), "top": ("pressure", 0.0)})
    p = grains(np.zeros((0, 2)), np.zeros(0))
    m = DarcyModel(case, p)
    m.advance(p, 1e-7, 0.0)
    m.pressure[2, 3] = np.nan
    with pytest.raises(fvdem.errors.ConvergenceError,
                       match=r"darcy failed at t = 0.25 s.*(not finite|non-finite).*smaller"):
        m.advance(p, 1e-7, 0.25)


@pytest.mark.parametrize("model", ["simple", "darcy"])
def test_solver_failures_are_one_line_and_exit_4_through_the_cli(case_dir, capsys, model,
                                                                monkeypatch):
    """Row 15 of docs/reliability.md: a real solver failure (pyamg on an inflow of 1e8 m/s
    for SIMPLE, an inflow of 1e300 m/s overflowing Darcy's pressure) is one line on stderr
    naming the time, no traceback, exit 4, and an ERROR line in log.fvdem (the loader's
    refusal of such inflows, row 9f, lifted to reach the solvers)."""
    from fvdem.tools.cli import main
    monkeypatch.setattr(fvdem.case.checks, "MAX_GAS_SPEED", math.inf)
    ov = {"fluid.model": model, "time.end": 0.005, "output.interval": 0.001,
          "fluid.boundaries.bottom": {"velocity": [0.0, 1e8 if model == "simple" else 1e300]},
          "fluid.simple": {"pressure_solver": "amg", "max_iterations": 20}}
    d = case_dir("bed", ov)
    assert main(["run", str(d), "--no-progress"]) == 4
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [s for s in err.splitlines() if s.strip()]
    print(lines)
    assert len(lines) == 1 and "at t = 0 s" in lines[0] and "try" in lines[0], err
    log = (d / "log.fvdem").read_text()
    assert "ERROR" in log and "t = " in log
