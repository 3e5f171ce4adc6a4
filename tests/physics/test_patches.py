"""Boundary patches and time-varying inflow (fvdem.case.boundaries, fvdem.case.schedule; issue 20).

Every malformed side is one line naming the file, the key, the patch index, the allowed
values and units, and `fvdem check` exits 2; faces are given to the patches by their
centres; a side of one patch is the old whole-side value, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

import fvdem
from fvdem.tools.cli import main
from fvdem.grid.operators.faces import face_patches, gas_side_faces
from fvdem.case.schedule import Schedule

# a 0.088 m wide bed of 10 x 20 cells: faces 8.8 mm wide along the bottom
JET = [{"span": [0.0, 0.0352], "kind": "closed"},
       {"span": [0.0352, 0.044], "velocity": [0.0, 0.05]},   # the fifth face
       {"span": [0.044, 0.088], "kind": "closed"}]


def _cli(capsys, args):
    capsys.readouterr()
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


BAD = {
    "gap": ([{"span": [0.0, 0.04], "kind": "closed"}, {"span": [0.05, 0.088], "kind": "closed"}],
            ["bottom[1].span", "gap", "m"]),
    "overlap": ([{"span": [0.0, 0.05], "kind": "closed"},
                 {"span": [0.04, 0.088], "kind": "closed"}], ["bottom[1].span", "overlaps"]),
    "short": ([{"span": [0.0, 0.05], "kind": "closed"}], ["bottom[0].span", "end", "0.088"]),
    "late-start": ([{"span": [0.01, 0.088], "kind": "closed"}], ["bottom[0].span", "start"]),
    "reversed": ([{"span": [0.05, 0.0], "kind": "closed"}], ["bottom[0].span", "s0 < s1"]),
    "no-span": ([{"kind": "closed"}], ["bottom[0]", "span = [s0, s1]"]),
    "no-face": ([{"span": [0.0, 0.04], "kind": "closed"},
                 {"span": [0.04, 0.042], "velocity": [0.0, 1.0]},
                 {"span": [0.042, 0.088], "kind": "closed"}], ["bottom[1].span", "no face"]),
    "bad-word": ([{"span": [0.0, 0.088], "kind": "closd"}], ["bottom[0].kind", "closed",
                                                             "did you mean"]),
    "bad-value": ([{"span": [0.0, 0.088], "velocity": 3.0}], ["bottom[0]'", "velocity takes",
                                                              "[u, v] m/s"]),
    "two-values": ([{"span": [0.0, 0.088], "kind": "closed", "pressure": 0.0}],
                   ["bottom[0]", "one value"]),
    "periodic-patch": ([{"span": [0.0, 0.088], "kind": "periodic"}],
                       ["bottom[0]", "whole side"]),
    "moving-normal": ({"wall_velocity": [0.0, 1.0]}, ["bottom.wall_velocity", "normal"]),
    "empty": ([], ["bottom", "no patch"]),
    "bad-table": ({"velocity": {"table": "missing.csv"}}, ["bottom.velocity.table",
                                                           "missing.csv"]),
    "bad-sine": ({"flux": {"mean": 1.0, "amplitude": 0.1, "frequency": -2.0}},
                 ["bottom.flux.frequency", "Hz"]),
    "bad-schedule": ({"velocity": {"mean": [0.0, 1.0]}}, ["bottom.velocity", "table"]),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_gas_side_is_one_line_and_exit_2(case_dir, capsys, name):
    value, words = BAD[name]
    d = case_dir("bed", {"fluid.boundaries.bottom": value})
    rc, out, err = _cli(capsys, ["check", str(d)])
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "case.toml" in lines[0] and "fluid.boundaries." in lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in err


@pytest.mark.parametrize("value,words", [
    ([{"span": [0.0, 0.05], "kind": "wall"}, {"span": [0.05, 0.06], "kind": "outlt"}],
     ["domain.boundaries.bottom[1].kind", "did you mean 'outlet'"]),
    ([{"span": [0.0, 0.088], "kind": "reinsert"}], ["bottom[0]", "whole side"]),
    ({"pressure": 1.0}, ["domain.boundaries.bottom", "wall"]),
])
def test_bad_grain_side_is_one_line_and_exit_2(case_dir, capsys, value, words):
    d = case_dir("bed", {"domain.boundaries.bottom": value})
    rc, out, err = _cli(capsys, ["check", str(d)])
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_outflow_is_refused_for_darcy_with_the_reason(case_dir, capsys):
    d = case_dir("bed", {"fluid.model": "darcy", "fluid.boundaries.top": "outflow"})
    rc, out, err = _cli(capsys, ["check", str(d)])
    assert rc == 2
    assert "'fluid.boundaries.top'" in err and "pressure = 0.0" in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1


def test_faces_belong_to_the_patch_holding_their_centre():
    # 10 faces of 1 m from 0: centres 0.5 .. 9.5
    owner = face_patches([2.5, 3.0, 7.2], 0.0, 1.0, 10)
    # face 2 (centre 2.5) is on a boundary: the later patch; patch 1 ([2.5, 3)) gets it
    assert owner.tolist() == [0, 0, 1, 2, 2, 2, 2, 3, 3, 3]
    # the same to round-off: 0.0396 = (4 + 1/2) 8.8 mm is not exact in binary
    assert face_patches([0.0396, 0.0484], 0.0, 0.0088, 10).tolist() == [0] * 4 + [1] + [2] * 5


def test_flux_patch_spreads_its_flow_over_its_faces(make_case):
    patches = [{"span": [0.0, 0.03], "kind": "closed"},
               {"span": [0.03, 0.06], "flux": 2e-4},
               {"span": [0.06, 0.088], "kind": "no-slip"}]
    case = make_case("bed", {"fluid.boundaries.bottom": patches, "fluid.simple.viscous": True})
    sim = fvdem.Simulation(case, write=False)
    f = gas_side_faces(case.fluid.boundaries["bottom"], sim.fluid.grid)
    h = sim.fluid.grid.dx
    # centres at 4.4, 13.2, 22, 30.8 ... mm: faces 3..6 hold the flux patch
    assert (f["owner"] == 1).sum() == 4
    assert f["inflow"].sum() * h == pytest.approx(2e-4, rel=1e-14)
    assert f["noslip"].tolist() == [False] * 7 + [True] * 3


def test_whole_side_values_resolve_as_given(make_case):
    case = make_case("bed", {"fluid.boundaries.bottom": JET})
    out = case.resolved()["fluid"]["boundaries"]
    assert out["bottom"] == JET
    assert out["top"] == {"pressure": 0.0}
    assert out["left"] == "closed"


def test_sinusoid_and_table_are_interpolated_as_given(case_dir):
    table = "t,u,v\n0.0,0.0,1.0\n0.1,0.0,3.0\n0.3,1.0,-1.0\n"
    d = case_dir("bed", {"fluid.boundaries.bottom": {"velocity": {"table": "inflow.csv"}},
                         "fluid.boundaries.left": {"flux": {"mean": 1e-4, "amplitude": 5e-5,
                                                             "frequency": 2.5}}},
                 files={"inflow.csv": table})
    case = fvdem.load_case(d)
    sch = case.fluid.boundaries["bottom"].value
    assert isinstance(sch, Schedule)
    assert sch(0.05) == pytest.approx((0.0, 2.0), abs=1e-15)
    assert sch(0.2) == pytest.approx((0.5, 1.0), abs=1e-15)
    assert sch(-1.0) == (0.0, 1.0) and sch(9.0) == (1.0, -1.0)  # held outside the table
    sine = case.fluid.boundaries["left"].value
    for t in (0.0, 0.1, 0.37):
        assert sine(t) == pytest.approx(1e-4 + 5e-5 * np.sin(2 * np.pi * 2.5 * t), rel=1e-14)
    assert case.resolved()["fluid"]["boundaries"]["bottom"] == {"velocity":
                                                                {"table": "inflow.csv"}}


@pytest.mark.parametrize("text, row", [("0 0 1\n0.1 0 3\n", "0.1 0 3"),  # spaces (row 1: header)
                                       ("t,u,v\n0,0,1\n0.1,0,3 m/s\n", "0.1,0,3 m/s")])
def test_a_table_that_is_not_comma_separated_numbers_names_the_row(case_dir, text, row):
    """An OpenFOAM or LAMMPS user writes the table with spaces: the one line says the
    columns are comma-separated and shows the row it could not read."""
    d = case_dir("bed", {"fluid.boundaries.bottom": {"velocity": {"table": "inflow.csv"}}},
                 files={"inflow.csv": text})
    with pytest.raises(fvdem.CaseError) as ei:
        fvdem.load_case(d)
    (line,) = ei.value.problems
    assert f"in the row {row!r}: comma-separated columns t, u, v in s, m/s" in line, line


def test_check_shows_patches_and_schedules(case_dir, capsys):
    d = case_dir("bed", {"fluid.boundaries.bottom": JET,
                         "fluid.boundaries.left": {"flux": {"mean": 0.0, "amplitude": 1e-5,
                                                             "frequency": 2.0}}})
    rc, out, err = _cli(capsys, ["check", str(d)])
    assert rc == 0, err
    assert "bottom" in out and "[0.0352, 0.044] m velocity [0, 0.05] m/s" in out
    assert "sin(2 pi 2 Hz t)" in out


# -- a jet: a velocity patch in the middle of a closed bottom -------------------------
def _boundary_inflow(sim):
    """Gas volume flow into the domain through each side, m^3/s (SIMPLE face fluxes)."""
    g, depth = sim.fluid.grid, sim.fluid.depth
    fx, fy = sim.fluid.face_flux()
    return {"left": fx[0].sum() * g.dy * depth, "right": -fx[-1].sum() * g.dy * depth,
            "bottom": fy[:, 0].sum() * g.dx * depth, "top": -fy[:, -1].sum() * g.dx * depth}


@pytest.mark.parametrize("top", [{"pressure": 0.0}, "outflow"])
def test_simple_jet_conserves_gas_mass(make_case, top):
    """Fixed grains (eps = eps0): what enters through the jet patch leaves through the
    top. With an outflow top (no pressure anywhere) the outflow is scaled to the inflow,
    so the balance holds to round-off; with a pressure top to the pressure solve's
    tolerance (fluid.simple.tolerance 1e-6 of the largest face flux per cell)."""
    case = make_case("bed", {"fluid.boundaries.bottom": JET, "fluid.boundaries.top": top,
                             "time.end": 0.01})
    sim = fvdem.Simulation(case, write=False)
    sim.run()
    g = sim.fluid.grid
    q_jet = 0.05 * 0.0088 * sim.fluid.depth  # m^3/s: v x one face x depth
    flows = _boundary_inflow(sim)
    assert flows["bottom"] == pytest.approx(q_jet, rel=1e-13)
    fy = sim.fluid.face_flux()[1][:, 0]
    assert np.count_nonzero(fy) == 1 and fy[4] == pytest.approx(0.05, rel=1e-13)
    net = sum(flows.values())
    tol = 1e-13 if top == "outflow" else g.ncells * 1e-6
    assert abs(net) <= tol * q_jet, (net / q_jet, flows)
    # the jet spreads: the top carries the flow over more than the jet's face
    out = sim.fluid.face_flux()[1][:, -1]
    assert (out > 0.05 * out.max()).sum() > 1


def test_darcy_jet_mass_balance(make_case):
    """Darcy with the grains frozen: the steady pressure's boundary fluxes balance to
    round-off (sum of A P + b over the cells), and the jet's inflow leaves by the top."""
    case = make_case("bed", {"fluid.model": "darcy", "fluid.boundaries.bottom": JET,
                             "time.end": 0.001})
    sim = fvdem.Simulation(case, write=False)
    m = sim.fluid
    m.solve_steady(sim.particles)
    gx, gy = m.face_gradients()
    g = m.grid
    cx, cy = m.fields.cx.reshape(g.xface_shape), m.fields.cy.reshape(g.yface_shape)
    # inflow = c dP/dn_out per unit area (operators: flux faces carry q_in = c dP/dn_out)
    inflow = {"left": -(cx[0] * gx[0]).sum() * g.dy, "right": (cx[-1] * gx[-1]).sum() * g.dy,
              "bottom": -(cy[:, 0] * gy[:, 0]).sum() * g.dx,
              "top": (cy[:, -1] * gy[:, -1]).sum() * g.dx}
    q_jet = m.P0 * 0.05 * g.dx
    assert inflow["bottom"] == pytest.approx(q_jet, rel=1e-13)
    assert inflow["left"] == inflow["right"] == 0.0
    assert abs(sum(inflow.values())) <= 1e-10 * q_jet, inflow
    # the pressure is highest above the jet
    assert np.argmax(m.pressure[:, 0]) == 4


