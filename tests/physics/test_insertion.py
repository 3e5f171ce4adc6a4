"""``[[particles.insert]]``: grains inserted during the run at a stated rate (issue 20
item 5). What must hold: the count inserted by time t is rate (t - start) within one
grain; every grain is placed wholly inside its box overlapping no other grain; the
grains' mass is the sum of the inserted grains' masses to round-off (and with an outlet,
present + removed = inserted, by id); a run resumed from a checkpoint gives the same
bits as the uninterrupted run (frictionless and frictional contacts); the sizes follow
the stated distribution; bad values are refused in one line.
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


def test_a_gas_model_is_refused_in_one_line(make_case):
    with pytest.raises(fvdem.CaseError) as ei:
        make_case("twogas", {"particles.insert": [
            {"box": [0.0, 0.032, 0.032, 0.064], "rate": 100.0}]})
    assert len(ei.value.problems) == 1 and "needs fluid.model = \"none\"" in \
        ei.value.problems[0]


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
