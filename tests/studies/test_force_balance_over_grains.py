"""Seed Figs 4.2/4.3 against the pressure difference over the grains (seed 4.1, eq. 4.1;
docs/studies/force-balance.md): ``fvdem_studies.force_balance.over_grains``."""

import pytest

from fvdem_studies.force_balance.over_grains import over_grains

BOXES = (2.0, 2.5, 4.0, 5.0)


@pytest.fixture(scope="module")
def rows():
    return over_grains(boxes=(10 / 9,) + BOXES, widths=(40.0, 80.0))


def _sel(rows, layout, rho_min, width=40.0):
    return {r["box_l0"]: r for r in rows if r["layout"] == layout and r["rho_min"] == rho_min
            and r["width_l0"] == width}


@pytest.mark.parametrize("rho_min", [0.05, 0.25])
def test_block_carries_the_pressure_difference_over_it(rows, rho_min):
    """A block of 6 chains (12 l0 tall) on boxes of 2-5 l0: the summed force is the
    pressure difference over the block times Lx D within 1 % (measured +0.15 to +0.55 %:
    the deposit's halo reaches half a box beyond the block), with either cut-off; against
    the seed's imposed drop the 0.25 cut-off loses 0.9-1.5 % to the empty gas."""
    for box in BOXES:
        r = _sel(rows, "block", rho_min)[box]
        assert abs(r["error_grains"]) < 0.01
        assert r["error_imposed"] < 0.0                 # the empty gas takes a part
    if rho_min == 0.25:
        assert all(-0.02 < _sel(rows, "block", 0.25)[b]["error_imposed"] < -0.005
                   for b in BOXES)


def test_chain_force_is_the_drop_across_its_support_not_the_imposed_drop(rows):
    """One chain (2 l0 tall): with rho_min = 0.05 its deposit is above the cut-off on every
    box and the force is the drop across the nodes it deposits on (1e-9), while the seed's
    imposed drop overstates it by 4-20 % (the empty gas's resistance, seed: "never over
    five percent"). The drop over the chain's own height is the support's linear profile
    over 2 r of its 2 boxes: the force is b / l0 times it (the halo spreads one chain's
    resistance over two boxes)."""
    sel = _sel(rows, "chain", 0.05)
    for box in BOXES:
        r = sel[box]
        assert abs(r["error_support"]) < 1e-9
        assert -0.25 < r["error_imposed"] < -0.03
        assert r["force_N"] / r["expected_grains_N"] == pytest.approx(box, rel=1e-9)
    assert abs(sel[round(10 / 9, 6)]["error_grains"]) < 1e-3    # cells resolve the chain


def test_chain_below_the_cut_off_loses_its_force(rows):
    """rho_min = 0.25: a chain's deposit per node row pi l0 / (4 b) falls under the cut-off
    from b = 4 l0 (0.20), and then the force falls short of the drop across its support
    (measured -21 % at 4 l0, -37 % at 5 l0); above it (b <= 2.5 l0) exact."""
    sel = _sel(rows, "chain", 0.25)
    for box in (2.0, 2.5):
        assert abs(sel[box]["error_support"]) < 1e-9
    assert sel[5.0]["error_support"] < sel[4.0]["error_support"] < -0.1


def test_the_width_does_not_matter(rows):
    for layout in ("block", "chain"):
        for rho_min in (0.05, 0.25):
            a, b = _sel(rows, layout, rho_min, 40.0), _sel(rows, layout, rho_min, 80.0)
            for box in a:
                for k in ("error_imposed", "error_grains", "error_support"):
                    assert a[box][k] == pytest.approx(b[box][k], abs=1e-9)
