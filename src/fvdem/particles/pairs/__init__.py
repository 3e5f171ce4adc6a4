"""The half neighbour list: each pair once, grains sorted in space (kernels in
:mod:`fvdem.particles.pairs.kernels`); imports only :mod:`fvdem.particles.kernels`."""

from __future__ import annotations

import numpy as np

from fvdem.particles.pairs import kernels as PK

#: columns of the packed slot rows (friction/kernels.py names them)
SP_COLS = 9


class HalfList:
    """Pairs of N grains within r_i + r_j + skin, each once, in the spatial (cell) order.

    ``order[s]`` (the engine's cell sort) is the grain in slot ``s`` and ``rank`` its
    inverse; ``sp`` holds one packed row per slot (positions, radius, velocities), written
    by the integrator through ``rank`` and moved with the slots at each build. The views
    ``pa``, ``pb`` (slots of each pair), ``etp`` (dashpots, kg/s), ``pf`` (force buffer),
    ``pov`` (overlaps) have the list's length ``npair``; ``gstart``, ``gent`` list each
    slot's entries sorted by neighbour grain (:func:`kernels.grain_entries`).

    ``cols``: columns of ``pf`` (4 with friction: forces and torques; 2 for the
    frictionless kernels); ``rows``: keep the packed slot rows (the frictional kernels'
    input; the frictionless ones read the grain arrays).
    """

    def __init__(self, n, cols=4, rows=True):
        self.n = n
        self.cols, self.rows = cols, rows
        self.rank = np.arange(n, dtype=np.int64)
        nr = n if rows else 0
        self.sp = np.zeros((nr, SP_COLS))
        self._sp2 = np.zeros((nr, SP_COLS))
        self.pstart = np.zeros(n + 1, dtype=np.int64)
        self.gstart = np.zeros(n + 1, dtype=np.int64)
        self.cnt = np.zeros(n, dtype=np.int64)
        self.npair = 0
        self._cap = -1
        self._grow(0)

    def _grow(self, m):
        if m <= self._cap:
            return
        cap = int(1.25 * m) + 16
        self._pa, self._pb = np.zeros(cap, np.int32), np.zeros(cap, np.int32)
        self._etp, self._pov = np.zeros(cap), np.zeros(cap)
        self._pf = np.zeros((cap, self.cols))
        self._gent = np.zeros(2 * cap, np.int32)
        self._cap = cap

    def build(self, eng, law):
        """Rebuild from the engine's cell sort (``eng.order``, ``eng.ps`` ... in slot order)."""
        args = (eng.ps, eng.rs, eng.ims, eng.sc, eng.cell_start, eng.ncx, eng.ncy, eng.rowmajor,
                eng.per_x,
                eng.per_y, eng.lx, eng.ly, eng.skin)
        PK.half_count(*args, self.cnt)
        self.pstart[0] = 0
        np.cumsum(self.cnt, out=self.pstart[1:])
        m = int(self.pstart[-1])
        self._grow(m)
        self.npair = m
        self.pa, self.pb = self._pa[:m], self._pb[:m]
        self.etp, self.pov, self.pf = self._etp[:m], self._pov[:m], self._pf[:m]
        self.gent = self._gent[: 2 * m]
        PK.half_fill(*args, self.pstart, self.pa, self.pb, self.etp, law.hertz, law.k, law.estar,
                     law.eta, law.c_zeta)
        PK.grain_entries(self.n, m, self.pa, self.pb, eng.order, self.gstart, self.gent)
        if self.rows:
            PK.permute_rows(self.sp, self.rank, eng.order, self._sp2)
            self.sp, self._sp2 = self._sp2, self.sp
        self.rank[eng.order] = np.arange(self.n, dtype=np.int64)

    def grains(self, order):
        """(i, j) grain indices of every listed pair, i < j."""
        a, b = order[self.pa], order[self.pb]
        return np.minimum(a, b), np.maximum(a, b)
