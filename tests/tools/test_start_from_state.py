"""Start a case from another's state (issue 20 item 6): ``fvdem new NAME --from CASE --at
TIME`` (src/fvdem/io/state.py), and grains resting on a spring wall accepted at start.

The new case's grains are the source's output at that time, bit for bit (the VTK pieces
hold float64, the CSV exact ``repr`` floats); its gas, when the model and mesh match, is
the source's pressure (Darcy: exactly its state) and velocity (SIMPLE: interpolated to
the faces).
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import fvdem
from fvdem.tools.cli import main
from fvdem.tools.state import new_from_state


@pytest.fixture
def settled(case_dir):
    """The box of 60 grains run to 0.05 s (outputs every 0.005 s), no gas."""
    d = case_dir("box", {"time.end": 0.05})
    fvdem.Simulation(fvdem.load_case(d)).run()
    return d


def test_new_case_starts_from_the_grains_at_that_time(settled, tmp_path, capsys):
    dst = tmp_path / "blow"
    assert main(["new", str(dst), "--from", str(settled), "--at", "0.03"]) == 0
    assert "60 grains in state/particles.csv" in capsys.readouterr().out
    r = fvdem.read(settled)
    k = r.index(0.03)
    g = r.particles(k)
    # physics may change: another restitution, and the source's fills are not used
    case = fvdem.load_case(dst, {"contact.restitution": 0.3})
    order = np.lexsort(g["position"].T)
    mine = np.lexsort(case.initial["position"].T)
    for name in ("position", "velocity"):
        assert np.array_equal(case.initial[name][mine], g[name][order])
    assert np.array_equal(case.initial["radius"][mine], g["radius"][order])
    sim = fvdem.Simulation(case)
    sim.run()
    resolved = tomllib.loads((dst / "case.resolved.toml").read_text())
    st = resolved["particles"]["state"]
    assert st["case"] == str(settled.resolve()) and st["time"] == 0.03
    assert st["model"] == "none" and "gas" not in st
    assert resolved["contact"]["restitution"] == 0.3
    log = (dst / "log.fvdem").read_text()
    assert "particles.state: 60 grains of" in log


def test_case_toml_keeps_its_text_and_gets_one_line(settled, tmp_path):
    dst = tmp_path / "again"
    new_from_state(settled, dst, 0.05)
    before = (settled / "case.toml").read_text().splitlines()
    after = (dst / "case.toml").read_text().splitlines()
    added = [s for s in after if s not in before]
    assert len(added) == 1 and added[0].startswith("state = { file = \"state/particles.csv\"")
    assert not (dst / "VTK").exists()


@pytest.mark.parametrize("at, why", [(0.2, "outside its outputs (t = 0 to 0.05 s"),
                                     (float("nan"), "must be an output time")])
def test_time_outside_the_outputs_is_one_line(settled, tmp_path, capsys, at, why):
    assert main(["new", str(tmp_path / "x"), "--from", str(settled), "--at", str(at)]) == 2
    err = capsys.readouterr().err
    assert why in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists()


def test_source_without_outputs(case_dir, tmp_path, capsys):
    src = case_dir("box")
    assert main(["new", str(tmp_path / "x"), "--from", str(src), "--at", "0"]) == 2
    assert "no VTK output to start from" in capsys.readouterr().err


@pytest.mark.parametrize("model", ["simple", "darcy"])
def test_gas_state_when_the_models_match(case_dir, tmp_path, model):
    src = case_dir("twogas", {"fluid.model": model}, name=f"src-{model}")
    fvdem.Simulation(fvdem.load_case(src)).run()
    dst = tmp_path / f"dst-{model}"
    new_from_state(src, dst, 0.02)
    r = fvdem.read(src)
    f = r.fluid(r.index(0.02))
    sim = fvdem.Simulation(fvdem.load_case(dst), write=False)
    assert any("particles.state: gas pressure" in m for _, m in sim.notes)
    # the state (with the gas file and the mesh) is one line of case.toml, as documented
    line = [s for s in (dst / "case.toml").read_text().splitlines() if s.startswith("state =")]
    assert len(line) == 1 and line[0].endswith(
        '"state/fluid.npz", cells = [4, 8] }  # written by fvdem new --from --at: the state '
        'to start from'), line
    if model == "darcy":
        assert np.array_equal(sim.fluid.pressure, f["pressure"])
    else:
        assert np.array_equal(sim.fluid.gas.P, f["pressure"])
        u, v = sim.fluid.velocity  # the cell means of the interpolated faces
        ux = f["gas_velocity"][..., 0]
        # interior cells: (u_{i-1} + 2 u_i + u_{i+1}) / 4 of the source's cell values
        assert np.allclose(u[1:-1], 0.25 * (ux[:-2] + 2 * ux[1:-1] + ux[2:]), rtol=0,
                           atol=1e-12 * max(1.0, np.abs(ux).max()))
    # another model: the grains come, the gas does not
    other = "darcy" if model == "simple" else "simple"
    sim = fvdem.Simulation(fvdem.load_case(dst, {"fluid.model": other}), write=False)
    assert any("does not match" in m for _, m in sim.notes)


CSV = "x, y, radius\n0.025, {y!r}, 0.002\n"


@pytest.mark.parametrize("overlap, ok", [(0.04, True), (0.06, False)])
def test_grain_on_a_spring_wall_within_max_initial_overlap(case_dir, overlap, ok):
    y = 0.002 * (1.0 - overlap)  # resting on the floor, pressed in by `overlap` of r
    d = case_dir("box", {"particles.region": [], "particles.file": "particles.csv"},
                 files={"particles.csv": CSV.format(y=y)})
    if ok:
        case = fvdem.load_case(d)
        assert case.initial["position"][0, 1] == y
        return
    with pytest.raises(fvdem.CaseError) as ei:
        fvdem.load_case(d)
    (line,) = ei.value.problems
    assert "lies outside the domain" in line and "'particles.max_initial_overlap' = 0.05" in line


def test_reflecting_side_gives_no_room(case_dir):
    d = case_dir("box", {"particles.region": [], "particles.file": "particles.csv",
                         "domain.boundaries": {"bottom": "reflect"}},
                 files={"particles.csv": CSV.format(y=0.002 * 0.99)})
    with pytest.raises(fvdem.CaseError, match="lies outside the domain"):
        fvdem.load_case(d)


def test_darcy_units_source_writes_the_csv_in_its_units(case_dir, tmp_path):
    src = case_dir("darcy-layer", {"time.end": 0.5})
    fvdem.Simulation(fvdem.load_case(src)).run()
    dst = tmp_path / "dl"
    r = fvdem.read(src)
    new_from_state(src, dst, float(r.times[-1]))  # output times are in s, as fvdem.read's
    g = r.particles(-1)
    case = fvdem.load_case(dst)
    a, b = np.lexsort(g["position"].T), np.lexsort(case.initial["position"].T)
    l0 = case.scales["l0"]
    assert np.allclose(case.initial["position"][b], g["position"][a], rtol=1e-13, atol=0)
    # the CSV holds l0: a radius of about 1
    text = (dst / "state" / "particles.csv").read_text().splitlines()
    assert abs(float(text[1].split(",")[4]) - g["radius"][0] / l0) < 1e-12
    assert 0.85 < float(text[1].split(",")[4]) < 1.15


def test_missing_state_file_names_the_key(case_dir):
    d = case_dir("box", {"particles.state": {"file": "state/particles.csv", "time": 0.1}})
    with pytest.raises(fvdem.CaseError) as ei:
        fvdem.load_case(d)
    (line,) = ei.value.problems
    assert "'particles.state.file' = " in line and "cannot be read" in line
