"""ParticleSet: the grains as a structure of arrays (seed section 2.1).

Grains are spheres moving in a plane (docs/architecture.md conventions): a grain of
radius r and material density rho_p has mass (4/3) pi r^3 rho_p, moment of inertia
(2/5) m r^2 about its axis normal to the plane (it rotates only about that axis),
and its cross-section in the plane is a disc of radius r.
"""

from __future__ import annotations

import numpy as np


class ParticleSet:
    """All grains of a simulation.

    Attributes
    ----------
    position : (N, 2) float64, m
    velocity : (N, 2) float64, m/s
    radius : (N,) float64, m
    mass : (N,) float64, kg (sphere mass)
    fixed : (N,) bool; fixed grains never move (walls of grains, porous media)
    id : (N,) int64; stable identifiers (reinsertion keeps them)
    force : (N, 2) float64, N; contact + wall force of the last evaluation
    fluid_force : (N, 2) float64, N; total force of the gas on each grain
    angular_velocity : (N,) float64, rad/s, counter-clockwise positive (about +z); stays
        constant without friction (no torque acts on frictionless grains)
    inertia : (N,) float64, kg m^2; (2/5) m r^2, a sphere about a diameter
    torque : (N,) float64, N m; contact torque of the last evaluation (about +z)
    """

    def __init__(self, position, velocity, radius, density, fixed=None, ids=None,
                 angular_velocity=None):
        position = np.array(position, dtype=np.float64).reshape(-1, 2)  # always a copy
        n = position.shape[0]
        self.position = position
        self.velocity = np.ascontiguousarray(velocity, dtype=np.float64).reshape(n, 2).copy()
        self.radius = np.ascontiguousarray(np.broadcast_to(radius, (n,)), dtype=np.float64).copy()
        self.density = float(density)
        self.mass = (4.0 / 3.0) * np.pi * self.radius**3 * self.density
        self.fixed = (np.zeros(n, dtype=bool) if fixed is None
                      else np.ascontiguousarray(np.broadcast_to(fixed, (n,)), dtype=bool).copy())
        self.id = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64)
        self.force = np.zeros((n, 2))
        self.fluid_force = np.zeros((n, 2))
        self.inertia = 0.4 * self.mass * self.radius**2
        self.angular_velocity = (np.zeros(n) if angular_velocity is None else
                                 np.ascontiguousarray(np.broadcast_to(angular_velocity, (n,)),
                                                      dtype=np.float64).copy())
        self.torque = np.zeros(n)
        # fixed grains neither move nor turn
        self.velocity[self.fixed] = 0.0
        self.angular_velocity[self.fixed] = 0.0

    @property
    def n(self) -> int:
        """Number of grains."""
        return self.position.shape[0]

    def __len__(self) -> int:
        return self.n

    @property
    def area(self) -> np.ndarray:
        """Disc cross-section areas pi r^2, (N,), m^2."""
        return np.pi * self.radius**2

    @property
    def volume(self) -> np.ndarray:
        """Sphere volumes (4/3) pi r^3, (N,), m^3."""
        return (4.0 / 3.0) * np.pi * self.radius**3

    def kinetic_energy(self) -> float:
        """Translational kinetic energy of the moving grains, J."""
        free = ~self.fixed
        return 0.5 * float(np.sum(self.mass[free, None] * self.velocity[free] ** 2))

    def rotational_energy(self) -> float:
        """Rotational kinetic energy (1/2) I omega^2 of the moving grains, J."""
        free = ~self.fixed
        return 0.5 * float(np.sum(self.inertia[free] * self.angular_velocity[free] ** 2))

    def momentum(self) -> np.ndarray:
        """Total momentum of the moving grains, (2,), kg m/s."""
        free = ~self.fixed
        return np.sum(self.mass[free, None] * self.velocity[free], axis=0)

    # -- checkpoints -------------------------------------------------------
    _STATE = ("position", "velocity", "radius", "mass", "fixed", "id", "force", "fluid_force",
              "angular_velocity", "torque")
    #: arrays that a checkpoint written before rotation existed lacks (then zero)
    _OPTIONAL = ("angular_velocity", "torque")

    def state(self) -> dict:
        """Arrays that restore this set exactly (see :meth:`set_state`)."""
        d = {k: getattr(self, k).copy() for k in self._STATE}
        d["density"] = np.array(self.density)
        return d

    def remove(self, keep) -> None:
        """Keep only the grains where ``keep`` (N,) bool is True (new, shorter arrays)."""
        keep = np.asarray(keep, dtype=bool)
        for k in self._STATE + ("inertia",):
            setattr(self, k, np.ascontiguousarray(getattr(self, k)[keep]))

    def append(self, position, velocity, radius, ids) -> None:
        """Add free grains at the end (an insertion, ``[[particles.insert]]``): positions
        (m, 2) m, velocities (m, 2) m/s, radii (m,) m, ids (m,); no force, no spin yet."""
        new = ParticleSet(position, velocity, radius, self.density, ids=ids)
        for k in self._STATE + ("inertia",):
            setattr(self, k, np.ascontiguousarray(np.concatenate([getattr(self, k),
                                                                  getattr(new, k)])))

    def set_state(self, d: dict) -> None:
        """Overwrite every array in place with what :meth:`state` returned (new arrays
        when the state holds another number of grains: an outlet removed some)."""
        n = np.asarray(d["position"]).shape[0]
        if n != self.n:
            for k in self._STATE + ("inertia",):
                a = getattr(self, k)
                setattr(self, k, np.zeros((n,) + a.shape[1:], dtype=a.dtype))
        for k in self._STATE:
            if k in d or k not in self._OPTIONAL:
                getattr(self, k)[...] = d[k]
            else:
                getattr(self, k)[...] = 0.0
        self.inertia[...] = 0.4 * self.mass * self.radius**2
