"""The viscous gas's self-induced velocity estimate (``slip = "undisturbed"`` with
``fluid.simple.viscous = true``; :mod:`fvdem.coupling.selfinduced`, docs/coupling.md).

* The closed form of the transverse mode ``H(q_t, R)`` equals the direct quadrature of
  its defining integral.
* The factor ``tau(R)`` tends to 1 at high kernel Reynolds number (the inviscid estimate,
  by construction) and, in a box much wider than the kernel, equals the unbounded
  slab's response, derived independently in polar coordinates:
  ``du = F / (4 pi^2 mu D) int_0^inf exp(-q^2/2) (2 pi / R^2) (sqrt(q^2 + R^2) - q) dq``.
* The case loader accepts the viscous gas with the undisturbed slip (it refused it while
  the estimate was the inviscid one).
* A lone fixed grain in a uniform upflow with the viscous gas, the smoothed kernel and
  the undisturbed slip gets the isolated-sphere drag 3 pi mu d U (1 + 0.15 Re^0.687)
  (Schiller & Naumann 1933) within 5 % (the closure's own Wen-Yu factor included) at
  Re = 0.1 and 100 on cells of 2 d and 4 d (measured 1.036, 1.044, 1.002, 1.002). The
  recipe of docs/coupling.md for Re down to 0.1: a 12 d kernel (on the default 6 d one
  lambda ~ 0.9 at Re = 0.1 and the grain gets 1.15); the box 96 d x 192 d with the grain
  at mid-height (the estimate assumes an unbounded stream: a grain 16 d above the inflow
  gets 1.077 at Re = 1).
* The SIMPLE permeability of a random array at porosity 0.86 with the viscous gas and the
  smoothed void fraction on cells of 2 d, 1.25 d and 0.8 d: within 5 % of each other.
"""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

import fvdem
from fvdem.analysis import permeability_simple
from fvdem.coupling import selfinduced

MU, RHO, D = 1.8e-5, 1.205, 1e-3


