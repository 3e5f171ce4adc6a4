"""``[[output.average]]`` (issue 20 item 7, src/fvdem/run/activities/averages.py): time averages of
gas fields and of grains binned on the gas mesh, written as VTK, read by fvdem.read,
exact across a restart.
"""

from __future__ import annotations

import numpy as np
import pytest

import fvdem
from fvdem.tools.cli import main

# four grains, no gravity, 1 cm cells: two in cell (1, 1) moving apart along x at +-u,
# one alone in cell (3, 3) at (u, 2u), one fixed in cell (0, 4); none meets another or
# leaves its cell during the 0.01 s window (they move 0.1 mm)
U = 0.01
CSV = ("x, y, vx, vy, radius, fixed\n"
       f"0.0125, 0.015, {-U!r}, 0.0, 0.002, 0\n"
       f"0.0175, 0.015, {U!r}, 0.0, 0.002, 0\n"
       f"0.035, 0.035, {U!r}, {2 * U!r}, 0.001, 0\n"
       "0.005, 0.045, 0.0, 0.0, 0.003, 1\n")
GRAINS = {"domain.gravity": [0.0, 0.0], "particles.region": [],
          "particles.file": "particles.csv", "time.end": 0.01,
          "output.average": [{"name": "all", "cells": [5, 5], "every": 0.001}]}


def test_binned_grain_fields_are_exact(case_dir):
    d = case_dir("box", GRAINS, files={"particles.csv": CSV})
    fvdem.Simulation(fvdem.load_case(d)).run()
    r = fvdem.read(d)
    assert list(r.average_times("all")) == [0.01]
    a = r.average("all")
    assert a["samples"][0, 0] == 11  # t = 0, 0.001, ..., 0.01
    area = np.zeros((5, 5))
    area[1, 1] = 2 * np.pi * 0.002**2
    area[3, 3] = np.pi * 0.001**2
    area[0, 4] = np.pi * 0.003**2  # fixed grains count in the solid fraction
    np.testing.assert_allclose(a["grains_solid_fraction"], area / 1e-4, rtol=1e-13, atol=0)
    v, T = a["grains_velocity"], a["granular_temperature"]
    # equal masses at -u and +u: mean 0, T = (<|v|^2> - 0) / 2 = u^2 / 2 (2-D, per dof)
    assert abs(v[1, 1, 0]) < 1e-17 and v[1, 1, 1] == 0.0
    assert T[1, 1] == pytest.approx(U * U / 2, rel=1e-12)
    # a lone grain: its own velocity, no temperature
    np.testing.assert_allclose(v[3, 3], [U, 2 * U], rtol=1e-12)
    assert abs(T[3, 3]) < 1e-15
    # no free grain ever: NaN (the fixed grain has no velocity to average)
    assert np.isnan(v[0, 4]).all() and np.isnan(T[0, 4]) and np.isnan(T[2, 2])
    assert r.average_grid("all").nx == 5


@pytest.fixture(scope="module")
def gas_run(tmp_path_factory):
    """twogas (SIMPLE, 30 grains falling in a closed box), averages over [0.005, 0.02] s
    sampled at every VTK output."""
    import tomli_w

    from conftest import BASES, _merge_dotted
    d = tmp_path_factory.mktemp("avg") / "gas"
    d.mkdir()
    over = {"output.interval": 0.0025, "output.average": [
        {"name": "bed", "start": 0.005, "every": 0.0025}]}
    (d / "case.toml").write_text(tomli_w.dumps(_merge_dotted(BASES["twogas"], over)))
    fvdem.Simulation(fvdem.load_case(d)).run()
    return d


