"""The regime map (fvdem_studies.regimes; docs/studies/regimes.md, issue 18.8).

* The Darcy lone grain's closed form (the force in gas at the cut-off) equals a Darcy
  run of one fixed grain (benchmarks/darcy_dilute.py's measure: 2.880 of Stokes at
  rho_min = 0.25), and does not depend on the grain size.
* The grain-size axis: the terminal Reynolds number of a sphere in air is Stokes' in
  the Stokes limit and Schiller-Naumann's root above it.
* The map's criteria: a coupling whose results file is absent is "pending" (the viscous
  gas's until benchmarks/coupling_mesh.py writes them), and appears once its file does;
  the committed lone-grain results put the boundaries the page states.
"""

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from fvdem_studies.regimes import classify, data
from fvdem_studies.regimes.__main__ import main

MU, RHO = 1.8e-5, 1.205


def test_darcy_lone_grain_closed_form_equals_a_darcy_run():
    from fvdem.coupling import drag
    before = dict(drag.CLOSURES)
    f, _, n = data.darcy_benchmark().measure(0.25)
    assert drag.CLOSURES == before          # the benchmark's own closure is not left behind
    assert n == 1
    assert f == pytest.approx(data.darcy_lone_grain(0.25), rel=2e-3)
    assert data.darcy_lone_grain(0.25) == pytest.approx(2.880, abs=5e-4)


@pytest.mark.parametrize("d", [1e-6, 42e-6, 1e-3])
def test_terminal_reynolds_balances_weight_and_drag(d):
    re = data.terminal_reynolds(d)
    U = re * MU / (RHO * d)
    drag = 3 * math.pi * MU * d * U * (1 + 0.15 * re**0.687)
    assert drag == pytest.approx((2700 - RHO) * 9.81 * math.pi * d**3 / 6, rel=1e-9)
    if d < 2e-6:          # Stokes: U = (rho_p - rho) g d^2 / 18 mu (0.15 Re^0.687 = 3e-5)
        stokes = (2700 - RHO) * 9.81 * d**2 / (18 * MU) * RHO * d / MU
        assert re == pytest.approx(stokes, rel=1e-4)


def test_viscous_rows_are_pending_until_their_file_exists(tmp_path):
    for name in ("cell", "smoothed"):
        shutil.copy(data.RESULTS / f"coupling_mesh_{name}.csv", tmp_path)
    assert data.lone_grain("viscous-smoothed", tmp_path) is None
    lone = {n: data.lone_grain(n, tmp_path) for _, n, _ in classify.ROWS}
    table = classify.table(lone, [], [])
    viscous = [line for line in table.splitlines() if "SIMPLE, viscous" in line]
    assert len(viscous) == 3 and all("pending" in line for line in viscous)
    # a viscous file in the benchmark's format: read, judged, no longer pending
    shutil.copy(data.RESULTS / "coupling_mesh_smoothed.csv",
                tmp_path / "coupling_mesh_viscous-smoothed.csv")
    lone["viscous-smoothed"] = data.lone_grain("viscous-smoothed", tmp_path)
    line = next(x for x in classify.table(lone, [], []).splitlines()
                if "`viscous-smoothed`" in x)
    assert "pending" not in line.split("|")[3] and "Re 1, 10" in line


def test_committed_lone_grain_results_give_the_stated_boundaries():
    """docs/studies/regimes.md: the kernel with the undisturbed slip within 5 % at
    Re 1-500 on every cell of 1-4 d and not at Re 0.1; the seed coupling on no cell at
    Re <= 10; the criterion is two-sided."""
    sm = data.lone_grain("smoothed")
    ok = classify.passes(sm["ratio"])
    assert ok[sm["Re"] >= 1].all() and not ok[sm["Re"] == 0.1].any()
    cell = data.lone_grain("cell")
    assert not classify.passes(cell["ratio"])[cell["Re"] <= 10].any()
    assert list(classify.passes([0.951, 1.049, 0.949, 1.051, np.nan])) == [True, True, False,
                                                                         False, False]


def test_table_renders_from_the_committed_files(capsys):
    main(["--table"])
    out = capsys.readouterr().out
    assert out.count("\n") == len(classify.ROWS) + 3          # header, rule, rows, Darcy
    main(["--suite"])
    suite = capsys.readouterr().out
    for _, test, _ in classify.SUITE:
        path, name = test.split("::")
        assert f"def {name}(" in (Path(__file__).resolve().parents[2] / path).read_text()
    assert suite.count("\n") == len(classify.SUITE) + 2
