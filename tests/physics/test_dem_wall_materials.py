"""Wall materials in the contact kernels (issue 20 item 3; docs/dem.md section 14).

Each spring wall has its own stiffness k_w, damping (a restitution e_w or a dashpot
eta_w) and friction mu_w (``[contact.walls]``, ``[contact.walls.<side>]``). A grain of
mass m on a wall is a linear oscillator of m* = m, so head on it rebounds with e_w and
stays pi / (w0 sqrt(1 - zeta_w^2)) in contact, w0 = sqrt(k_w / m) (the hooke law, seed
eqs. 2.1-2.2); with Hertz and Tsuji's damping the rebound is e_w at any speed
(docs/dem.md section 13). On an incline a sphere rolls (a = 5/7 g sin theta) while
tan theta <= 7/2 mu_w, and slides at a = g (sin theta - mu_w cos theta) above: with the
floor's own mu_w. In every case the grain-grain contacts keep the [contact] values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dem_helpers import WALLS

import fvdem
from fvdem.particles.contact import ContactLaw, contact_time, zeta_from_restitution
from fvdem.particles.engine import DEMEngine
from fvdem.particles.set import ParticleSet
from fvdem.tools.check import check_report

R, RHO, K, G = 0.002, 2700.0, 6400.0, 9.81
M = 4.0 / 3.0 * math.pi * R**3 * RHO
V0 = 0.2


def materials(k=(K,) * 4, e=(None,) * 4, mu=(0.0,) * 4):
    """The per-side arrays of :func:`fvdem.particles.walls.wall_materials`."""
    out = {"stiffness": np.array(k, float), "eta": np.zeros(4), "friction": np.array(mu, float),
           "c_zeta": np.array([0.0 if x is None else 2.0 * zeta_from_restitution(x) for x in e]),
           "restitution": np.array([np.nan if x is None else x for x in e], float)}
    return out


def three_impacts(law, dt, steps):
    """A grain hitting the floor, one hitting the left wall, a head-on pair in the middle
    (no gravity); returns (floor e, left e, pair e, floor contact time)."""
    pos = [[0.05, R + 2 * V0 * dt], [R + 2 * V0 * dt, 0.05], [0.05 - R - V0 * dt, 0.08],
           [0.05 + R + V0 * dt, 0.08]]
    vel = [[0.0, -V0], [-V0, 0.0], [V0 / 2, 0.0], [-V0 / 2, 0.0]]
    p = ParticleSet(pos, vel, R, RHO)
    eng = DEMEngine(p, (0, 0.1, 0, 0.1), WALLS, law, (0.0, 0.0))
    eng.start(dt)
    touching = 0
    for _ in range(steps):
        eng.step(dt)
        touching += p.position[0, 1] < R
    e_pair = (p.velocity[3, 0] - p.velocity[2, 0]) / V0
    return p.velocity[0, 1] / V0, p.velocity[1, 0] / V0, e_pair, touching * dt


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_each_wall_rebounds_with_its_own_restitution(mu):
    # floor e_w = 0.4 and 4 k, left wall e_w = 0.6, grains e = 0.9 (frictionless kernel and
    # general kernel: the head-on impacts have no tangential motion, so mu changes nothing)
    law = ContactLaw(K, restitution=0.9, mode="normal", friction=mu,
                     walls=materials(k=(K, K, 4 * K, K), e=(0.6, 0.9, 0.4, 0.9), mu=(mu,) * 4))
    dt = contact_time(4 * K, M, zeta_from_restitution(0.4)) / 40
    e_floor, e_left, e_pair, t_floor = three_impacts(law, dt, 400)
    assert e_floor == pytest.approx(0.4, rel=5e-3)
    assert e_left == pytest.approx(0.6, rel=5e-3)
    assert e_pair == pytest.approx(0.9, rel=5e-3)
    assert t_floor == pytest.approx(contact_time(4 * K, M, zeta_from_restitution(0.4)),
                                    abs=1.5 * dt)


def test_wall_dashpot_given_as_damping():
    # eta_w = 2 zeta sqrt(k m) given in kg/s is the same wall as restitution e
    e = 0.5
    mat = materials(e=(0.9,) * 4)
    mat["c_zeta"][2], mat["restitution"][2] = 0.0, np.nan
    mat["eta"][2] = 2.0 * zeta_from_restitution(e) * math.sqrt(K * M)
    law = ContactLaw(K, restitution=0.9, mode="normal", walls=mat)
    dt = contact_time(K, M, zeta_from_restitution(e)) / 40
    e_floor, _, e_pair, _ = three_impacts(law, dt, 300)
    assert e_floor == pytest.approx(e, rel=5e-3) and e_pair == pytest.approx(0.9, rel=5e-3)


def test_hertz_walls_rebound_with_their_restitution():
    # Tsuji's damping: e_w at any impact speed; grains 0.8, floor 0.4, left 0.6
    mat = materials(e=(0.6, 0.8, 0.4, 0.8), mu=(0.3,) * 4)
    law = ContactLaw(None, restitution=0.8, model="hertz", youngs_modulus=1e7,
                     poisson_ratio=0.3, friction=0.3, walls=mat)
    dt = 5e-6  # t_c of the pair at 0.1 m/s is 6e-4 s
    e_floor, e_left, e_pair, _ = three_impacts(law, dt, 800)
    assert e_floor == pytest.approx(0.4, rel=5e-3)
    assert e_left == pytest.approx(0.6, rel=5e-3)
    assert e_pair == pytest.approx(0.8, rel=5e-3)


def incline(theta, mu, mu_floor):
    """A sphere at rest on the floor under gravity tilted by theta; returns its a, m/s^2."""
    gvec = (G * math.sin(theta), -G * math.cos(theta))
    pos = [[0.05, R - M * G * math.cos(theta) / K]]
    p = ParticleSet(pos, [[0.0, 0.0]], R, RHO)
    law = ContactLaw(K, restitution=0.5, mode="normal", friction=mu,
                     walls=materials(e=(0.5,) * 4, mu=(mu, mu, mu_floor, mu)))
    sides = dict(WALLS, left="periodic", right="periodic")
    eng = DEMEngine(p, (0.0, 0.2, 0.0, 0.1), sides, law, gvec)
    dt = contact_time(K, M / 2, zeta_from_restitution(0.5)) / 30
    eng.start(dt)
    n = int(0.02 / dt)
    for _ in range(n):
        eng.step(dt)
    v1 = p.velocity[0, 0]
    for _ in range(n):
        eng.step(dt)
    return (p.velocity[0, 0] - v1) / (n * dt)


@pytest.mark.parametrize("mu, mu_floor", [(0.0, 0.1), (0.5, 0.1), (0.0, 0.5), (0.05, 0.5)])
def test_incline_follows_the_floors_friction(mu, mu_floor):
    # theta = 30 deg: slides when mu_floor < (2/7) tan theta = 0.165, rolls above; the
    # grains' own mu (none of them here touch each other) does not matter
    theta = math.radians(30.0)
    a = incline(theta, mu, mu_floor)
    if mu_floor < 2.0 / 7.0 * math.tan(theta):
        ref = G * (math.sin(theta) - mu_floor * math.cos(theta))
    else:
        ref = 5.0 / 7.0 * G * math.sin(theta)
    assert a == pytest.approx(ref, rel=5e-3)


def test_uniform_walls_give_the_same_bits_as_no_walls_table():
    # the wall rows of the grains' own material are exactly the scalar law's
    for mu in (0.0, 0.3):
        runs = []
        for walls in (None, materials(e=(0.9,) * 4, mu=(mu,) * 4)):
            law = ContactLaw(K, restitution=0.9, mode="normal", friction=mu, walls=walls)
            dt = contact_time(K, M, zeta_from_restitution(0.9)) / 40
            runs.append(three_impacts(law, dt, 200))
        assert runs[0] == runs[1]


ONE = {"domain.gravity": [0.0, 0.0], "particles.region": [], "particles.file": "p.csv",
       "contact.restitution": 0.9, "time.end": 0.02, "output.interval": 0.01}
CSV = {"p.csv": "x, y, vx, vy, radius\n0.025, 0.004, 0.0, -0.2, 0.002\n"}


def test_case_floor_restitution_reaches_the_kernel(make_case):
    case = make_case("box", {**ONE, "contact.walls": {"bottom": {"restitution": 0.4}}},
                     files=CSV)
    line = next(s for s in check_report(case) if s.startswith("walls "))
    assert "bottom k_w = 6400 N/m, e_w = 0.4," in line and "left k_w = 6400 N/m, e_w = 0.9" in line
    sim = fvdem.Simulation(case, write=False)
    for _ in range(4000):
        sim.step(1)
        if sim.particles.velocity[0, 1] > 0 and sim.particles.position[0, 1] > R:
            break
    assert sim.particles.velocity[0, 1] == pytest.approx(0.4 * V0, rel=5e-3)
