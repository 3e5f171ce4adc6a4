"""Exact disc-cell area deposition of the SIMPLE model (seed 3.3.2, Fig. 3.8).

:class:`ExactAreaDeposition` builds the sparse matrix ``W`` (cells x grains)
of exact overlap areas between each grain's disc and each cell, m^2, using the
numba kernel :func:`fvdem.coupling.kernels.disc_cell_overlaps`. Then

- solid area per cell = ``W @ ones`` and sum(solid area) = sum(pi r^2) to
  round-off, including grains on corners and edges of the mesh (the part of
  a disc outside the mesh is counted in the boundary cell it sticks out of);
- the 2-D void (area) fraction is ``eps2 = 1 - W @ ones / (dx dy)``;
- ``Omega = W / (pi r^2)`` (each column sums to one) is the grain -> cell
  weight matrix: interpolation of a cell field to the grains is
  ``Omega.T @ field`` and spreading grain quantities to cells is
  ``Omega @ q``, exact transposes of each other.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from fvdem.coupling.kernels import disc_cell_overlaps


def grain_columns(position, radius):
    """``(x, y, radius)`` contiguous float64 columns of the grains (N,) each, checked:
    N agrees, radii > 0 m, positions finite (ValueError otherwise)."""
    position = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 2)
    radius = np.ascontiguousarray(radius, dtype=np.float64).reshape(-1)
    if radius.shape[0] != position.shape[0]:
        raise ValueError("position (N, 2) and radius (N,) disagree on N")
    if np.any(radius <= 0) or not np.all(np.isfinite(position)):
        raise ValueError("radii must be > 0 m and positions finite")
    return (np.ascontiguousarray(position[:, 0]), np.ascontiguousarray(position[:, 1]),
            radius)


class ExactAreaDeposition:
    """Exact disc-rectangle overlap areas on a :class:`~fvdem.grid.mesh.StaggeredGrid`.

    Parameters
    ----------
    grid : StaggeredGrid
    """

    def __init__(self, grid):
        self.grid = grid
        self.W = None

    def overlaps(self, position, radius):
        """CSR triplet (indptr, cells, areas) of the discs' overlaps, grain-major.

        Parameters
        ----------
        position : (N, 2) array, m.  radius : (N,) array, m.
        """
        x, y, radius = grain_columns(position, radius)
        g = self.grid
        return disc_cell_overlaps(x, y, radius,
                                  float(g.origin[0]), float(g.origin[1]), g.dx, g.dy,
                                  int(g.nx), int(g.ny))

    def update(self, position, radius):
        """Rebuild ``W`` (cells x grains, m^2) for the grains given; returns it."""
        indptr, cells, areas = self.overlaps(position, radius)
        n = np.asarray(radius).shape[0]
        wt = sp.csr_matrix((areas, cells, indptr), shape=(n, self.grid.ncells))
        self.W = wt.T.tocsr()
        self._area = np.pi * np.asarray(radius, dtype=float) ** 2
        return self.W

    def solid_area(self):
        """Solid (disc) area in each cell, (nx, ny), m^2."""
        return np.asarray(self.W.sum(axis=1)).reshape(self.grid.shape)

    def void_fraction_2d(self):
        """2-D void fraction 1 - solid area / cell area, (nx, ny), may be < 0 if overfull."""
        return 1.0 - self.solid_area() / self.grid.cell_area

    def weights(self):
        """``Omega`` = W / (pi r^2): (cells x grains), each column sums to one."""
        inv = np.where(self._area > 0, 1.0 / np.maximum(self._area, 1e-300), 0.0)
        return (self.W @ sp.diags(inv)).tocsr()
