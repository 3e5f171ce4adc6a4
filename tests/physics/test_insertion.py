"""``[[particles.insert]]``: grains inserted during the run at a stated rate (issue 20
item 5). What must hold: the count inserted by time t is rate (t - start) within one
grain; every grain is placed wholly inside its box overlapping no other grain; the
grains' mass is the sum of the inserted grains' masses to round-off (and with an outlet,
present + removed = inserted, by id); a run resumed from a checkpoint gives the same
bits as the uninterrupted run (frictionless and frictional contacts); the sizes follow
the stated distribution; bad values are refused in one line; both gas models take the
new grains (SIMPLE: the gas volume balance holds across an insertion; restarts exact).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import fvdem
from fvdem.particles import insert as ins
from fvdem.run.activities import IterationInterval

BOX = [0.0, 0.03, 0.04, 0.06]
BASE = {"domain.size": [0.04, 0.06], "particles.diameter": [0.003, 0.004],
        "particles.region": [], "time.end": 0.03, "output.interval": 0.005,
        "output.checkpoint_interval": 0.005}
FEED = {"box": BOX, "rate": 2000.0, "velocity": [0.0, -0.5]}


def _rows(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return [[float(v) for v in r] for r in rows[1:]]


def test_count_follows_rate_times_time_within_one_grain(make_case):
    """At every step: 0 <= rate (t - start) - inserted < 1 (one grain per insertion time,
    ``every`` = 1/rate by default), and no grain before ``start`` nor after ``end``."""
    start, end, rate = 0.004, 0.02, 2000.0
    case = make_case("box", {**BASE, "particles.insert": [{**FEED, "start": start,
                                                           "end": end}]})
    sim = fvdem.Simulation(case, write=False)
    worst = []

    def check(s):
        owed = rate * (min(s.time, end) - start) if s.time >= start else 0.0
        worst.append(owed - s.particles.n)

    sim.add_callback("count", check, IterationInterval(1))
    sim.run()
    lag = np.array(worst)
    assert lag.min() >= -1e-9 and lag.max() < 1.0
    assert sim.particles.n == math.floor(rate * (end - start) + 1e-9) == 32
    assert sim.activities["insert"].total == 32


def test_no_overlap_at_insertion_and_mass_is_conserved(make_case):
    """A fast feed into a small box over a bed: every grain as it is placed lies wholly
    inside the box and overlaps no grain (the box fills, so grains wait: the shortfall
    is logged); the grains' mass is that of the grains placed, to round-off."""
    case = make_case("box", {**BASE, "particles.region": [
        {"fill": "hex", "box": [0.0, 0.0, 0.04, 0.012], "fixed": True}],
        "particles.insert": [{"box": [0.0, 0.012, 0.04, 0.024], "rate": 20000.0,
                              "velocity": [0.0, 0.0]}], "time.end": 0.006})
    sim = fvdem.Simulation(case, write=False)
    n0 = sim.particles.n
    prev, worst = [n0], []

    def check(s):
        p = s.particles
        if p.n == prev[0]:
            return
        new = range(prev[0], p.n)  # appended at the end (no grain leaves this box)
        prev[0] = p.n
        x, r = p.position, p.radius
        for i in new:
            d = np.hypot(*(x - x[i]).T)
            d[i] = np.inf
            worst.append(float((d - r - r[i]).min()))
            assert 0.0 <= x[i, 0] - r[i] and x[i, 0] + r[i] <= 0.04
            assert 0.012 <= x[i, 1] - r[i] and x[i, 1] + r[i] <= 0.024

    sim.add_callback("overlap", check, IterationInterval(1))
    notes = []
    sim.note = lambda level, msg: notes.append((level, msg))
    sim.run()
    assert worst and min(worst) >= 0.0
    placed = sim.activities["insert"].total
    assert sim.particles.n == n0 + placed and placed < 20000.0 * 0.006  # the box filled
    assert any("the box is full" in m for _, m in notes)
    free = ~sim.particles.fixed
    d = 2.0 * sim.particles.radius[free]
    m_ins = (math.pi / 6.0 * d**3 * 2700.0).sum()
    assert sim.particles.mass[free].sum() == pytest.approx(m_ins, rel=1e-14)