def test_gas_averages_are_the_mean_of_the_outputs(gas_run):
    r = fvdem.read(gas_run)
    a = r.average("bed")
    ks = [k for k, t in enumerate(r.times) if t >= 0.005 - 1e-12]
    assert a["samples"][0, 0] == len(ks) == 7
    for name in ("pressure", "void_fraction", "gas_velocity"):
        want = sum(r.fluid(k)[name] for k in ks) / len(ks)
        np.testing.assert_allclose(a[name], want, rtol=1e-12,
                                   atol=1e-12 * np.abs(want).max())
    # the binned grains from the particle outputs at the same times
    g = r.grid
    mv, m = np.zeros((g.nx, g.ny, 2)), np.zeros((g.nx, g.ny))
    for k in ks:
        p = r.particles(k)
        i = np.clip(((p["position"][:, 0] - g.origin[0]) // g.dx).astype(int), 0, g.nx - 1)
        j = np.clip(((p["position"][:, 1] - g.origin[1]) // g.dy).astype(int), 0, g.ny - 1)
        mass = p["radius"] ** 3
        np.add.at(m, (i, j), mass)
        np.add.at(mv, (i, j), mass[:, None] * p["velocity"])
    seen = m > 0
    np.testing.assert_allclose(a["grains_velocity"][seen], mv[seen] / m[seen][:, None],
                               rtol=1e-10, atol=1e-14)
    assert np.isnan(a["grains_velocity"][~seen]).all()
    assert r.units("fluid")["pressure"] == "Pa"


def test_restart_gives_the_same_averages(gas_run, tmp_path):
    import shutil
    d = tmp_path / "part"
    shutil.copytree(gas_run, d, ignore=shutil.ignore_patterns("VTK", "postProcessing",
                                                              "checkpoints", "log.fvdem",
                                                              "case.resolved.toml"))
    assert main(["run", str(d), "--no-progress", "--set", "time.end=0.01"]) == 0
    # the run ended inside the window: the average so far is written at its end
    assert list(fvdem.read(d).average_times("bed")) == [0.01]
    assert main(["run", str(d), "--no-progress", "--resume", "--set", "time.end=0.02"]) == 0
    a, b = fvdem.read(gas_run).average("bed"), fvdem.read(d).average("bed")
    assert list(fvdem.read(d).average_times("bed")) == [0.01, 0.02]
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


@pytest.mark.parametrize("table, why", [
    ({"name": "a", "grains": ["speed"]}, "'speed' not allowed (allowed: solid_fraction"),
    ({"name": "a", "gas": ["permeability"]}, "not a cell field of model 'simple'"),
    ({"name": "a", "start": 0.5}, "is empty"),
    ({"name": "a", "cells": [3, 3]}, "differs from 'fluid.cells'"),
    ({"name": "a b"}, "must be a column name"),
])
def test_bad_average_tables_are_one_line(make_case, table, why):
    with pytest.raises(fvdem.CaseError) as ei:
        make_case("twogas", {"output.average": [table]})
    assert len(ei.value.problems) == 1 and why in ei.value.problems[0]


@pytest.mark.parametrize("window, first", [
    ({"start": 1.0, "end": 2.0}, "t = 1 s"),                       # after the run's end
    ({"start": 0.0021, "end": 0.0022, "every": 0.001}, "t = 0.003 s"),  # between samples
])
def test_a_window_without_a_sample_is_refused_at_load(case_dir, capsys, window, first):
    """The adversarial probe F7: such a window wrote an empty VTK/average_<name>.pvd and
    reading it back said the file was missing; now `fvdem check` refuses it (one line,
    exit 2), and a window with one sample (0.002 s) is accepted."""
    from fvdem.tools.cli import main
    over = {"time.end": 0.004, "output.interval": 0.001}
    d = case_dir("box", {**over, "output.average": [{"name": "w", "cells": [2, 2],
                                                     **window}]})
    assert main(["check", str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'output.average[0]' (w)" in err[0] and "gets no sample" in \
        err[0] and first in err[0], err
    ok = case_dir("box", {**over, "output.average": [{"name": "w", "cells": [2, 2],
                                                      "start": 0.0015, "end": 0.0025,
                                                      "every": 0.001}]}, name="ok")
    assert main(["check", str(ok)]) == 0


def test_an_empty_average_file_is_explained(case_dir):
    """A VTK/average_<name>.pvd without pieces (an older fvdem's, for a window with no
    sample) is named as such by fvdem.read, not reported missing."""
    d = case_dir("box", {"time.end": 0.004, "output.interval": 0.001})
    (d / "VTK").mkdir()
    (d / "VTK" / "average_late.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
        "<Collection>\n</Collection>\n</VTKFile>\n")
    with pytest.raises(fvdem.CaseError, match="holds no average: its \\[\\[output.average"):
        fvdem.read(d).average("late")


def test_an_empty_window_says_how_to_leave_the_averages_out(case_dir):
    """A short trial run (`--set time.end=...`, `fvdem compare --set`) of a case whose
    window starts later: the message gives the override that works."""
    d = case_dir("twogas", {"output.average": [{"name": "a", "start": 0.015}]})
    with pytest.raises(fvdem.CaseError) as ei:
        fvdem.load_case(d, {"time.end": 0.01})
    assert "--set 'output.average=[]'" in ei.value.problems[0]
    from fvdem.case.load import parse_override
    case = fvdem.load_case(d, dict([("time.end", 0.01), parse_override("output.average=[]")]))
    assert case.averages == []


def test_without_gas_the_mesh_is_needed(make_case):
    with pytest.raises(fvdem.CaseError, match="needs 'cells' = \\[nx, ny\\]"):
        make_case("box", {"output.average": [{"name": "a"}]})
    with pytest.raises(fvdem.CaseError, match="names must be unique"):
        make_case("box", {"output.average": [{"name": "a", "cells": [2, 2]},
                                             {"name": "a", "cells": [2, 2]}]}, name="two")


@pytest.mark.parametrize("model", ["simple", "darcy"])
def test_gas_field_names_are_the_models_cell_fields(make_case, model):
    from fvdem.case.sections import GAS_AVERAGES
    sim = fvdem.Simulation(make_case("twogas", {"fluid.model": model}), write=False)
    assert tuple(sim.fluid.cell_data()) == GAS_AVERAGES[model]