@pytest.mark.parametrize("model", ["simple", "darcy"])
def test_sinusoidal_jet_is_applied_at_the_end_of_each_gas_step(make_case, model):
    """The jet's velocity at the end of every gas step is the sinusoid at that time."""
    sine = {"mean": [0.0, 0.05], "amplitude": [0.0, 0.02], "frequency": 50.0}
    jet = [dict(p) for p in JET]
    jet[1] = {"span": [0.0352, 0.044], "velocity": sine}
    case = make_case("bed", {"fluid.model": model, "fluid.boundaries.bottom": jet,
                             "time.end": 0.001})
    sim = fvdem.Simulation(case, write=False)
    g = sim.fluid.grid
    for _ in range(4):
        sim.step(sim.fluid_every)
        v = 0.05 + 0.02 * np.sin(2 * np.pi * 50.0 * sim.time)
        if model == "simple":
            got = sim.fluid.face_flux()[1][4, 0]
        else:  # the flux face's gradient is q_in / c: c dP/dn_out = P0 v
            m = sim.fluid
            gy = m.face_gradients()[1]
            got = -(m.fields.cy.reshape(g.yface_shape) * gy)[4, 0] / m.P0
        assert got == pytest.approx(v, rel=1e-12)


@pytest.mark.parametrize("model", ["darcy", "simple"])
def test_resume_with_a_pulsed_jet_is_bit_identical(case_dir, model):
    """A free bed lifted by a sinusoidal jet patch: a run stopped at a checkpoint and
    resumed ends on the bits of the run never stopped (the inflow's time is restored)."""
    sine = {"mean": [0.0, 0.4], "amplitude": [0.0, 0.2], "frequency": 300.0}
    jet = [dict(p) for p in JET]
    jet[1] = {"span": [0.0352, 0.044], "velocity": sine}
    over = {"particles.region": [{"fill": "square", "box": [0.0, 0.044, 0.088, 0.132],
                                  "pitch": 0.0044}], "time.dt": "auto",
            "fluid.boundaries.bottom": jet, "fluid.model": model, "time.end": 0.004,
            "output.interval": 0.0005, "output.checkpoint_interval": 0.001,
            "output.vtk": False}
    full = fvdem.Simulation(fvdem.load_case(case_dir("bed", over, name="a"))).run()
    part = case_dir("bed", over, name="b")
    fvdem.Simulation(fvdem.load_case(part, {"time.end": 0.0025})).run()
    resumed = fvdem.Simulation(fvdem.load_case(part), resume=True)
    resumed.run()
    assert np.array_equal(full.particles.position, resumed.particles.position)
    assert np.array_equal(full.fluid.pressure, resumed.fluid.pressure)
    assert (full.case.path / "postProcessing" / "fluid.csv").read_text() == \
        (part / "postProcessing" / "fluid.csv").read_text()


