"""The SIMPLE permeability against the cell size (fvdem_studies.permeability.mesh; issue 18.7).

* The seed's measure (its particles feel the drag only, seed 2.2.2): in a uniform array
  filling the mesh the gas carries the fraction eps of the pressure gradient and the
  grains' drag is eps of their total force (model A: the gas gets -eps grad P, the grain
  -V_p grad P plus the drag), so the drag-only kappa is kappa / eps, to the solver's
  tolerance.
* The smoothed coupling's kappa does not depend on the cells (the brief: within 5 %;
  measured 0.1 %) at the seed's porosities; the seed's coupling's does, and grows as the
  cells shrink at porosity 0.86 (channelling: docs/studies/permeability.md).
* The committed table (docs/studies/figures/permeability_mesh.csv) says what the page
  says, and ``--table`` renders it.
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from fvdem.analysis import cylinders, permeability_simple
from fvdem_studies.permeability import mesh
from fvdem_studies.runs import read_table, run_case

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "docs" / "studies" / "figures" / "permeability_mesh.csv"
D, Q = 0.004, 1e-5


def test_drag_only_force_is_eps_of_the_total_in_a_uniform_array(case_dir):
    lay = cylinders.array_layout("square", 0.3, D / 2, columns=8, rows=10, buffer=0)
    flux = Q * lay["size"][0]
    ov = {"domain.size": lay["size"], "fluid.cells": lay["cells"], "particles.region": [],
          "particles.file": "particles.csv", "fluid.boundaries.bottom": {"flux": flux},
          "fluid.boundaries.top": {"flux": -flux}}
    d = case_dir(tomllib.loads((mesh.CASE / "case.toml").read_text()), ov, name="array",
                 files={"particles.csv": cylinders.layout_csv(lay, D / 2)})
    sim = run_case(d, write=False)
    eps = float(sim.fluid.void_fraction.mean())
    assert np.ptp(sim.fluid.void_fraction) < 1e-12
    drag = mesh.drag_force(sim)
    total = sim.particles.fluid_force
    assert drag[:, 1].sum() / total[:, 1].sum() == pytest.approx(eps, rel=1e-6)
    assert np.allclose(drag[:, 1] / total[:, 1], eps, rtol=1e-6)
    assert permeability_simple(sim) > 0


@pytest.mark.parametrize("variant", ["smoothed", "viscous-smoothed"])
@pytest.mark.parametrize("fraction", [0.27, 0.14], ids=["porosity-0.73", "porosity-0.86"])
def test_smoothed_kappa_does_not_depend_on_the_cells(fraction, variant):
    """Cells of 2.5 d and 1.25 d, one sample, inviscid and viscous gas: kappa within 5 %
    (measured 0.3 % and less); the seed's coupling at porosity 0.86 on the same sample
    differs by a factor 2.5 (measured)."""
    rows = [mesh.run_one(c, fraction, 1, variant, steps=20) for c in (2.5, 1.25)]
    k = [r["kappa"] for r in rows]
    assert max(k) / min(k) - 1 < 0.05
    for r in rows:
        assert r["steadiness"] < 1e-5


def test_seed_coupling_kappa_grows_as_the_cells_shrink_at_porosity_0_86():
    """The seed's coupling, one sample at porosity 0.86: kappa on 1.25 d cells over kappa
    on 2.5 d cells > 1.5 (measured 2.47; the smoothed coupling: 1.00)."""
    k = [mesh.run_one(c, 0.14, 1, "cell")["kappa"] for c in (2.5, 1.25)]
    assert k[1] / k[0] > 1.5


def test_committed_table_says_what_the_page_says(capsys):
    """docs/studies/permeability.md: smoothed (inviscid and viscous gas) mesh-independent
    within 5 % on 2.5-0.625 d at both porosities; the seed's coupling not (a factor > 10
    at porosity 0.86 between 2.5 d and 0.625 d); the seed's measure on every mesh misses
    the seed's 1.25 at 0.73 by more than 40 %. ``--table`` renders the file."""
    rows = read_table(TABLE)
    for f in mesh.FRACTIONS:
        for v in ("smoothed", "viscous-smoothed"):
            sm = [r["kappa"] for r in rows if r["variant"] == v and r["fraction"] == f]
            assert len(sm) == len(mesh.CELLS) and max(sm) / min(sm) - 1 < 0.05
    cell = {r["cell_d"]: r["kappa"] for r in rows
            if r["variant"] == "cell" and r["fraction"] == 0.14}
    assert cell[0.625] / cell[2.5] > 10
    seed = [r["seed_ratio_ck_2d"] for r in rows if r["variant"] == "seed" and
            r["fraction"] == 0.27]
    assert min(seed) > 1.25 * 1.4
    mesh.main(["--table", "--out", str(TABLE.parent)])
    out = capsys.readouterr().out
    assert out.count("\n") == len(rows) + 2


@pytest.mark.slow
def test_quick_study_writes_its_table_and_figure(tmp_path):
    mesh.main(["--quick", "--out", str(tmp_path)])
    assert (tmp_path / "permeability_mesh.png").stat().st_size > 0
    rows = read_table(tmp_path / "permeability_mesh.csv")
    assert len(rows) == len(mesh.VARIANTS) * len(mesh.FRACTIONS) * 2
