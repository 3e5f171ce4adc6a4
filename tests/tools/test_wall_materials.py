"""Wall materials (issue 20 item 3, src/fvdem/particles/walls.py): ``[contact.walls]`` and
``[contact.walls.<side>]`` parsed, resolved per side, checked, shown by ``fvdem check``.

The contact kernels take each side's values (tests/physics/test_dem_wall_materials.py
checks the physics); what is refused is contradictory or meaningless input, one line each.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fvdem
from fvdem.tools.check import check_report
from fvdem.particles.contact import zeta_from_restitution
from fvdem.particles.walls import wall_materials

ONE = {"domain.gravity": [0.0, 0.0], "particles.region": [], "particles.file": "p.csv",
       "contact.restitution": 1.0, "time.end": 0.02, "output.interval": 0.01}
CSV = {"p.csv": "x, y, vx, vy, radius\n0.025, 0.004, 0.0, -0.2, 0.002\n"}


def test_wall_stiffness_reaches_the_contact(make_case):
    # an elastic grain hitting the floor head-on stays in contact pi sqrt(m / k_w)
    case = make_case("box", {**ONE, "contact.walls": {"stiffness": 4 * 6400.0}}, files=CSV)
    sim = fvdem.Simulation(case, write=False)
    r, m = 0.002, 4.0 / 3.0 * math.pi * 0.002**3 * 2700.0
    touching = 0
    for _ in range(4000):
        sim.step(1)
        touching += sim.particles.position[0, 1] < r
        if sim.particles.velocity[0, 1] > 0 and sim.particles.position[0, 1] > r:
            break
    t_c = math.pi * math.sqrt(m / (4 * 6400.0))
    assert touching * sim.dt == pytest.approx(t_c, abs=2 * sim.dt)
    assert sim.particles.velocity[0, 1] == pytest.approx(0.2, rel=2e-3)  # e = 1
    # the contact time of the case is the wall's (stiffer, m* = m): dt follows it
    assert case.critical["k"] == 4 * 6400.0 and case.critical["m_eff"] == pytest.approx(m)


def test_per_side_values_resolve_over_the_common_table(make_case):
    # what the kernels get (ContactLaw's wall rows)
    case = make_case("box", {"contact.walls": {"restitution": 0.5, "friction": 0.0,
                                               "bottom": {"damping": 0.0}}})
    m = wall_materials(case.contact)
    c = 2.0 * zeta_from_restitution(0.5)
    assert list(m["c_zeta"]) == [c, c, 0.0, c]  # bottom: its own dashpot
    assert list(m["eta"]) == [0.0] * 4 and list(m["stiffness"]) == [6400.0] * 4
    assert np.isnan(m["restitution"][2]) and m["restitution"][0] == 0.5


def test_check_shows_the_walls(make_case):
    case = make_case("box", {"contact.walls": {"stiffness": 3000.0, "restitution": 0.7}})
    line = next(s for s in check_report(case) if s.startswith("walls "))
    assert "bottom k_w = 3000 N/m, e_w = 0.7, mu_w = 0" in line
    resolved = case.resolved()["contact"]["walls"]
    assert resolved["stiffness"] == 3000.0 and resolved["restitution"] == 0.7


@pytest.mark.parametrize("walls, why", [
    ({"friction": 0.3}, "wall friction (left, right, bottom, top) needs 'contact.damping_mode'"),
    ({"damping": 0.1, "restitution": 0.5}, "give either 'contact.walls.damping'"),
    ({"top": {"friction": 0.0}, "stiffness": -1.0}, "out of range"),
])
def test_refused_in_one_line(make_case, walls, why):
    with pytest.raises(fvdem.CaseError) as ei:
        make_case("box", {"contact.walls": walls})
    assert len(ei.value.problems) == 1 and why in ei.value.problems[0]


def test_values_of_the_kernels_are_accepted(make_case):
    case = make_case("box", {"contact.walls": {"restitution": 0.3, "bottom": {
        "stiffness": 100.0, "friction": 0.4}}, "contact.damping_mode": "normal"})
    assert case.critical["k"] == 6400.0  # the stiffest wall (m* = m) against the pair's


def test_hertz_walls_take_no_stiffness_or_dashpot(make_case):
    for key, value in (("stiffness", 1e4), ("damping", 0.01)):
        with pytest.raises(fvdem.CaseError) as ei:
            make_case("hertz-box", {"contact.walls": {"bottom": {key: value}}}, name=key)
        assert len(ei.value.problems) == 1
        assert f"'contact.walls.bottom.{key}' applies to 'contact.model' = \"hooke\"" \
            in ei.value.problems[0]
    case = make_case("hertz-box", {"contact.walls": {"restitution": 0.5}}, name="ok")
    line = next(s for s in check_report(case) if s.startswith("walls "))
    assert "bottom Hertz (grains' E*), e_w = 0.5, mu_w = 0.3" in line


def test_side_table_needs_a_spring_wall(make_case):
    with pytest.raises(fvdem.CaseError, match=r"\[contact.walls.top\] applies to a spring "):
        make_case("box", {"domain.boundaries": {"top": "reflect"},
                          "contact.walls": {"top": {"restitution": 0.7}}})
    with pytest.raises(fvdem.CaseError, match="not both"):
        make_case("box", {"contact.wall_stiffness": 100.0,
                          "contact.walls": {"stiffness": 100.0}}, name="both")