def test_inserted_equals_present_plus_removed_through_an_outlet(case_dir):
    """Grains fall through an outlet floor: every inserted id is in the box or in
    outlet.csv, once; inserted.csv has rate x time rows; masses add up."""
    d = case_dir("box", {**BASE, "domain.boundaries.bottom": "outlet",
                         "particles.insert": [{**FEED, "velocity": [0.0, -2.0]}],
                         "time.end": 0.04})
    sim = fvdem.Simulation(fvdem.load_case(d))
    sim.run()
    inserted = _rows(d / "postProcessing" / "inserted.csv")
    gone = _rows(d / "postProcessing" / "outlet.csv")
    assert len(inserted) == math.floor(2000.0 * sim.time + 1e-9)
    assert len(gone) > 10 and sim.outlet.total == len(gone)
    ids_in = sorted(int(r[1]) for r in inserted)
    have = sorted(list(sim.particles.id) + [int(r[1]) for r in gone])
    assert have == ids_in and len(set(ids_in)) == len(ids_in)
    m = lambda dd: (math.pi / 6.0 * np.asarray(dd) ** 3 * 2700.0).sum()  # noqa: E731
    by_id = {int(r[1]): r[7] for r in inserted}
    assert sim.particles.mass.sum() + m([by_id[int(r[1])] for r in gone]) == \
        pytest.approx(m([r[7] for r in inserted]), rel=1e-13)


@pytest.mark.parametrize("base", ["box", "hertz-box"])
def test_resumed_run_gives_the_same_bits(case_dir, base):
    """Straight to 0.03 s, against to 0.015 s then --resume --set time.end=0.03: the same
    grains (ids, positions, velocities, spins) and the same inserted.csv, byte for byte
    (frictionless and frictional: the contact springs survive the growth)."""
    over = {**BASE, "particles.insert": [{**FEED, "diameter": {
        "sizes": [0.003, 0.004], "mass_fractions": [0.3, 0.7]}}]}
    a = case_dir(base, over, name="straight")
    b = case_dir(base, {**over, "time.end": 0.015}, name="split")
    sa = fvdem.Simulation(fvdem.load_case(a))
    sa.run()
    fvdem.Simulation(fvdem.load_case(b)).run()
    sb = fvdem.Simulation(fvdem.load_case(b, {"time.end": 0.03}), resume=True)
    sb.run()
    assert sa.particles.n == sb.particles.n == 60
    for k in ("id", "position", "velocity", "angular_velocity", "radius"):
        assert np.array_equal(getattr(sa.particles, k), getattr(sb.particles, k)), k
    fa = (a / "postProcessing" / "inserted.csv").read_bytes()
    assert fa == (b / "postProcessing" / "inserted.csv").read_bytes()


def test_sizes_follow_the_distribution():
    """Discrete mass fractions are allocated per block of BLOCK grains (within one grain's
    share of each block); a uniform [a, b] has the mean (a + b) / 2 within 4 standard errors;
    the diameters of grains i0..i1 do not depend on how the range is split."""
    spec = {"sizes": [0.002, 0.004], "mass_fractions": [0.5, 0.5]}
    d = ins.diameters(spec, 7, 0, 0, 4 * ins.BLOCK)
    m = d**3
    frac = m[d == 0.002].sum() / m.sum()
    share = 0.004**3 / (ins.BLOCK * (0.5 * 0.002**3 + 0.5 * 0.004**3) / 0.5) * 2
    assert abs(frac - 0.5) <= share
    u = ins.diameters([0.003, 0.004], 7, 1, 0, 2000)
    assert abs(u.mean() - 0.0035) < 4 * 0.001 / math.sqrt(12 * 2000)
    assert np.array_equal(np.concatenate([ins.diameters(spec, 7, 0, 0, 300),
                                          ins.diameters(spec, 7, 0, 300, 700)]), d[:700])


