"""The seed's cell-averaged grain velocity in the SIMPLE drag (seed 2.2.2 eq. 2.20's U,
"the particle velocity vector averaged in a cell"; seed 4.2.1's cause of the wall
currents), ``[fluid.simple.coupling] grain_velocity = "cell-average"``
(docs/studies/falling-layer.md, "The seed's cell-averaged grain velocity")."""

import numpy as np
import pytest

import fvdem
from fvdem.errors import CaseError
from fvdem.models.simple.exchange import cell_averaged_velocity
from fvdem_studies.falling_layer.wall_currents import KEY, profile

# the seed's falling layer in a box of 24 x 40 d (12 x 20 cells of 2 d): fixed grains as
# the side and bottom walls, a hexagonal layer of 4 mm grains between 90 and 140 mm
SMALL_LAYER = {
    "case": {"title": "small SIMPLE falling layer", "seed": 5},
    "domain": {"size": [0.096, 0.16], "gravity": [0.0, -9.81],
               "boundaries": {"left": "grains", "right": "grains", "bottom": "grains",
                              "top": "wall"}},
    "particles": {"diameter": 0.004, "density": 2700.0,
                  "region": [{"fill": "hex", "box": [0.0, 0.09, 0.096, 0.14],
                              "pitch": 0.00442}]},
    "contact": {"stiffness": 6400.0, "damping": 0.009, "damping_mode": "relative"},
    "fluid": {"model": "simple", "cells": [12, 20], "void_mapping": "slab",
              "simple": {"density": 1.205, "viscosity": 1.8e-5},
              "boundaries": {"left": "closed", "right": "closed", "bottom": "closed",
                             "top": "closed"}},
    "time": {"end": 0.1, "dt": "auto", "fluid_every": 20},
    "output": {"interval": 0.01},
}


def _csr(groups):
    """Grain-major CSR (indptr, cells, areas) from a list of [(cell, area), ...]."""
    indptr = np.cumsum([0] + [len(g) for g in groups])
    cells = np.array([c for g in groups for c, _ in g], dtype=np.int64)
    areas = np.array([a for g in groups for _, a in g], dtype=float)
    return indptr, cells, areas


def test_cell_average_of_one_velocity_is_that_velocity_and_a_lone_grain_keeps_its_own():
    indptr, cells, areas = _csr([[(0, 1.0), (1, 0.5)], [(1, 2.0)], [(3, 0.7)]])
    v = np.tile([0.3, -1.2], (3, 1))
    np.testing.assert_allclose(cell_averaged_velocity(indptr, cells, areas, v, 4), v,
                               rtol=1e-15)
    v = np.array([[0.3, -1.2], [0.0, 0.0], [2.0, 5.0]])
    out = cell_averaged_velocity(indptr, cells, areas, v, 4)
    np.testing.assert_array_equal(out[2], v[2])      # alone in its cell


def test_cell_average_keeps_the_area_weighted_momentum_and_a_fixed_neighbour_slows_it():
    """sum_g w_g u_g is kept (w_g = the grain's deposited area: the double average is
    conservative), and a falling grain sharing its cell with a grain at rest (a wall
    grain) gets a smaller velocity, by the area-weighted mean: the seed's mechanism."""
    rng = np.random.default_rng(3)
    groups = [[(int(c), float(a)) for c, a in zip(rng.choice(9, 2, replace=False),
                                                  rng.uniform(0.1, 1.0, 2))]
              for _ in range(12)]
    indptr, cells, areas = _csr(groups)
    v = rng.normal(size=(12, 2))
    out = cell_averaged_velocity(indptr, cells, areas, v, 9)
    w = np.array([sum(a for _, a in g) for g in groups])
    np.testing.assert_allclose(w @ out, w @ v, rtol=1e-13)
    indptr, cells, areas = _csr([[(0, 1.0)], [(0, 3.0)]])   # falling grain, wall grain
    out = cell_averaged_velocity(indptr, cells, areas, np.array([[0.0, -1.0], [0.0, 0.0]]), 1)
    np.testing.assert_allclose(out[:, 1], [-0.25, -0.25], rtol=1e-15)


def test_newton_third_law_holds_with_the_cell_averaged_velocity(make_case):
    case = make_case(SMALL_LAYER, {KEY: "cell-average", "time.end": 0.004}, name="layer")
    sim = fvdem.Simulation(case, write=False)
    sim.step(4 * case.time.fluid_every)
    F = sim.fluid.grain_forces(sim.particles)
    sx, sy = sim.fluid.gas_source
    scale = np.abs(F).sum()
    assert scale > 0
    assert abs(F[:, 0].sum() + sx.sum()) < 1e-12 * scale
    assert abs(F[:, 1].sum() + sy.sum()) < 1e-12 * scale


def test_default_is_each_grains_own_velocity_and_the_option_changes_the_forces(make_case):
    runs = {}
    for value in (None, "own", "cell-average"):
        ov = {"time.end": 0.004} if value is None else {KEY: value, "time.end": 0.004}
        case = make_case(SMALL_LAYER, ov, name=str(value))
        sim = fvdem.Simulation(case, write=False)
        sim.step(4 * case.time.fluid_every)
        runs[value] = sim.particles.fluid_force.copy()
    np.testing.assert_array_equal(runs[None], runs["own"])
    assert np.abs(runs["cell-average"] - runs["own"]).max() > 1e-3 * np.abs(runs["own"]).max()


def test_cell_average_needs_the_cell_void_fraction(case_dir):
    d = case_dir(SMALL_LAYER, name="layer", overrides={KEY: "cell-average",
                               "fluid.simple.coupling.void_fraction": "smoothed"})
    with pytest.raises(CaseError, match=r"fluid\.simple\.coupling\.grain_velocity.*cell"):
        fvdem.load_case(d)


@pytest.mark.slow
def test_cell_averaged_velocity_strengthens_the_wall_currents(case_dir):
    """Seed 4.2.1: with the cell-averaged grain velocity the wall grains (at rest) slow the
    velocity that the falling grains in the wall cells have in the drag, so the gas meets
    less resistance there and "flow[s] up along the walls" more easily. Measured on this
    layer over 0.02-0.08 s (the fall; the layer at -0.48 m/s under both): the upward
    superficial gas velocity in the outermost columns 0.2527 -> 0.2581 m/s, in the middle
    half 0.1924 -> 0.1900, the wall-middle contrast 0.0603 -> 0.0680 m/s (+13 %)."""
    d = case_dir(SMALL_LAYER, name="layer")
    own = profile(d, {KEY: "own"}, 0.02, 0.08)
    avg = profile(d, {KEY: "cell-average"}, 0.02, 0.08)
    assert avg["q"][0] > own["q"][0] and avg["q"][-1] > own["q"][-1]   # both walls
    assert avg["middle"] <= own["middle"]
    assert avg["contrast"] > 1.05 * own["contrast"]
    # the fall itself is the same: the layer's mean velocity within 1 %
    assert avg["v_layer"] == pytest.approx(own["v_layer"], rel=0.01)
