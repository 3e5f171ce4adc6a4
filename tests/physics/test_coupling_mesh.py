"""The SIMPLE coupling against the cell size (issue 18, items 3-6; docs/coupling.md).

* The Gaussian deposition (``coupling.void_fraction = "smoothed"``) conserves every
  grain's area (so the solid volume and momentum source) to round-off, at the sides too,
  keeps a uniform packing uniform up to the walls, and its deposit does not depend on
  the cells beyond the cell-integration error.
* Momentum: the force on the gas equals minus the force on the grains, to round-off.
* A lone fixed grain in a uniform upflow of air with ``smoothed`` + ``slip =
  "undisturbed"`` gets the isolated-sphere drag at the undisturbed slip,
  3 pi mu d U (1 + 0.15 Re^0.687) (Schiller & Naumann 1933), within 5 % on cells of
  1 d to 4 d for Re = 1-500 (the closure's own Wen-Yu factor eps^-2.7 ~ 1.026 included).
  At Re = 0.1 the linear self-induced estimate does not hold for the inviscid gas
  (lambda > 1, docs/coupling.md): that case is asserted to be outside the documented
  range, not to pass.
* The SIMPLE permeability (seed eq. 5.3) of a random array at porosity 0.86 with the
  smoothed void fraction on cells of 2 d, 1.25 d and 0.8 d: within 5 % of each other
  (inviscid gas; the viscous one: tests/physics/test_coupling_viscous.py).
* ``fvdem check`` warns when the cells are outside the coupling's range.
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import fvdem
from fvdem.tools.check import coupling_lines
from fvdem.coupling.kernels import gaussian_cell_weights
from fvdem.coupling.smoothing import CellFilter, KernelDeposition, cic_matrix
from fvdem.grid.mesh import StaggeredGrid
from fvdem.analysis import closure_permeability, permeability_simple

MU, RHO, D = 1.8e-5, 1.205, 1e-3
W, H = 96, 48          # lone-grain box, in d (closed sides; far enough: docs/coupling.md)


def test_kernel_conserves_each_grain_area_to_round_off():
    g = StaggeredGrid(7, 9, 0.07, 0.09)
    rng = np.random.default_rng(4)
    pos = rng.uniform([0.0, 0.0], [0.07, 0.09], (200, 2))
    pos[:4] = [[0.0, 0.0], [0.07, 0.09], [0.0005, 0.045], [0.0699, 0.0001]]  # corners, sides
    r = rng.uniform(0.001, 0.002, 200)
    indptr, cells, areas = KernelDeposition(g, 0.012).overlaps(pos, r)
    per_grain = np.add.reduceat(areas, indptr[:-1])
    assert np.allclose(per_grain, np.pi * r**2, rtol=4e-16 * 50, atol=0)
    assert cells.min() >= 0 and cells.max() < g.ncells
    assert (areas >= 0).all()
    total = np.bincount(cells, weights=areas, minlength=g.ncells).sum()
    assert total == pytest.approx(np.pi * (r**2).sum(), rel=1e-14)


def test_kernel_keeps_a_uniform_packing_uniform_up_to_the_walls():
    """A square lattice filling a closed box (first grains half a pitch from the sides):
    the smoothed solid fraction is the lattice's pi r^2 / p^2 in every cell, the wall
    cells included (the mirror images; a kernel only renormalised inside the box leaves the
    wall cells of this box 17 % short and the next ones 7 % over)."""
    d, p, n = 0.004, 0.0044, 20
    g = StaggeredGrid(8, 16, n * p, 2 * n * p)
    x, y = (np.arange(n) + 0.5) * p, (np.arange(2 * n) + 0.5) * p
    X, Y = np.meshgrid(x, y, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    ip, cells, areas = KernelDeposition(g, 6 * d).overlaps(pos, np.full(len(pos), d / 2))
    frac = np.bincount(cells, weights=areas, minlength=g.ncells) / g.cell_area
    assert frac == pytest.approx(np.pi * d**2 / 4 / p**2, rel=1e-3)


def test_factorised_filter_conserves_and_is_its_own_transpose():
    """The model's smoothed exchange (W = Omega F^T, exchange/filtered.py): F conserves a
    cell field's sum, keeps a uniform field uniform (mirror images), and gather is the
    exact transpose of spread (so Newton's third law is pairwise); the bilinear weights
    sum to one per grain and keep its centroid."""
    g = StaggeredGrid(9, 14, 0.09, 0.14)
    filt = CellFilter(g, 0.03)
    rng = np.random.default_rng(3)
    q, f = rng.random(g.shape), rng.random(g.shape)
    assert filt.spread(q).sum() == pytest.approx(q.sum(), rel=1e-14)
    assert filt.spread(np.ones(g.shape)) == pytest.approx(1.0, rel=1e-3)   # 3 sigma cut
    assert (filt.spread(q) * f).sum() == pytest.approx((q * filt.gather(f)).sum(), rel=1e-13)
    pos = rng.uniform([0.0, 0.0], [0.09, 0.14], (300, 2))
    om = cic_matrix(g, pos)
    assert np.asarray(om.sum(axis=1)).ravel() == pytest.approx(1.0, rel=1e-14)
    inner = ((pos[:, 0] > 0.005) & (pos[:, 0] < 0.085) & (pos[:, 1] > 0.005)
             & (pos[:, 1] < 0.135))
    xc, yc = (a.ravel() for a in g.cell_centers())
    assert (om @ xc)[inner] == pytest.approx(pos[inner, 0], abs=1e-15)
    assert (om @ yc)[inner] == pytest.approx(pos[inner, 1], abs=1e-15)


def test_kernel_deposit_is_the_gaussian_independent_of_the_cells():
    """Away from the sides the deposited solid area per unit area is the Gaussian
    sampled cell by cell: its centre value and its second moment do not depend on h."""
    sigma = 0.006 / np.sqrt(2)
    x0 = np.array([[0.0503, 0.0497]])
    for n in (25, 50, 100):
        g = StaggeredGrid(n, n, 0.1, 0.1)
        ip, cells, areas = gaussian_cell_weights(x0[:, 0], x0[:, 1], np.array([1.0]), sigma,
                                                 3.0, 0.0, 0.0, g.dx, g.dy, n, n)
        xc, yc = (a.ravel()[cells] for a in g.cell_centers())
        var = (areas * (xc - x0[0, 0]) ** 2).sum()
        # second moment: sigma^2 + h^2 / 12 (the cell's box), to the 3-sigma truncation
        assert var == pytest.approx(sigma**2 + g.dx**2 / 12, rel=0.03)


def lone_grain_dict(cell, re, coupling):
    U = re * MU / (RHO * D)
    dt = 0.2 * H * D / U
    case = {
        "case": {"title": "lone grain", "seed": 1},
        "domain": {"size": [W * D, H * D], "depth": D, "gravity": [0.0, 0.0]},
        "particles": {"diameter": D, "density": 2700.0, "file": "particles.csv"},
        "contact": {"stiffness": 100.0, "damping": 0.001},
        "fluid": {"model": "simple", "cells": [round(W / cell), round(H / cell)],
                  "void_mapping": "slab",
                  "simple": {"drag": "wen-yu", "tolerance": 1e-6, "max_iterations": 400,
                             "coupling": coupling},
                  "boundaries": {"bottom": {"velocity": [0.0, U]}, "top": {"pressure": 0.0},
                                 "left": "closed", "right": "closed"}},
        "time": {"dt": dt, "end": 15 * dt, "fluid_every": 1},
        "output": {"interval": 1e9},
    }
    csv = f"x,y,vx,vy,radius,fixed\n{48.3 * D},{16.2 * D},0,0,{D / 2},1\n"
    return case, csv, U


SMOOTH = {"void_fraction": "smoothed", "slip": "undisturbed"}


def lone_grain_ratio(case_dir, cell, re, coupling=SMOOTH, steps=15):
    case, csv, U = lone_grain_dict(cell, re, coupling)
    d = case_dir(case, None, name=f"lone-{cell}-{re}", files={"particles.csv": csv})
    sim = fvdem.Simulation(fvdem.load_case(d), write=False)
    sim.step(steps)
    f_sn = 3 * np.pi * MU * D * U * (1 + 0.15 * re**0.687)
    return sim, float(sim.particles.fluid_force[0, 1]) / f_sn


@pytest.mark.parametrize("re", [1.0, 50.0, 500.0])
@pytest.mark.parametrize("cell", [1.0, 2.0, 4.0])
def test_lone_grain_gets_isolated_sphere_drag_on_every_mesh(case_dir, cell, re):
    sim, ratio = lone_grain_ratio(case_dir, cell, re)
    assert ratio == pytest.approx(1.0, abs=0.05)
    # momentum: the gas takes exactly minus the grain's force (pairwise reaction)
    sx, sy = sim.fluid.gas_source
    f = sim.particles.fluid_force[0]
    assert sx.sum() == pytest.approx(-f[0], abs=1e-12 * abs(f[1]))
    assert sy.sum() == pytest.approx(-f[1], rel=1e-12)
    # solid volume of the smoothed deposit = the grain's
    solid3 = (1 - sim.fluid.void_fraction).sum() * sim.fluid.grid.cell_area * D
    assert solid3 == pytest.approx(np.pi / 6 * D**3, rel=1e-12)


def test_the_seeds_cell_coupling_depends_on_the_cells(case_dir):
    """The "before" of docs/coupling.md: with the cell void fraction and slip the lone
    grain's force changes by more than 2x between cells of 1 d and 4 d at Re = 1."""
    _, fine = lone_grain_ratio(case_dir, 1.0, 1.0, coupling={}, steps=8)
    _, coarse = lone_grain_ratio(case_dir, 4.0, 1.0, coupling={}, steps=8)
    assert fine < 0.25 and coarse / fine > 1.8


def test_check_warns_outside_the_couplings_range(make_case):
    base = {"fluid.model": "simple", "fluid.cells": [50, 50],
            "fluid.boundaries": {"bottom": {"velocity": [0.0, 0.01]}, "top": {"pressure": 0.0}}}
    fine = make_case("box", base, name="fine")             # cells of 1 mm = 0.25 d
    (line,) = coupling_lines(fine)
    assert line.startswith("warning") and "0.25 grain diameters" in line
    ok = make_case("box", {**base, "fluid.simple.coupling.void_fraction": "smoothed"},
                   name="smooth")                           # sigma = 4.2 d = 17 mm > 1 mm
    assert [s for s in coupling_lines(ok) if "wider than" in s] == []
    coarse = make_case("box", {**base, "fluid.cells": [2, 2],
                               "fluid.simple.coupling.void_fraction": "smoothed",
                               "fluid.simple.coupling.width": 0.01}, name="coarse")
    assert any("wider than the smoothing kernel" in s for s in coupling_lines(coarse))
    wide = make_case("box", {**base, "fluid.cells": [5, 5]}, name="wide")  # 2.5 d: fine
    assert coupling_lines(wide) == []
    # 60 grains in a 5 cm box: cells of 2-D solid fraction > 0.1 at the start
    bed = make_case("box", {**base, "fluid.simple.coupling.void_fraction": "smoothed",
                            "fluid.simple.coupling.slip": "undisturbed"}, name="bed")
    assert any("for dilute grains" in s for s in coupling_lines(bed))
    lone = make_case("box", {**base, "fluid.simple.coupling.void_fraction": "smoothed",
                             "fluid.simple.coupling.slip": "undisturbed",
                             "particles.region": [{"fill": "random", "count": 1,
                                                   "box": [0.0, 0.0, 0.05, 0.05]}]},
                     name="lone")
    assert not any("for dilute grains" in s for s in coupling_lines(lone))


def test_bad_coupling_key_is_one_clear_line(make_case):
    with pytest.raises(fvdem.CaseError, match="fluid.simple.coupling.slip.*allowed: cell, "
                                              "undisturbed"):
        make_case("box", {"fluid.model": "simple", "fluid.cells": [4, 4],
                          "fluid.simple.coupling.slip": "far"})


PERM_CASE = Path(__file__).resolve().parents[2] / "cases" / "permeability-simple"


def test_permeability_of_a_random_array_does_not_depend_on_the_mesh(case_dir):
    """cases/permeability-simple at 2-D porosity 0.86 on cells of 2 d, 1.25 d and 0.8 d
    with the smoothed void fraction: kappa (seed eq. 5.3) within 5 % of each other
    (measured 0.02 %; the cell void fraction gives 1 : 2.1 : 9.3, docs/coupling.md), and
    within 10 % of the closure's own permeability at the sample's mean porosity."""
    base = tomllib.loads((PERM_CASE / "case.toml").read_text())
    region = {**base["particles"]["region"][0], "fraction": 0.14}
    kappas = []
    for cells in ([20, 30], [32, 48], [50, 75]):
        d = case_dir(base, {"fluid.cells": cells, "particles.region": [region],
                            "fluid.simple.coupling.void_fraction": "smoothed",
                            "time.end": 40.0}, name=f"perm-{cells[0]}")
        sim = fvdem.Simulation(fvdem.load_case(d), write=False)
        sim.step(20)
        kappas.append(permeability_simple(sim))
    assert max(kappas) / min(kappas) - 1 < 0.05
    eps = 1 - 0.14 * 2 / 3                      # slab mapping, depth = d
    ref = closure_permeability(eps, 0.004, MU, slip=1e-5 / eps)
    assert kappas[0] == pytest.approx(ref, rel=0.10)
