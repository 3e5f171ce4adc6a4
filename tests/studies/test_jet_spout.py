"""The jet-bed and spouted-bed studies asserted (issue 20): cases/jet-bed against Merry
(1975), cases/spouted-bed against Mathur & Gishler (1955), each with the mass of its gas
and its grains conserved. Both are full runs of the ready cases (minutes each: slow).

Tolerances, and why (docs/studies/jet-bed.md, docs/studies/spouted-bed.md):

* jet penetration within a factor :data:`fvdem_studies.jet_bed.TOLERANCE` = 2 of
  Merry's: the comparison is one of magnitude (a slot through the slab against round
  orifices into 3-D beds; the void-fraction threshold alone moves the measured L from
  0.55 to 0.95 of Merry's);
* minimum spouting jet bracketed by :data:`fvdem_studies.spouted_bed.BRACKET` = (1.6,
  3) x Mathur & Gishler's translated by the flow per unit depth: no spout at the lower,
  a spout at the upper (the measured disagreement with a correlation of conical-base
  cylindrical columns, asserted so that it cannot drift unnoticed);
* the gas volume balance of every gas step (inflow - outflow - gain of gas volume in the
  cells) within the SIMPLE iterations' tolerance on the normalised mass residual,
  ``fluid.simple.tolerance`` (1e-5) of the inflow (the top is a pressure side, so the
  balance is the solver's, not round-off; measured 1.3e-9 for the jet, 0.5-1.9e-9 for
  the spouts); the grains' count and total mass exactly (no outlet, no insertion: the
  same bits at every gas step).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import fvdem
from fvdem_studies.balance import Balance
from fvdem_studies.jet_bed import TOLERANCE, jet_penetration
from fvdem_studies.spouted_bed import BRACKET, mathur_gishler_jet, run_spout

CASES = Path(__file__).resolve().parents[2] / "cases"


def _gas_tolerance(case):
    return case.fluid.options.tolerance


def _grains_kept(b, n0, m0):
    assert set(b.count) == {n0}
    assert set(b.mass) == {m0}  # the same sum of the same masses: exact


@pytest.mark.slow
def test_jet_penetration_within_a_factor_two_of_merry(tmp_path):
    d = tmp_path / "jet-bed"
    shutil.copytree(CASES / "jet-bed", d, ignore=shutil.ignore_patterns(
        "VTK", "postProcessing", "checkpoints", "log.fvdem", "case.resolved.toml"))
    case = fvdem.load_case(d, {"output.vtk": True})
    sim = fvdem.Simulation(case)
    n0, m0 = sim.particles.n, float(sim.particles.mass.sum())
    b = Balance()
    sim.add_callback("balance", b, b.schedule(sim))
    sim.run()
    res = jet_penetration(d, t_start=0.2)
    ratio = res["L_measured"] / res["L_merry"]
    assert 1.0 / TOLERANCE <= ratio <= TOLERANCE, res
    assert res["L_merry"] == pytest.approx(0.0344, rel=0.01)  # the docs' 34.4 mm
    print(f"jet: L = {res['L_measured']:.4g} m, Merry {res['L_merry']:.4g} m; gas balance "
          f"worst {b.worst_gas():.3g} of the inflow (allowed {_gas_tolerance(case):.3g})")
    assert b.worst_gas() <= _gas_tolerance(case), b.worst_gas()
    _grains_kept(b, n0, m0)


@pytest.mark.slow
def test_minimum_spouting_jet_bracketed_against_mathur_gishler():
    case = fvdem.load_case(CASES / "spouted-bed")
    mg = mathur_gishler_jet(case)
    assert mg["jet"] == pytest.approx(5.76, rel=0.01)  # the docs' value
    runs = {}
    for f in BRACKET:
        b = Balance()
        runs[f] = run_spout(CASES / "spouted-bed", f * mg["jet"], callback=b)
        assert b.worst_gas() <= _gas_tolerance(case), (f, b.worst_gas())
        _grains_kept(b, len(case.initial["radius"]), b.mass[0])
    assert not runs[BRACKET[0]]["spout"], runs[BRACKET[0]]["eps_jet"]
    assert runs[BRACKET[1]]["spout"], runs[BRACKET[1]]["eps_jet"]
