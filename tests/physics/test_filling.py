"""Fills that work where users expect (issue 20 item 5): ``fill = "pour"`` settles grains
into a dense random packing before the run; ``fill = "random"`` reaches close to the
jamming limit of random sequential addition.

References: random sequential addition of equal discs jams at area fraction 0.547
(Feder 1980, J. Theor. Biol. 87, 237; Hinrichsen, Feder & Jossang 1986); random packings
of frictional discs settled under gravity lie near 0.80-0.84 (below the hexagonal
packing's pi / (2 sqrt 3) = 0.9069).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fvdem
from fvdem.particles.fill import random_fill

BOX = [0.0, 0.0, 0.04, 0.06]


@pytest.fixture(scope="module")
def poured(tmp_path_factory):
    """200 frictional 2 mm grains poured onto a fixed row of grains in a 20 d wide box."""
    import tomli_w
    d = tmp_path_factory.mktemp("pour") / "bed"
    d.mkdir()
    raw = {"case": {"seed": 1}, "domain": {"size": [0.04, 0.06]},
           "particles": {"diameter": 0.002, "density": 2500.0, "region": [
               {"fill": "square", "box": [0.0, 0.0, 0.04, 0.0021], "pitch": 0.004,
                "fixed": True},
               {"fill": "pour", "box": BOX, "count": 200}]},
           "contact": {"stiffness": 2000.0, "restitution": 0.5, "friction": 0.5,
                       "damping_mode": "normal"},
           "time": {"end": 0.01}}
    (d / "case.toml").write_text(tomli_w.dumps(raw))
    return fvdem.load_case(d)


def test_pour_settles_into_a_dense_random_packing(poured):
    init = poured.initial
    free = ~init["fixed"]
    assert free.sum() == 200 and (~free).sum() == 10
    p, r = init["position"][free], init["radius"][free]
    # inside the box's spring walls, pressed into them by at most max_initial_overlap r
    tol = poured.particles.max_initial_overlap * r
    assert (p[:, 0] - r >= -tol).all() and (p[:, 0] + r <= 0.04 + tol).all()
    line = next(s for s in poured.sizes if "poured and settled" in s)
    import re
    bulk = float(re.search(r", ([0-9.]+) in the bulk", line).group(1))
    # dense and random: well above random addition's 0.547, below the hexagonal 0.9069
    assert 0.78 <= bulk <= 0.87, line
    # the same from the positions: the discs' area between 2 and 7 diameters up (centres)
    band = (p[:, 1] > 0.004 + 0.004) & (p[:, 1] < 0.014)
    frac = band.sum() * math.pi * 0.001**2 / (0.04 * 0.006)
    assert 0.72 <= frac <= 0.91  # centre counting in a 3 d band: +- one row of grains
    # at rest: the grains start with the region's velocity (zero)
    assert np.all(init["velocity"][free] == 0.0)


def test_poured_bed_rests_on_the_grains_below_within_the_overlap_limit(poured):
    init = poured.initial
    fixed = init["fixed"]
    fp, fr = init["position"][fixed], init["radius"][fixed]
    p, r = init["position"][~fixed], init["radius"][~fixed]
    d = np.hypot(*(p[:, None, :] - fp[None, :, :]).transpose(2, 0, 1))
    gap = d - r[:, None] - fr[None, :]
    assert (gap.min() >= -poured.particles.max_initial_overlap * 0.001)
    assert (gap < 1e-5).sum() >= 5  # the bed sits on the row of fixed grains
    assert (p[:, 1] - r).min() >= -poured.particles.max_initial_overlap * 0.001


def test_pour_is_logged(poured):
    sim = fvdem.Simulation(poured, write=False)
    from fvdem.run.activities.reporter import banner
    assert any("poured and settled" in s for s in banner(sim))


@pytest.mark.parametrize("over, why", [
    ({"domain.gravity": [0.0, 0.0]}, "needs gravity along -y"),
    ({"particles.region": [{"fill": "pour", "box": BOX}]}, "needs exactly one of 'count'"),
    ({"particles.region": [{"fill": "pour", "box": BOX, "count": 5, "pitch": 0.003}]},
     "'particles.region[0].pitch' applies to lattice fills"),
])
def test_pour_errors_are_one_line(make_case, over, why):
    _one_line(make_case, over, why)


@pytest.mark.parametrize("over, why", [
    # adversarial F10: both named the grain and "outside the domain", not the region
    ({"particles.region": [{"fill": "pour", "box": [0.0, 0.0, 0.04, 0.004], "count": 900}]},
     "'particles.region[0]': fill = \"pour\" of 900 grains would reach y = 0.3118 m even "
     "packed hexagonally (0.9069), above the domain's top y = 0.06 m"),
    ({"domain.boundaries.bottom": "outlet",
      "particles.region": [{"fill": "pour", "box": BOX, "count": 10}]},
     "'particles.region[0]': fill = \"pour\" presses its grains into the box's bottom "
     "side, which is the domain's bottom side, domain.boundaries.bottom = 'outlet'"),
    ({"particles.region": [{"fill": "pour", "box": [0.0, 0.0, 0.003, 0.06], "count": 5}]},
     "'particles.region[0]': the pour fill's box [0.0, 0.0, 0.003, 0.06] m is narrower"),
])
def test_pour_refusals_name_the_region(make_case, over, why):
    """Adversarial F10 (both) and M5 (a narrow box was called a random fill's)."""
    _one_line(make_case, over, why)


def _one_line(make_case, over, why):
    base = {"particles.region": [{"fill": "pour", "box": BOX, "count": 10}],
            "domain.size": [0.04, 0.06]}
    with pytest.raises(fvdem.CaseError) as ei:
        make_case("box", {**base, **over})
    assert len(ei.value.problems) == 1 and why in ei.value.problems[0]


@pytest.mark.parametrize("fraction", [0.45, 0.52])
def test_random_fill_reaches_past_the_old_limit(fraction):
    # the box: 0.05 x 0.08 m of 1 mm grains (2292 grains at 0.45 were refused)
    r = 0.0005
    n = int(round(fraction * 0.05 * 0.08 / (math.pi * r * r)))
    pos = random_fill((0.0, 0.0, 0.05, 0.08), np.full(n, r), np.random.default_rng(0),
                      np.zeros((0, 2)), np.zeros(0))
    assert pos is not None and len(pos) == n
    from scipy.spatial import cKDTree
    assert not cKDTree(pos).query_pairs(2 * r * (1 - 1e-12))  # no overlap
    assert (pos >= r - 1e-15).all() and (pos[:, 0] <= 0.05 - r).all()


def test_random_fill_refuses_beyond_jamming():
    r = 0.0005  # 0.56 > 0.547: no random sequential addition reaches it
    n = int(round(0.56 * 0.01 * 0.01 / (math.pi * r * r)))
    assert random_fill((0.0, 0.0, 0.01, 0.01), np.full(n, r), np.random.default_rng(0),
                       np.zeros((0, 2)), np.zeros(0)) is None