def test_check_shows_the_insertion(case_dir, capsys):
    from fvdem.tools.cli import main
    d = case_dir("box", {**BASE, "particles.insert": [{**FEED, "end": 0.01}]})
    assert main(["check", str(d)]) == 0
    out = capsys.readouterr().out
    assert "particles.insert[0]: 2000 grains/s into box" in out and "20 grains by t = 0.01 s" \
        in out


@pytest.mark.parametrize("over, why", [
    ({"rate": -5.0}, "particles.insert[0].rate"),
    ({"rate": 0.0}, "particles.insert[0].rate"),
    ({"box": [0.0, 0.03, 0.05, 0.06]}, "lies outside the domain"),
    ({"box": [0.0, 0.06, 0.04, 0.03]}, "must be [x0, y0, x1, y1]"),
    ({"box": [0.0, 0.03, 0.003, 0.06]}, "narrower than the largest grain"),
    ({"start": 0.02, "end": 0.01}, "the window [0.02, 0.01] s is empty"),
    ({"every": 0.0}, "particles.insert[0].every"),
    ({"count": 0}, "particles.insert[0].count"),
    ({"spam": 1}, "particles.insert[0]"),
    ({"diameter": {"normal": [0.003, -1.0], "bounds": [0.002, 0.004]}},
     "particles.insert[0].diameter"),
])
def test_bad_values_are_one_line_exit_2(case_dir, capsys, over, why):
    from fvdem.tools.cli import main
    d = case_dir("box", {**BASE, "particles.insert": [{**FEED, **over}]})
    assert main(["check", str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and why in err[0], err


# -- insertion into a gas case (FluidModel.on_insert) -------------------------------------
# the fixed square bed of the "bed" base with an upward inflow of 0.01 m/s and a pressure
# top, 2000 grains/s falling in above it
GAS_BED = {"domain.gravity": [0.0, -9.81], "time.end": 0.02, "output.interval": 0.01,
           "particles.insert": [{"box": [0.0, 0.14, 0.088, 0.176], "rate": 2000.0,
                                 "velocity": [0.0, -0.3]}]}


def test_simple_gas_sees_the_inserted_grains_from_their_insertion(make_case):
    """SIMPLE with an insertion. The void fraction eps0 the continuity equation (seed eq.
    3.2) starts a gas step from is, in every cell, that of the last gas step's grains plus
    the grains inserted since at the places they were inserted (to round-off): the pressure
    solve sees their motion since their insertion and no source from their appearance.
    With it, the gas volume balance of every gas step, inflow - outflow - sum (eps -
    eps0) V / dt_gas with that eps0, is within the solver's tolerance
    (fluid.simple.tolerance = 1e-5) of the inflow; and the count is rate x time within one
    grain at every step."""
    case = make_case("bed", GAS_BED)
    sim = fvdem.Simulation(case, write=False)
    n0 = sim.particles.n
    m, g = sim.fluid, sim.fluid.grid
    cell = g.dx * g.dy
    st = {"n": n0, "new": np.zeros(g.shape), "want": None}
    lag, worst, bal = [], [], []

    def check(s):
        p = s.particles
        lag.append(2000.0 * s.time - (p.n - n0))
        if p.n > st["n"]:  # just placed: where the gas model must count them
            st["new"] = st["new"] + m.ex.solid_area(p.position[st["n"]:], p.radius[st["n"]:])
            st["n"] = p.n
        if s.step_count % s.fluid_every:
            return
        if st["want"] is not None:  # the gas step since the last call
            worst.append(float(np.abs(m.eps0 - st["want"]).max()))
            fx, fy = m.face_flux()
            net = ((fx[0].sum() - fx[-1].sum()) * g.dy
                   + (fy[:, 0].sum() - fy[:, -1].sum()) * g.dx)
            gain = ((m.void_fraction - st["want"]).sum() * cell) / (s.dt * s.fluid_every)
            bal.append((net - gain) / (0.01 * 0.088))
        st["want"] = m.eps3(m.solid2 + st["new"])  # eps0 of the next gas step
        st["new"] = np.zeros(g.shape)

    sim.add_callback("gas", check, IterationInterval(1))
    sim.run()
    assert sim.particles.n - n0 == 40 == sim.activities["insert"].total
    assert min(lag) >= -1e-9 and max(lag) < 1.0
    assert len(worst) >= 15 and max(worst) < 1e-12, worst
    assert max(abs(b) for b in bal) < 1e-5, bal


@pytest.mark.parametrize("model", ["simple", "darcy"])
@pytest.mark.parametrize("start", ["bed", "empty"])
def test_resumed_gas_run_with_insertion_gives_the_same_bits(case_dir, model, start):
    """Both gas models with an insertion, over an outlet floor (grains leave and arrive
    between gas steps: both hooks interleave), from 30 grains or from none: straight to
    0.02 s, against to 0.01 s then --resume --set time.end=0.02: the same grains (present
    + gone = rate x time + initial) and the same gas state (fields, previous grains,
    forces), bit for bit."""
    n0 = 30 if start == "bed" else 0
    region = [{"fill": "random", "box": [0.0, 0.0, 0.032, 0.032], "count": 30,
               "velocity": [0.0, -1.0]}] if n0 else []
    over = {"fluid.model": model, "particles.region": region,
            "domain.boundaries.bottom": "outlet", "particles.insert": [
                {"box": [0.0, 0.036, 0.032, 0.064], "rate": 1000.0, "velocity": [0.0, -2.0]}]}
    a = case_dir("twogas", over, name="straight")
    b = case_dir("twogas", {**over, "time.end": 0.01}, name="split")
    sa = fvdem.Simulation(fvdem.load_case(a))
    sa.run()
    fvdem.Simulation(fvdem.load_case(b)).run()
    sb = fvdem.Simulation(fvdem.load_case(b, {"time.end": 0.02}), resume=True)
    sb.run()
    assert sa.particles.n == sb.particles.n
    assert sa.particles.n + sa.outlet.total == n0 + 20 == sb.particles.n + sb.outlet.total
    assert sa.outlet.total > 0 or not n0
    for k in ("id", "position", "velocity", "angular_velocity", "fluid_force"):
        assert np.array_equal(getattr(sa.particles, k), getattr(sb.particles, k)), k
    ga, gb = sa.fluid.state(), sb.fluid.state()
    assert ga.keys() == gb.keys()
    for k in ga:
        assert np.array_equal(np.asarray(ga[k]), np.asarray(gb[k])), k
    assert np.abs(sa.particles.fluid_force[-5:]).max() > 0  # the new grains feel the gas


def test_darcy_takes_the_inserted_grains_at_once(make_case):
    """Darcy with an insertion: at each insertion the fields are rebuilt from the grains of
    the last gas step plus the new ones where they are placed, the pressure is unchanged
    (the gas the grains displace leaves with them), and the new grains get the gas force
    of those fields at once (the force per unit area gathered over their discs, eq. 2.13);
    rate x time of them by the end."""
    case = make_case("twogas", {"fluid.model": "darcy", "particles.region": [
        {"fill": "random", "box": [0.0, 0.0, 0.032, 0.032], "count": 30}],
        "particles.insert": [{"box": [0.0, 0.036, 0.032, 0.064], "rate": 1000.0}]})
    sim = fvdem.Simulation(case, write=False)
    m = sim.fluid
    st = {"n": sim.particles.n, "grains": None, "P": None}
    seen = []

    def check(s):
        p = s.particles
        if p.n > st["n"] and st["grains"] is not None:
            k = st["n"]
            if (s.step_count - 1) % s.fluid_every:  # no gas step since the last call
                assert np.array_equal(m._grains[0][:k], st["grains"])
                assert np.array_equal(m.pressure, st["P"])
            assert np.array_equal(m._grains[0][k:], p.position[k:])
            F, _ = m.dep.gather_area(p.position[k:], p.area[k:], m.force_n)
            assert np.array_equal(p.fluid_force[k:], F)
            seen.append(float(np.abs(F).max()))
        st["n"], st["grains"], st["P"] = p.n, m._grains[0].copy(), m.pressure.copy()

    sim.add_callback("darcy", check, IterationInterval(1))
    sim.run()
    assert sim.particles.n == 30 + 20 and len(seen) >= 15 and min(seen) > 0


def test_an_indexed_override_and_the_resolved_case(case_dir):
    """`--set particles.insert[0].rate=...` reaches the table; case.resolved.toml holds
    the insertion (its keys are physics: a resume with another rate is refused)."""
    d = case_dir("box", {**BASE, "particles.insert": [{**FEED, "end": 0.01}]})
    case = fvdem.load_case(d, ["particles.insert[0].rate=500.0"])
    assert case.inserts[0].rate == 500.0
    assert case.resolved()["particles"]["insert"][0]["rate"] == 500.0
    from fvdem.case.fingerprint import physics_fingerprint
    a = physics_fingerprint(case)
    b = physics_fingerprint(fvdem.load_case(d))
    assert a != b


def test_a_darcy_units_case_converts_the_insertion(tmp_path):
    """units = "darcy": box and diameter in l0, velocity in U0, start/end/every in tau,
    rate in 1/tau (docs/case-reference.md, the darcy-units table)."""
    import shutil
    from pathlib import Path
    src = Path(__file__).resolve().parents[2] / "cases" / "darcy-falling-layer"
    d = tmp_path / "dfl"
    shutil.copytree(src, d, ignore=shutil.ignore_patterns("VTK", "postProcessing",
                                                          "checkpoints", "*.py"))
    feed = {"box": [0.0, 10.0, 60.0, 40.0], "rate": 2.0, "start": 1.0, "end": 3.0,
            "every": 0.5, "velocity": [0.0, -1.0], "diameter": 2.0}
    case = fvdem.load_case(d, {"fluid.model": "none", "particles.insert": [feed]})
    sc, s = case.scales, case.inserts[0]
    l0, tau, u0 = sc["l0"], sc["tau"], sc["U0"]
    assert s.box == pytest.approx([0.0, 10.0 * l0, 60.0 * l0, 40.0 * l0], rel=1e-12)
    assert s.diameter == pytest.approx(2.0 * l0, rel=1e-12)
    assert s.velocity == pytest.approx([0.0, -u0], rel=1e-12)
    assert (s.start, s.end, s.every) == pytest.approx((tau, 3.0 * tau, 0.5 * tau), rel=1e-12)
    assert s.rate == pytest.approx(2.0 / tau, rel=1e-12)
    assert ins.target(s, 3.0 * tau, s.end) == 4  # 2 grains per tau over 2 tau


def test_an_absurd_rate_fills_the_box_and_stops_there(make_case):
    """rate = 1e9 grains/s: each insertion time tries at most what the box can hold, the
    box fills (no overlap) and the run goes on; the rest stays owed."""
    case = make_case("box", {**BASE, "particles.insert": [{**FEED, "rate": 1e9,
                                                           "every": 0.001}],
                             "time.end": 0.003})
    sim = fvdem.Simulation(case, write=False)
    sim.note = lambda level, msg: None
    sim.run()
    a = sim.activities["insert"]
    p = sim.particles
    assert 10 < a.total == p.n < 0.04 * 0.03 / (math.pi * 0.0015**2)
    assert a.last_owed > 1e6
    from scipy.spatial.distance import pdist
    gap = pdist(p.position) - (p.radius[:, None] + p.radius[None, :])[
        np.triu_indices(p.n, 1)]
    assert gap.min() > -0.5 * p.radius.min()  # grains placed apart, then only pressed