def test_outflow_with_moving_grains_conserves_gas_mass(make_case):
    """Grains lifted through an outflow top (no pressure anywhere): what enters equals
    what leaves plus the gain of gas volume in the cells, to round-off, every gas step."""
    case = make_case("bed", {"particles.region": [{"fill": "square",
                                                    "box": [0.0, 0.044, 0.088, 0.132],
                                                    "pitch": 0.0044}], "time.dt": "auto",
                             "fluid.boundaries.bottom": {"velocity": [0.0, 0.5]},
                             "fluid.boundaries.top": "outflow"})
    sim = fvdem.Simulation(case, write=False)
    m, g = sim.fluid, sim.fluid.grid
    vol = g.dx * g.dy * m.depth
    for _ in range(5):
        sim.step(sim.fluid_every)
        gain = ((m.void_fraction - m.eps0) * vol).sum() / (sim.dt * sim.fluid_every)
        flows = _boundary_inflow(sim)
        q_in = flows["bottom"]
        assert q_in == pytest.approx(0.5 * 0.088 * m.depth, rel=1e-13)
        assert abs(sum(flows.values()) - gain) <= 1e-12 * q_in, (sum(flows.values()), gain)
    assert np.abs(m.void_fraction - m.eps0).max() > 0  # the grains did move the gas


