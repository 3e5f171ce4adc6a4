"""The viscous gas's self-induced velocity at a grain (issue 18.3; docs/coupling.md).

``coupling.slip = "undisturbed"`` with ``fluid.simple.viscous = true``: the gas velocity
a grain sees is slowed by the grain's own force; the closures want the velocity without
it. The published corrections (Ireland & Desjardins 2017, J. Comput. Phys. 338;
Balachandar, Liu & Lakhote 2019, J. Comput. Phys. 376; Evrard, Denner & van Wachem 2020,
J. Comput. Phys. X 8; Pakseresht, Esmaily & Apte 2020, J. Comput. Phys. 423) take the
disturbance as the response of the viscous gas to the grain's force spread with the
coupling's kernel: a regularised Stokeslet, or Oseenlet with inertia. Those are 3-D;
here the gas is a 2-D slab of depth ``D`` (the locally averaged equations, model A,
at the grain's kernel ``eps`` ~ 1), so the response is derived for that slab.

A force ``F`` (N) along the slip ``s`` spread with a Gaussian of variance ``S^2 / 2``
per axis, and gathered with the same kernel (so ``S^2`` is the sum of the deposit's and
the gather's variances), linearised about the undisturbed stream (Oseen): in Fourier
space ``(i rho s k_s + mu k^2) u = P(k) f``, ``P = I - k k / k^2`` (continuity).
The streamwise velocity at the kernel, in units ``q = k S``, ``R = rho s S / mu``:

    du = F / (4 pi^2 mu D) int d^2q exp(-q^2/2) q_t^2 / (q^4 + R^2 q_s^2).

``R -> inf``: ``F / (2 sqrt(2 pi) rho s S D)``, the inviscid estimate of
:mod:`fvdem.coupling.smoothing`; ``R -> 0``: ``F ln(1/R) / (4 pi mu D)``, the 2-D Stokes
paradox: in an unbounded slab the Stokes disturbance has no finite value, the Oseen
length ``mu / (rho s)`` or the box bounds it. So the box is kept: sides closed (free
slip) a width ``L`` apart across the slip, the stream unbounded along it, the grain at
mid-width. The transverse modes are then ``cos(n pi x / L)`` with the mean (n = 0)
excluded by continuity, and at mid-width only the even ones reach the grain, so

    du = F S / (pi mu D L) sum_{m >= 1} H(2 pi m S / L, R),
    H(q_t, R) = int dq_s exp(-q^2/2) q_t^2 / (q^4 + R^2 q_s^2),

``H`` in closed form by partial fractions in ``q_s^2`` (poles ``-a``, ``-b`` of ``q^4 +
R^2 q_s^2``) and ``int exp(-x^2/2) / (x^2 + p) dx = pi erfcx(sqrt(p/2)) / sqrt(p)``
(:func:`oseen_mode`). Written as the inviscid estimate times a factor,

    du = F / (2 sqrt(2 pi) rho s S D) (1 - sqrt(2 pi) S / L) tau(R),

``tau -> 1`` for ``R -> inf`` (the same sum with the inviscid ``H = pi exp(-q_t^2/2) /
R`` gives exactly the inviscid estimate with its box factor), so the viscous estimate
blends into the inviscid one at high kernel Reynolds number by construction;
:func:`factor_table` tabulates ``tau`` against ``log R`` for the mesh's mean kernel
variance, and :func:`fvdem.models.simple.exchange.kernels.undisturbed_slip` interpolates
it per grain (the grain's own ``S`` in ``R`` and in the inviscid part). The Stokes
response is linear in ``F`` at any amplitude, so unlike the inviscid estimate this one
holds while ``lambda = du / s`` is close to 1 (the slip seen is ``s (1 - lambda)``); its
errors are then amplified by ``1 / (1 - lambda)``, and the undisturbed slip is capped at
:data:`VISCOUS_SLIP_CAP` times the slip seen (``lambda <= 0.9``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erfcx

#: undisturbed slip at most this many times the slip seen with the viscous gas
VISCOUS_SLIP_CAP = 10.0
#: the table's log10 R range and points per decade; above it tau = 1 (inviscid)
LOG_R_MIN, LOG_R_MAX, PER_DECADE = -4.0, 6.0, 20
#: modes kept: q_t = 2 pi m S / L up to this (exp(-q^2/2) < 3e-18)
Q_MAX = 9.0


def _f(p):
    return erfcx(np.sqrt(p / 2.0)) / np.sqrt(p)


def _df(p):
    z = np.sqrt(p / 2.0)
    e = erfcx(z)
    return -e / (2.0 * p**1.5) + (e - 1.0 / (math.sqrt(math.pi) * z)) / (2.0 * np.sqrt(p))


def oseen_mode(q, R):
    """``H(q_t, R) = int dq_s exp(-(q_s^2 + q_t^2)/2) q_t^2 / (q^4 + R^2 q_s^2)``
    (module docstring), closed form; broadcasts ``q`` (> 0) against ``R`` (>= 0)."""
    q2 = np.asarray(q, dtype=float) ** 2
    R = np.asarray(R, dtype=float)
    root = R * np.sqrt(R * R + 4.0 * q2)           # b - a
    b = 0.5 * (2.0 * q2 + R * R + root)
    a = q2 * q2 / b                                  # a b = q^4, no cancellation
    m = 0.5 * (a + b)
    close = root < 1e-3 * m                         # a ~ b: the derivative (error < 1e-7)
    with np.errstate(divide="ignore", invalid="ignore"):
        diff = (_f(a) - _f(b)) / np.where(close, 1.0, root)
    return math.pi * q2 * np.exp(-q2 / 2.0) * np.where(close, -_df(m), diff)


def viscous_factor(R, S, L):
    """``tau(R)`` (module docstring) for a kernel of ``S`` (m) between sides ``L`` (m)
    apart, against ``R = rho s S / mu`` (array)."""
    R = np.atleast_1d(np.asarray(R, dtype=float))
    dq = 2.0 * math.pi * S / L
    box = 1.0 - math.sqrt(2.0 * math.pi) * S / L
    if box <= 0.0:
        return np.zeros_like(R)
    m = int(math.ceil(Q_MAX / dq))
    out = np.empty_like(R)
    step = max(1, 2_000_000 // m)
    for i in range(0, R.size, step):
        r = R[i:i + step, None]
        total = np.zeros(r.shape[0])
        for j in range(1, m + 1, 200_000):
            q = dq * np.arange(j, min(j + 200_000, m + 1))
            total += oseen_mode(q[None, :], r).sum(axis=1)
        out[i:i + step] = 2.0 * math.sqrt(2.0 * math.pi) * r[:, 0] * S / (math.pi * L) * total
    return out / box


def factor_table(s2x, s2y, hx, hy, lx, ly):
    """``(2, 2 + n)`` table of :func:`viscous_factor` for the slip along x (row 0: the
    kernel across it is ``S^2 = 2 s2y + hy^2 / 6``, sides ``ly`` apart) and along y (row
    1), each ``[log R_0, d log R, tau_0 .. tau_{n-1}]`` (natural logs); ``s2x, s2y`` the
    kernel's mean variance along x and y, m^2; ``hx, hy`` the cell sizes, m."""
    logr = np.log(10.0) * np.linspace(LOG_R_MIN, LOG_R_MAX,
                                      int(round((LOG_R_MAX - LOG_R_MIN) * PER_DECADE)) + 1)
    rows = []
    for s2, h, L in ((s2y, hy, ly), (s2x, hx, lx)):
        S = math.sqrt(2.0 * s2 + h * h / 6.0)
        rows.append(np.concatenate([[logr[0], logr[1] - logr[0]],
                                    viscous_factor(np.exp(logr), S, L)]))
    return np.asarray(rows)
