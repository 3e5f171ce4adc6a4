"""The frictionless Hooke pass on the half list (each pair evaluated once, Newton's third
law): the same bits as every grain evaluating all its pairs from its own side and adding
them in neighbour-index order (the full list the engine used before, kept as the test
reference ``full_list_forces``), through stale lists, periodic sides, fixed grains, both
damping modes, the contact-edge weight and spring walls of their own stiffness."""

import numpy as np
import pytest
from reference_kernels import full_list_forces

from fvdem.particles.contact import ContactLaw
from fvdem.particles.engine import DEMEngine
from fvdem.particles.set import ParticleSet


def gas(seed, n, periodic, mode, fixed_share, rest=0.7):
    rng = np.random.default_rng(seed)
    L = 0.04
    r = rng.uniform(0.0004, 0.0009, n)
    pos = rng.uniform(0.001, L - 0.001, (n, 2))
    vel = rng.normal(0, 0.3, (n, 2))
    fixed = rng.random(n) < fixed_share
    vel[fixed] = 0.0
    p = ParticleSet(pos, vel, r, 2500.0, fixed)
    side = "periodic" if periodic else "wall"
    sides = dict(left=side, right=side, bottom="wall", top="wall")
    law = ContactLaw(5000.0, restitution=rest, mode=mode, wall_stiffness=8000.0)
    return p, DEMEngine(p, (0, L, 0, L), sides, law, (0, -9.81)), L


def reference(p, eng, vel):
    law, f = eng.law, np.zeros_like(p.force)
    full_list_forces(p.position, vel, p.radius, p.mass, p.fixed, law.k, law.eta, law.c_zeta,
                     law.wall_rows(), law.mode_code, eng.per_x, eng.per_y, eng.lx, eng.ly,
                     eng.dt_edge, eng.reach, eng.bounds, eng.kinds, f)
    return f


@pytest.mark.parametrize("periodic, mode, fixed_share",
                         [(True, "relative", 0.1), (False, "normal", 0.0),
                          (True, "normal", 0.3), (False, "relative", 0.05)])
def test_half_list_forces_equal_the_full_list_sums_bitwise(periodic, mode, fixed_share):
    p, eng, _ = gas(11, 900, periodic, mode, fixed_share)
    dt = 2e-6
    eng.start(dt)
    checked = 0
    for s in range(300):
        eng.step(dt)
        if s % 60 == 59:  # the list is some steps old here (rebuilt every few steps)
            vel = p.velocity + 0.01 * np.sin(p.position[:, ::-1] * 1e3)  # any velocities
            eng.compute_forces(vel=vel)
            ref = reference(p, eng, vel)
            assert np.abs(ref).max() > 0.0
            assert ref.tobytes() == p.force.tobytes()
            checked += 1
    assert checked == 5 and eng.builds > 5


def test_a_pair_gets_exactly_opposite_forces():
    """Newton's third law in floating point: the second grain gets -F of the first."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        pos = np.array([[0.01, 0.01], [0.01, 0.01]]) + rng.uniform(-0.0008, 0.0008, (2, 2))
        p = ParticleSet(pos, rng.normal(size=(2, 2)), rng.uniform(0.0005, 0.001, 2), 2700.0)
        sides = dict.fromkeys(("left", "right", "bottom", "top"), "open")
        eng = DEMEngine(p, (0, 0.02, 0, 0.02), sides, ContactLaw(6400.0, restitution=0.5),
                        (0, 0))
        eng.start(1e-5)
        assert np.array_equal(p.force[0], -p.force[1])
    assert eng.half.npair == 1


def test_each_pair_is_listed_once():
    p, eng, L = gas(2, 600, True, "relative", 0.2)
    eng.start(1e-6)
    i, j = eng.half.grains(eng.order)
    assert np.all(i < j)
    assert len(set(zip(i.tolist(), j.tolist()))) == eng.half.npair
    # every contact is among them
    d = p.position[:, None, :] - p.position[None, :, :]
    d[..., 0] -= L * np.round(d[..., 0] / L)
    touch = np.hypot(d[..., 0], d[..., 1]) < p.radius[:, None] + p.radius[None, :]
    both = p.fixed[:, None] & p.fixed[None, :]
    a, b = np.nonzero(np.triu(touch & ~both, 1))
    assert set(zip(a.tolist(), b.tolist())) <= set(zip(i.tolist(), j.tolist()))