def test_wall_arrays_for_the_viscous_gas(make_case):
    """Per face: no-slip and moving walls are closed to the normal flow, flag no-slip and
    carry their tangential velocity; Darcy treats them as closed (the same bits)."""
    top = [{"span": [0.0, 0.0264], "kind": "closed"},
           {"span": [0.0264, 0.0616], "wall_velocity": [0.3, 0.0]},
           {"span": [0.0616, 0.088], "kind": "no-slip"}]
    case = make_case("bed", {"fluid.boundaries.top": top, "fluid.boundaries.bottom":
                             {"velocity": [0.0, 0.01]}, "fluid.boundaries.right":
                             {"pressure": 0.0}, "fluid.simple.viscous": True})
    sim = fvdem.Simulation(case, write=False)
    f = gas_side_faces(case.fluid.boundaries["top"], sim.fluid.grid)
    assert (f["normal"] == 0).all()
    assert f["noslip"].tolist() == [False] * 3 + [True] * 7
    assert f["wall_tangential"].tolist() == [0.0] * 3 + [0.3] * 4 + [0.0] * 3
    runs = {}
    for name, t in (("walls", top), ("closed", "closed")):
        c = make_case("bed", {"fluid.model": "darcy", "fluid.boundaries.top": t,
                              "fluid.boundaries.right": {"pressure": 0.0}}, name=name)
        s = fvdem.Simulation(c, write=False)
        s.step(20)
        runs[name] = s.fluid.pressure.copy()
    assert np.array_equal(runs["walls"], runs["closed"])


