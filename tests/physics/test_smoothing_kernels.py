"""The factorised smoothing kernel's numba passes (fvdem.coupling.smoothing.kernels).

W = Omega F^T (docs/coupling.md, "Why these choices"): the deposit ``F Omega^T`` of
several grain quantities at once must conserve each one's total to round-off, sides and
grains beyond the outer cell centres included (Omega's rows and F's columns sum to one);
the gather ``Omega F^T`` must be its exact transpose (Newton's third law pairwise:
``<spread(v), f> = <v, gather(f)>``); and a field's result must not depend on which
other fields share the call (the passes run field by field in a fixed order).
"""

import numpy as np
import pytest

from fvdem.coupling.smoothing import CellFilter, cic_matrix
from fvdem.grid.mesh import StaggeredGrid

MESHES = [(15, 45, 0.15, 0.90, 0.024),   # the Tsuji bed's mesh, 6 d kernel
          (30, 30, 0.24, 0.24, 0.024),   # the SIMPLE falling layer's
          (7, 5, 0.07, 0.05, 0.05)]      # a kernel wider than the box (clipped, mirrored)


@pytest.mark.parametrize("nx, ny, lx, ly, width", MESHES)
def test_deposit_conserves_and_gather_is_its_transpose(nx, ny, lx, ly, width):
    g = StaggeredGrid(nx, ny, lx, ly)
    filt = CellFilter(g, width)
    rng = np.random.default_rng(7)
    pos = rng.uniform([-0.1 * lx, -0.1 * ly], [1.1 * lx, 1.1 * ly], (700, 2))
    pos[:4] = [[0.0, 0.0], [lx, ly], [0.0, ly], [lx, 0.0]]
    omega = filt.cic(pos)
    vals = rng.normal(size=(700, 3))
    q = filt.to_cells(omega, vals)                       # (3, ncells)
    assert q.sum(axis=1) == pytest.approx(vals.sum(axis=0), rel=0, abs=1e-12)
    f = rng.normal(size=(3, g.ncells))
    seen = filt.to_grains(omega, f)                      # (700, 3)
    assert (q * f).sum(axis=1) == pytest.approx((vals * seen).sum(axis=0), rel=1e-13)
    # the same operator as the sparse matrices Omega and the filter's spread
    om = cic_matrix(g, pos)
    for k in range(3):
        ref = filt.spread(om.T @ vals[:, k]).ravel()
        assert q[k] == pytest.approx(ref, rel=1e-13, abs=1e-15 * np.abs(ref).max())


def test_a_field_does_not_depend_on_the_others_in_its_call():
    g = StaggeredGrid(15, 45, 0.15, 0.90)
    filt = CellFilter(g, 0.024)
    rng = np.random.default_rng(8)
    omega = filt.cic(rng.uniform([0, 0], [0.15, 0.9], (500, 2)))
    vals = rng.normal(size=(500, 3))
    both = filt.to_cells(omega, vals)
    f = rng.normal(size=(2, g.ncells))
    seen = filt.to_grains(omega, f)
    for k in range(3):
        assert np.array_equal(filt.to_cells(omega, vals[:, k:k + 1])[0], both[k])
    for k in range(2):
        assert np.array_equal(filt.to_grains(omega, f[k])[:, 0], seen[:, k])


def test_uniform_cells_stay_uniform_and_bilinear_weights_keep_the_centroid():
    g = StaggeredGrid(15, 45, 0.15, 0.90)
    filt = CellFilter(g, 0.024)
    # mirrored filter: a uniform field stays uniform up to the walls (3 sigma cut: 1e-3)
    assert filt.spread(np.ones(g.shape)) == pytest.approx(1.0, rel=1e-3)
    rng = np.random.default_rng(9)
    pos = rng.uniform([0.005, 0.01], [0.145, 0.89], (300, 2))   # inside the outer centres
    cell, w = filt.cic(pos)
    xc, yc = (a.ravel() for a in g.cell_centers())
    assert w.sum(axis=1) == pytest.approx(1.0, rel=1e-15)
    assert (w * xc[cell]).sum(axis=1) == pytest.approx(pos[:, 0], abs=1e-15)
    assert (w * yc[cell]).sum(axis=1) == pytest.approx(pos[:, 1], abs=1e-15)
