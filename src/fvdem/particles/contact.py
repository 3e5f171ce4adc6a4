"""Linear spring-dashpot contact: damping, restitution and contact time.

For two grains of reduced mass m* = m_i m_j / (m_i + m_j) in head-on contact the
overlap obeys m* delta'' + eta delta' + k delta = 0 (seed eqs. 2.1-2.2). With

    omega_0 = sqrt(k / m*),   zeta = eta / (2 sqrt(k m*)),   omega_d = omega_0 sqrt(1 - zeta^2)

the contact lasts t_c = pi / omega_d and the coefficient of restitution is
e = exp(-pi zeta / sqrt(1 - zeta^2)). A wall has infinite mass, so m* = m.

Optional friction (docs/dem.md section 12): a Cundall-Strack tangential spring k_t
with a dashpot eta_t, truncated at the Coulomb limit mu F_n, and a rolling-resistance
spring (EPSD2). For spheres (I = 2/5 m r^2) a contact's tangential motion has the
effective mass m_t = (2/7) m*, so k_t = (2/7) k gives it the normal frequency, and
eta_t = (2/7) eta the normal damping ratio.
"""

from __future__ import annotations

import math

import numpy as np


def zeta_from_restitution(e: float) -> float:
    """Damping ratio zeta giving restitution ``e`` in (0, 1]."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e}")
    if e == 1.0:
        return 0.0
    le = math.log(e)
    return -le / math.sqrt(math.pi**2 + le**2)


def restitution(zeta: float) -> float:
    """Restitution implied by damping ratio ``zeta`` (0 when overdamped, zeta >= 1)."""
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))


def damping_ratio(k: float, eta: float, m_eff: float) -> float:
    """zeta = eta / (2 sqrt(k m*))."""
    return eta / (2.0 * math.sqrt(k * m_eff))


def contact_time(k: float, m_eff: float, zeta: float) -> float:
    """Contact duration t_c = pi / omega_d, s (pi / omega_0 if overdamped)."""
    w0 = math.sqrt(k / m_eff)
    wd = w0 * math.sqrt(max(1.0 - zeta**2, 0.0))
    return math.pi / (wd if wd > 0 else w0)


class ContactLaw:
    """Resolved contact parameters of a case.

    Parameters
    ----------
    stiffness : float, k, N/m
    damping : float or None, eta, kg/s
    restitution : float or None, e (then eta_ij = 2 zeta(e) sqrt(k m*_ij) per pair)
    mode : "relative" (seed eq. 2.2) or "normal"
    wall_stiffness : float or None, N/m (default: stiffness)
    friction : float, Coulomb coefficient mu (0: frictionless, no rotation)
    tangential_stiffness : float or None, k_t, N/m (default: ratio x stiffness)
    tangential_stiffness_ratio : float or None, k_t / k (default 2/7)
    tangential_damping : float or None, eta_t, kg/s (the same for every pair)
    tangential_damping_ratio : float or None, eta_t / eta_ij (default
        sqrt((2/7) k_t / k): the normal damping ratio, 2/7 for the default k_t)
    rolling_friction : float, mu_r: rolling torque limit mu_r R* F_n (0: none)
    walls : None (every spring wall: k_w = ``wall_stiffness``, the grains' damping and
        friction) or the per-side materials of :func:`fvdem.particles.walls.wall_materials`
        (arrays in the order left, right, bottom, top: ``stiffness``, ``eta``, ``c_zeta``,
        ``restitution``, ``friction``); hertz walls take the grains' E* and their own
        restitution (Tsuji's alpha) and friction
    model : "hooke" (the linear spring above) or "hertz" (Hertz-Mindlin,
        :mod:`fvdem.particles.hertz`: then ``youngs_modulus`` E (Pa), ``poisson_ratio`` nu,
        ``restitution`` (Tsuji's damping) and ``impact_velocity`` (m/s, for t_c) are used,
        and ``stiffness`` is not; damping acts on the normal velocity)

    Spring walls use k_t,w = k_w k_t / k and the same damping rules.
    """

    def __init__(self, stiffness, damping=None, restitution=None, mode="relative",
                 wall_stiffness=None, friction=0.0, tangential_stiffness=None,
                 tangential_stiffness_ratio=None, tangential_damping=None,
                 tangential_damping_ratio=None, rolling_friction=0.0, model="hooke",
                 youngs_modulus=None, poisson_ratio=None, impact_velocity=1.0, walls=None):
        self.model = model
        self.hertz = model == "hertz"
        self.estar = self.g8 = 0.0
        self.impact_velocity = float(impact_velocity)
        self.e = 1.0 if restitution is None else float(restitution)
        if self.hertz:
            from fvdem.particles import hertz as H
            E, nu = float(youngs_modulus), float(poisson_ratio)
            self.youngs, self.nu = E, nu
            self.estar, self.g8 = H.effective_modulus(E, nu), H.effective_shear8(E, nu)
            stiffness = wall_stiffness = 1.0  # not used: the stiffness follows the overlap
            mode = "normal"
            # Mindlin's k_t / k_n = 8 G* / (2 E*) = 2 (1 - nu) / (2 - nu)
            tangential_stiffness_ratio = 2.0 * (1.0 - nu) / (2.0 - nu)
            tangential_stiffness = None
        self.k = float(stiffness)
        self.kw = float(wall_stiffness if wall_stiffness is not None else stiffness)
        self.mode = mode
        self.mode_code = 0 if mode == "relative" else 1
        if self.hertz:
            from fvdem.particles import hertz as H
            self.eta = 0.0
            self.c_zeta = H.alpha_from_restitution(self.e)
        elif restitution is not None:
            self.eta = 0.0
            self.c_zeta = 2.0 * zeta_from_restitution(restitution)
        else:
            self.eta = float(damping or 0.0)
            self.c_zeta = 0.0
        self.mu = float(friction or 0.0)
        self.mu_roll = float(rolling_friction or 0.0)
        if tangential_stiffness is not None:
            self.kt_ratio = float(tangential_stiffness) / self.k
        else:
            self.kt_ratio = float(KT_RATIO if tangential_stiffness_ratio is None
                                  else tangential_stiffness_ratio)
        self.kt = self.kt_ratio * self.k
        self.ktw = self.kt_ratio * self.kw
        # eta_t = eta_t_abs + eta_t_ratio * eta_ij (one of the two is zero)
        if tangential_damping is not None:
            self.eta_t_abs, self.eta_t_ratio = float(tangential_damping), 0.0
        else:
            self.eta_t_abs = 0.0
            self.eta_t_ratio = float(math.sqrt(KT_RATIO * self.kt_ratio)
                                     if tangential_damping_ratio is None
                                     else tangential_damping_ratio)
        self._wall_materials(walls)

    def _wall_materials(self, walls):
        """Per-side wall arrays (left, right, bottom, top): k_w (N/m), eta_w (kg/s), c_zeta_w
        (eta_w + c_zeta_w sqrt(k_w m)), mu_w; the grains' values where ``walls`` is None."""
        self.wall_k = np.full(4, self.kw)
        self.wall_eta = np.full(4, self.eta)
        self.wall_cz = np.full(4, self.c_zeta)
        self.wall_mu = np.full(4, self.mu)
        if walls is None:
            return
        self.wall_mu[:] = walls["friction"]
        if self.hertz:  # the grains' E*; Tsuji's alpha of each wall's restitution
            from fvdem.particles import hertz as H
            e = np.where(np.isfinite(walls["restitution"]), walls["restitution"], self.e)
            self.wall_cz[:] = [H.alpha_from_restitution(float(x)) for x in e]
            self.wall_eta[:] = 0.0
            return
        self.wall_k[:] = walls["stiffness"]
        self.wall_eta[:] = walls["eta"]
        self.wall_cz[:] = walls["c_zeta"]
        self.kw = float(self.wall_k.max())
        self.ktw = self.kt_ratio * self.kw

    @property
    def uniform_walls(self) -> bool:
        """True when every side has the grains' damping and friction and one stiffness."""
        return bool(np.all(self.wall_k == self.kw) and np.all(self.wall_eta == self.eta)
                    and np.all(self.wall_cz == self.c_zeta) and np.all(self.wall_mu == self.mu))

    @property
    def frictional(self) -> bool:
        """True when contacts between grains carry tangential springs and grains rotate
        (a wall's own friction also turns the grains: ``DEMEngine`` looks at its sides)."""
        return self.mu > 0.0

    @property
    def general(self) -> bool:
        """True when the engine needs the general contact kernels (friction or Hertz); the
        frictionless hooke law keeps its fast path."""
        return self.frictional or self.hertz

    def rows(self):
        """The packed parameters of the contact kernels: the pairs' row (NPARAM,) and one
        row per wall side (4, NWALL), index names in :mod:`fvdem.particles.submodels.kernels`
        (each side's material: k_w, k_t,w = (k_t / k) k_w, its damping law and mu_w)."""
        from fvdem.particles.submodels import kernels as SK
        code = SK.HERTZ if self.hertz else SK.HOOKE
        pair = np.array([code, self.k, self.kt, self.eta_t_abs, self.eta_t_ratio, self.mu,
                         self.mu_roll, self.estar, self.g8], dtype=np.float64)
        wall = np.zeros((4, SK.NWALL))
        wall[:, : SK.NPARAM] = pair
        wall[:, SK.CK], wall[:, SK.CKT] = self.wall_k, self.kt_ratio * self.wall_k
        wall[:, SK.WETA], wall[:, SK.WCZ] = self.wall_eta, self.wall_cz
        wall[:, SK.CMU] = self.wall_mu
        return pair, wall

    def wall_rows(self):
        """(4, 3) [k_w (N/m), eta_w (kg/s), c_zeta_w] per side, for the frictionless kernel."""
        return np.column_stack((self.wall_k, self.wall_eta, self.wall_cz))

    @classmethod
    def from_section(cls, c) -> ContactLaw:
        """The law of a case's ``[contact]`` section (:class:`fvdem.case.sections.Contact`)."""
        walls = getattr(c, "walls", None)  # [contact.walls]: per-side materials
        kw = c.wall_stiffness if getattr(walls, "stiffness", None) is None else walls.stiffness
        return cls(c.stiffness, c.damping, c.restitution, c.damping_mode, kw,
                   c.friction, c.tangential_stiffness, c.tangential_stiffness_ratio,
                   c.tangential_damping, c.tangential_damping_ratio, c.rolling_friction,
                   c.model, c.youngs_modulus, c.poisson_ratio, c.impact_velocity,
                   walls=None if walls is None else wall_materials(c))

    def pair_zeta(self, m_eff: float, k: float | None = None, eta=None, c_zeta=None) -> float:
        """Damping ratio of a pair of reduced mass ``m_eff`` (a wall: its k, eta, c_zeta)."""
        k = self.k if k is None else k
        eta = self.eta if eta is None else eta
        c_zeta = self.c_zeta if c_zeta is None else c_zeta
        return damping_ratio(k, eta + c_zeta * math.sqrt(k * m_eff), m_eff)

    def critical(self, m_min: float, r_min: float | None = None) -> dict:
        """Contact time, zeta and restitution of the stiffest, lightest pair.

        Hertz (``r_min``, the lightest grain's radius, m, needed): the duration of a
        head-on impact at ``impact_velocity`` of the lightest pair (m* = m_min / 2,
        R* = r_min / 2; a grain on a wall lasts longer); ``k`` is then the tangent
        stiffness 2 E* sqrt(R* delta_m) at that impact's largest overlap.

        The lightest grain-grain pair has m* = m_min / 2 and the shortest contact
        time; a grain on a spring wall has m* = m_min. With friction, a stuck contact
        oscillates tangentially with k_t and m_t = (2/7) m*: its half period
        pi sqrt(m_t / k_t) is the contact time when it is the shorter one
        (k_t / k > 2/7; then ``best["tangential"]`` is True).
        """
        if self.hertz:
            return self._critical_hertz(m_min, r_min)
        cands = [(self.k, m_min / 2.0, self.eta, self.c_zeta)]
        cands += [(float(k), m_min, float(e), float(c))  # each wall side, m* = m
                  for k, e, c in zip(self.wall_k, self.wall_eta, self.wall_cz)]
        best = None
        for k, m, eta, cz in cands:
            z = self.pair_zeta(m, k, eta, cz)
            tc = contact_time(k, m, z)
            if best is None or tc < best["t_c"]:
                best = dict(t_c=tc, zeta=z, restitution=restitution(z), m_eff=m, k=k)
        best["tangential"] = False
        if self.frictional and self.kt_ratio > KT_RATIO:
            tct = math.pi * math.sqrt(KT_RATIO * best["m_eff"] / (self.kt_ratio * best["k"]))
            if tct < best["t_c"]:
                best.update(t_c=tct, tangential=True)
        return best


    def _critical_hertz(self, m_min, r_min):
        from fvdem.particles import hertz as H
        m, r, v = m_min / 2.0, r_min / 2.0, self.impact_velocity
        tc = H.contact_time(m, self.estar, r, v, self.c_zeta)
        dm = H.elastic_peak(m, self.estar, r, v)[0]
        return dict(t_c=tc, zeta=zeta_from_restitution(self.e), restitution=self.e, m_eff=m,
                    k=2.0 * self.estar * math.sqrt(r * dm), tangential=False, hertz=True,
                    t_c_elastic=H.elastic_time(m, self.estar, r, v), impact_velocity=v)


#: the wall sides in the order of the kernels' wall rows, and a wall table's material keys
SIDES = ("left", "right", "bottom", "top")
MATERIAL_KEYS = ("stiffness", "restitution", "damping", "friction")


def _given(walls, side):
    """The keys given for ``side``: the side's table over [contact.walls]."""
    out = {k: getattr(walls, k) for k in MATERIAL_KEYS if getattr(walls, k) is not None}
    table = getattr(walls, side)
    for k in MATERIAL_KEYS:
        v = getattr(table, k)
        if v is not None:
            if k in ("restitution", "damping"):  # the side's dashpot replaces the common one
                out.pop("restitution", None)
                out.pop("damping", None)
            out[k] = v
    return out


def wall_materials(contact) -> dict:
    """Per-side material arrays (:data:`SIDES` order) of a ``[contact]`` section."""
    walls = contact.walls
    k0 = contact.wall_stiffness if contact.wall_stiffness is not None else contact.stiffness
    k0 = np.nan if k0 is None else k0  # hertz: the stiffness follows the overlap
    out = {k: np.zeros(4) for k in ("stiffness", "eta", "c_zeta", "friction")}
    out["restitution"] = np.full(4, np.nan)  # NaN: given by a damping (depends on the mass)
    for i, side in enumerate(SIDES):
        g = _given(walls, side)
        out["stiffness"][i] = g.get("stiffness", k0)
        out["friction"][i] = g.get("friction", contact.friction)
        e = g.get("restitution", None if "damping" in g else contact.restitution)
        if e is not None:
            out["c_zeta"][i] = 2.0 * zeta_from_restitution(e)
            out["restitution"][i] = e
        else:
            out["eta"][i] = g.get("damping", contact.damping or 0.0)
    return out


#: k_t / k of the default tangential spring: the tangential oscillation of a stuck contact
#: between spheres (effective mass (2/7) m*) then has the normal frequency
KT_RATIO = 2.0 / 7.0


def _missing_stiffness(file):
    return (f"{file}: missing required key 'contact.stiffness' (a number, N/m): Spring "
            "constant k (eq. 2.1), for 'contact.model' = \"hooke\"")


def missing_keys(data, file: str, problems: list) -> None:
    """The required keys of the model a ``[contact]`` table that failed to load names."""
    if isinstance(data, dict) and data.get("model", "hooke") != "hertz" \
            and "stiffness" not in data:
        problems.append(_missing_stiffness(file))


def check_section(c, integrator: str, file: str, problems: list) -> None:
    """Cross-key checks of ``[contact]`` model and friction keys; one line per problem."""
    mu, mur = c.friction, c.rolling_friction
    if c.model == "hertz":
        for key, unit in (("youngs_modulus", "Pa"), ("poisson_ratio", "0 <= nu < 0.5")):
            if getattr(c, key) is None:
                problems.append(f"{file}: 'contact.model' = \"hertz\" needs "
                                f"'contact.{key}' ({unit})")
        for key in ("stiffness", "wall_stiffness", "damping", "tangential_stiffness",
                    "tangential_stiffness_ratio"):
            if getattr(c, key) is not None:
                problems.append(f"{file}: 'contact.{key}' applies to 'contact.model' = "
                                "\"hooke\"; model = \"hertz\" takes its stiffness from "
                                "'contact.youngs_modulus' (Pa) and 'contact.poisson_ratio', "
                                "its damping from 'contact.restitution'")
        if integrator != "verlet":
            problems.append(f"{file}: 'contact.model' = \"hertz\" needs 'time.integrator' = "
                            "\"verlet\" (the seed's scheme is kept for the seed's model)")
    elif c.stiffness is None:
        problems.append(_missing_stiffness(file))
    for key in ("youngs_modulus", "poisson_ratio"):
        if c.model == "hooke" and getattr(c, key) is not None:
            problems.append(f"{file}: 'contact.{key}' applies to 'contact.model' = \"hertz\" "
                            "(the hooke model takes 'contact.stiffness', N/m)")
    if c.tangential_stiffness is not None and c.tangential_stiffness_ratio is not None:
        problems.append(f"{file}: give either 'contact.tangential_stiffness' (N/m) or "
                        "'contact.tangential_stiffness_ratio' (k_t / k), not both")
    if c.tangential_damping is not None and c.tangential_damping_ratio is not None:
        problems.append(f"{file}: give either 'contact.tangential_damping' (kg/s) or "
                        "'contact.tangential_damping_ratio' (eta_t / eta), not both")
    if mur > 0.0 and mu == 0.0:
        problems.append(f"{file}: 'contact.rolling_friction' = {mur:g} needs "
                        "'contact.friction' > 0 (frictionless grains do not rotate)")
    if mu > 0.0 and c.damping_mode == "relative" and c.model == "hooke":
        problems.append(f"{file}: 'contact.friction' = {mu:g} needs 'contact.damping_mode' = "
                        "\"normal\" (the \"relative\" dashpot of seed eq. 2.2 also damps the "
                        "tangential motion of the centres, the seed's stand-in for friction; "
                        "with friction the tangential dashpot is 'contact.tangential_damping')")
    if mu > 0.0 and integrator != "verlet":
        problems.append(f"{file}: 'contact.friction' = {mu:g} needs 'time.integrator' = "
                        "\"verlet\" (the seed's scheme is kept for the frictionless seed model)")