def test_patches_of_a_darcy_units_case_are_converted(make_case):
    """Spans are lengths (l0) and patch velocities velocities (U0), as whole-side values."""
    patches = [{"span": [0.0, 16.0], "kind": "closed"},
               {"span": [16.0, 24.0], "velocity": [0.0, 2.0]},
               {"span": [24.0, 40.0], "kind": "closed"}]
    case = make_case("darcy-layer", {"fluid.boundaries.bottom": patches,
                                     "fluid.boundaries.top": {"pressure": 0.0}})
    sc = case.scales
    p = case.fluid.boundaries["bottom"].patches
    assert p[1].span == pytest.approx((16.0 * sc["l0"], 24.0 * sc["l0"]), rel=1e-14)
    assert p[1].value == pytest.approx((0.0, 2.0 * sc["U0"]), rel=1e-14)
    assert p[2].span[1] == pytest.approx(case.domain.size[0], rel=1e-14)


# -- grains: an outlet patch in a wall ---------------------------------------------------
HOLE = {"domain.boundaries.bottom": [{"span": [0.0, 0.015], "kind": "wall"},
                                     {"span": [0.015, 0.035], "kind": "outlet"},
                                     {"span": [0.035, 0.05], "kind": "wall"}],
        "time.end": 0.12, "output.checkpoint_interval": 0.04, "output.vtk": False}


def _outlet_rows(case_path):
    lines = (case_path / "postProcessing" / "outlet.csv").read_text().splitlines()
    return [ln.split(",") for ln in lines[1:]]