def _mode_by_quadrature(q, R):
    def f(x):
        return math.exp(-(x * x + q * q) / 2) * q * q / ((x * x + q * q) ** 2 + R * R * x * x)
    c = q * q / R                           # the Lorentzian's width at high R
    edges = [0.0] + [c * m for m in (0.1, 1, 10, 100) if c * m < 12] + [12.0, np.inf]
    return 2 * sum(quad(f, a, b, limit=400)[0] for a, b in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("q", [0.01, 0.3, 1.0, 3.0])
@pytest.mark.parametrize("R", [1e-3, 0.3, 3.0, 100.0])
def test_closed_form_mode_equals_its_integral(q, R):
    assert selfinduced.oseen_mode(q, R) == pytest.approx(_mode_by_quadrature(q, R), rel=1e-7)


def test_factor_tends_to_the_inviscid_estimate_at_high_reynolds_number():
    S, L = 6e-3, 0.096
    tau = selfinduced.viscous_factor([1e3, 1e4, 1e5], S, L)
    assert np.all(np.abs(tau - 1) < [2e-3, 2e-4, 2e-5])
    assert np.all(np.diff(selfinduced.viscous_factor(np.logspace(-3, 4, 30), S, L)) > 0)


@pytest.mark.parametrize("R", [1.0, 3.0, 30.0])
def test_factor_in_a_wide_box_is_the_unbounded_slabs_response(R):
    """``tau (1 - sqrt(2 pi) S / L)`` = unbounded response / inviscid response, L = 4000 S
    (the mode sum against the polar integral; the box's own share is sqrt(2 pi) S / L)."""
    S, L = 1.0, 4000.0
    polar = quad(lambda q: math.exp(-q * q / 2) * 2 * math.pi / R**2
                 * (math.sqrt(q * q + R * R) - q), 0, np.inf)[0]
    unbounded = polar / (math.pi * math.sqrt(2 * math.pi) / R)
    tau = selfinduced.viscous_factor(R, S, L)[0]
    assert tau * (1 - math.sqrt(2 * math.pi) * S / L) == pytest.approx(unbounded, rel=2e-3)


def test_table_interpolates_the_factor():
    from fvdem.models.simple.exchange.kernels import viscous_tau
    tab = selfinduced.factor_table(2e-5, 3e-5, 1e-3, 2e-3, 0.096, 0.05)
    S = math.sqrt(2 * 3e-5 + 2e-3**2 / 6)                 # slip along x: across it, y
    for R in (0.05, 0.7, 9.0, 200.0):
        exact = selfinduced.viscous_factor(R, S, 0.05)[0]
        assert viscous_tau(tab, 0, R) == pytest.approx(exact, rel=2e-3)
    assert viscous_tau(tab, 1, 1e7) == 1.0


def test_loader_accepts_the_viscous_gas_with_the_undisturbed_slip(make_case):
    case = make_case("box", {"fluid.model": "simple", "fluid.cells": [8, 8],
                             "fluid.simple.viscous": True,
                             "fluid.simple.coupling.void_fraction": "smoothed",
                             "fluid.simple.coupling.slip": "undisturbed"})
    assert case.fluid.options.coupling.slip == "undisturbed"


W, H = 96, 192         # box, in d; the grain at mid-height (module docstring)
WIDTH = 12             # kernel bandwidth b, in d


def lone_grain(case_dir, cell, re, steps=15):
    U = re * MU / (RHO * D)
    dt = 0.2 * H * D / U
    case = {
        "case": {"title": "lone grain, viscous gas", "seed": 1},
        "domain": {"size": [W * D, H * D], "depth": D, "gravity": [0.0, 0.0]},
        "particles": {"diameter": D, "density": 2700.0, "file": "particles.csv"},
        "contact": {"stiffness": 100.0, "damping": 0.001},
        "fluid": {"model": "simple", "cells": [round(W / cell), round(H / cell)],
                  "void_mapping": "slab",
                  "simple": {"drag": "wen-yu", "tolerance": 1e-6, "max_iterations": 400,
                             "viscous": True,
                             "coupling": {"void_fraction": "smoothed", "slip": "undisturbed",
                                          "width": WIDTH * D}},
                  "boundaries": {"bottom": {"velocity": [0.0, U]}, "top": {"pressure": 0.0},
                                 "left": "closed", "right": "closed"}},
        "time": {"dt": dt, "end": steps * dt, "fluid_every": 1},
        "output": {"interval": 1e9},
    }
    csv = f"x,y,vx,vy,radius,fixed\n{48.3 * D},{(H / 2 + 0.2) * D},0,0,{D / 2},1\n"
    d = case_dir(case, None, name=f"lone-v-{cell}-{re}", files={"particles.csv": csv})
    sim = fvdem.Simulation(fvdem.load_case(d), write=False)
    sim.step(steps)
    f_sn = 3 * np.pi * MU * D * U * (1 + 0.15 * re**0.687)      # Schiller & Naumann
    return sim, float(sim.particles.fluid_force[0, 1]) / f_sn


@pytest.mark.parametrize("re", [0.1, 100.0])
@pytest.mark.parametrize("cell", [2.0, 4.0])
def test_lone_grain_in_the_viscous_gas_gets_isolated_sphere_drag(case_dir, cell, re):
    sim, ratio = lone_grain(case_dir, cell, re)
    assert ratio == pytest.approx(1.0, abs=0.05)
    sx, sy = sim.fluid.gas_source                 # Newton's third law, to round-off
    assert sy.sum() == pytest.approx(-sim.particles.fluid_force[0, 1], rel=1e-12)


PERM_CASE = Path(__file__).resolve().parents[2] / "cases" / "permeability-simple"


def test_permeability_with_the_viscous_gas_does_not_depend_on_the_mesh(case_dir):
    """cases/permeability-simple at 2-D porosity 0.86, viscous gas, smoothed void fraction
    (slip "cell": a bed), on cells of 2 d, 1.25 d and 0.8 d: kappa (seed eq. 5.3) within 5 %
    of each other (issue 18.5; docs/coupling.md, "Permeability against the mesh"; measured
    0.03 %). With algorithm = "auto", which picks SIMPLEC for the viscous gas on every mesh
    (SIMPLE, its choice for cells under a grain, diverged on the 0.8 d cells in the first
    gas step: residual 0.57 -> 1.6 in 100 iterations)."""
    base = tomllib.loads((PERM_CASE / "case.toml").read_text())
    region = {**base["particles"]["region"][0], "fraction": 0.14}
    kappas = []
    for cells in ([20, 30], [32, 48], [50, 75]):
        d = case_dir(base, {"fluid.cells": cells, "particles.region": [region],
                            "fluid.simple.viscous": True,
                            "fluid.simple.coupling.void_fraction": "smoothed",
                            "time.end": 40.0}, name=f"perm-v-{cells[0]}")
        sim = fvdem.Simulation(fvdem.load_case(d), write=False)
        assert sim.fluid.algorithm == "simplec"
        sim.step(20)
        kappas.append(permeability_simple(sim))
    assert max(kappas) / min(kappas) - 1 < 0.05


def test_check_warns_where_the_inflow_puts_a_grain_outside_the_estimates_range(make_case):
    """One 4 mm grain in a 100 d box of viscous gas on 2 d cells: at Re = 0.1 the default
    6 d kernel has lambda ~ 0.9 > 1/2 (a warning naming lambda), a 16 d kernel 0.3 and Re = 10
    0.04 (no warning)."""
    from fvdem.tools.check import coupling_lines

    def lines(re, width=None):
        u = re * MU / (RHO * 0.004)
        ov = {"domain.size": [0.4, 0.4], "domain.gravity": [0.0, 0.0], "fluid.model": "simple",
              "fluid.cells": [50, 50], "fluid.simple.viscous": True,
              "fluid.simple.coupling.void_fraction": "smoothed",
              "fluid.simple.coupling.slip": "undisturbed",
              "fluid.boundaries": {"bottom": {"velocity": [0.0, u]}, "top": {"pressure": 0.0}},
              "particles.region": [{"fill": "random", "count": 1,
                                    "box": [0.15, 0.15, 0.25, 0.25]}]}
        if width:
            ov["fluid.simple.coupling.width"] = width
        return [s for s in coupling_lines(make_case("box", ov, name=f"c{re}-{width}"))
                if "lambda" in s]

    (line,) = lines(0.1)
    assert line.startswith("warning") and "viscous gas" in line
    lam = float(line.split("lambda = ")[1].split()[0])
    assert 0.8 < lam < 0.95
    assert lines(0.1, width=0.064) == [] and lines(10.0) == []