def test_grains_leaving_through_an_outlet_are_removed_and_counted(case_dir):
    d = case_dir("box", HOLE)
    sim = fvdem.Simulation(fvdem.load_case(d))
    n0 = sim.particles.n
    sim.run()
    rows = _outlet_rows(d)
    gone = sorted(int(r[1]) for r in rows)
    assert len(rows) == sim.outlet.total == n0 - sim.particles.n > 0
    # every grain is either still in the box or in outlet.csv, once
    assert sorted(gone + sim.particles.id.tolist()) == list(range(n0))
    # each left through the outlet patch, its centre just below the bottom
    for r in rows:
        x, y = float(r[2]), float(r[3])
        assert 0.015 <= x <= 0.035 and -0.004 < y < 0.0
    assert sim.summary()["outlets"] == len(rows)
    assert sorted(fvdem.read(d).series("outlet")["id"].astype(int).tolist()) == gone


def test_check_shows_grain_patches(case_dir, capsys):
    rc, out, err = _cli(capsys, ["check", str(case_dir("box", HOLE))])
    assert rc == 0, err
    assert "grains    bottom [0, 0.015] m wall; [0.015, 0.035] m outlet; " in out


def test_resume_after_grains_left_is_bit_identical(case_dir):
    full = fvdem.Simulation(fvdem.load_case(case_dir("box", HOLE, name="a")))
    full.run()
    part = case_dir("box", HOLE, name="b")
    first = fvdem.Simulation(fvdem.load_case(part, {"time.end": 0.08}))
    first.run()
    assert first.outlet.total > 0  # the checkpoint holds fewer grains than the case
    resumed = fvdem.Simulation(fvdem.load_case(part), resume=True)
    assert resumed.particles.n == first.particles.n
    resumed.run()
    assert np.array_equal(full.particles.id, resumed.particles.id)
    assert np.array_equal(full.particles.position, resumed.particles.position)
    assert _outlet_rows(full.case.path) == _outlet_rows(part)


def test_a_grain_beside_an_outlet_is_pushed_off_the_wall_edge(make_case):
    """A grain over the outlet, touching the wall patch's end, feels the corner: the
    force points from the corner (0.015, 0) to its centre."""
    case = make_case("box", {**HOLE, "particles.region": [], "particles.file": "one.csv"},
                     files={"one.csv": "x,y,vx,vy,radius,fixed\n0.016,0.003,0,0,0.002,0\n"})
    sim = fvdem.Simulation(case, write=False)
    sim.particles.position[0] = (0.016, 0.001)
    sim.engine.invalidate()
    sim.engine.compute_forces()
    f = sim.particles.force[0]
    d = np.array([0.016 - 0.015, 0.001])
    assert np.linalg.norm(d) < 0.002
    cos = f @ d / (np.linalg.norm(f) * np.linalg.norm(d))
    assert cos == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("model", ["simple", "darcy"])
def test_an_outlet_under_a_gas_resumes_exactly(case_dir, model):
    """Grains leaving through an outlet while a gas model runs: the model's per-grain
    state shrinks with them, and a resume after removals gives the same bits."""
    gas = {"fluid.model": model, "fluid.cells": [5, 5], "domain.depth": 0.004,
           "fluid.simple": {"density": 1.205, "viscosity": 1.8e-5},
           "fluid.boundaries": {"top": {"pressure": 0.0}}}
    over = {**HOLE, **gas}
    full = fvdem.Simulation(fvdem.load_case(case_dir("box", over, name="a")))
    full.run()
    assert full.outlet.total > 0 and np.all(np.isfinite(full.fluid.pressure))
    part = case_dir("box", over, name="b")
    first = fvdem.Simulation(fvdem.load_case(part, {"time.end": 0.08}))
    first.run()
    assert 0 < first.outlet.total < full.outlet.total  # removals before and after
    resumed = fvdem.Simulation(fvdem.load_case(part), resume=True)
    resumed.run()
    assert np.array_equal(full.particles.position, resumed.particles.position)
    assert np.array_equal(full.fluid.pressure, resumed.fluid.pressure)
    assert _outlet_rows(full.case.path) == _outlet_rows(part)
