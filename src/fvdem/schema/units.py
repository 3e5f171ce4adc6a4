"""The Darcy model's units (seed 2.2.1, eqs. 2.12-2.18) and the conversion of cases.

The seed writes the Darcy model in units of a length ``l0``, a time ``tau``,
a velocity ``U0`` and a pressure ``P0`` fixed by the Peclet and Froude numbers
(seed eqs. 2.14-2.18), with the characteristic length equal to the grain
radius (``a = l0``) and Carman-Kozeny constant ``K``:

* ``kappa0 = a^2 / (9 K)``            (``a^2/45`` for K = 5, seed after eq. 2.11)
* ``U0 = kappa0 rho_p g / mu``         characteristic grain velocity
* ``Fr = U0^2 / (g l0)``               => ``l0 = (81 K^2 mu^2 Fr / (rho_p^2 g))^(1/3)``
  (eq. 2.17: ``(2025 mu^2 Fr / (rho_p^2 g))^(1/3)`` for K = 5)
* ``tau = l0 / U0``
* ``Pe = rho_p l0 g / P0``             => ``P0 = rho_p l0 g / Pe`` (eq. 2.18)

``rho_p`` is the grain material density (the seed's "rho_g"). For the seed's
values (Pe = 2e-4, Fr = 1, mu = 1.8e-5 Pa s, rho_p = 2700 kg/m^3, g = 9.81 m/s^2)
``l0 = 2.0934e-5 m`` and ``P0 = 2.7724e3 Pa`` (tested).

:func:`darcy_raw_to_si` converts a raw case table written in these units
(``[case] units = "darcy"``) to SI once, at load, following the one table
:data:`CONVERSIONS` (key -> dimension, :data:`DIMENSIONS`: unit and factor), which
:func:`file_scale` (the grains' CSV file) and the generated case reference
(:mod:`fvdem.case.reference`, docs/case-reference.md) read too.
"""

from __future__ import annotations

import copy
import math

G_STANDARD = 9.81  # m/s^2, the seed's g

#: What each converted quantity is measured in, in a ``units = "darcy"`` case, and its
#: factor to SI from the scales of :func:`darcy_scales` plus ``m`` (kg, the mass of a grain
#: of the mean diameter). ``direction`` keeps the direction and sets the magnitude g.
DIMENSIONS = {
    "length": ("l0", lambda s: s["l0"]),
    "time": ("tau", lambda s: s["tau"]),
    "rate": ("1/tau", lambda s: 1.0 / s["tau"]),
    "velocity": ("U0 = l0 / tau", lambda s: s["U0"]),
    "flux": ("U0 l0", lambda s: s["U0"] * s["l0"]),
    "pressure": ("P0", lambda s: s["P0"]),
    "stiffness": ("m g / l0", lambda s: s["m"] * G_STANDARD / s["l0"]),
    "damping": ("m g tau / l0", lambda s: s["m"] * G_STANDARD * s["tau"] / s["l0"]),
    "direction": ("a direction (its magnitude becomes g = 9.81 m/s^2)", None),
}

#: THE table of conversions of a ``units = "darcy"`` case (one source for the loader,
#: :func:`darcy_raw_to_si`, :func:`file_scale`, and the generated case reference):
#: dotted key -> dimension of :data:`DIMENSIONS`. Keys of an array of tables
#: (:data:`ARRAY_TABLES`: ``particles.region``, ``output.probe``, ``time.stop``) hold in
#: every table of the array (a stop's ``above`` / ``below`` are in the SI units of its CSV
#: column), ``fluid.boundaries.*`` on every side, ``particles.file.*`` are columns
#: of the grains' CSV file. Keys with a unit that are not here are read in SI.
CONVERSIONS = {
    "domain.size": "length", "domain.origin": "length", "domain.depth": "length",
    "domain.gravity": "direction",
    "particles.diameter": "length",
    "particles.region.box": "length", "particles.region.pitch": "length",
    "particles.region.diameter": "length", "particles.region.velocity": "velocity",
    "particles.insert.box": "length", "particles.insert.diameter": "length",
    "particles.insert.velocity": "velocity", "particles.insert.rate": "rate",
    "particles.insert.start": "time", "particles.insert.end": "time",
    "particles.insert.every": "time",
    "particles.file.x": "length", "particles.file.y": "length",
    "particles.file.radius": "length", "particles.file.vx": "velocity",
    "particles.file.vy": "velocity",
    "contact.stiffness": "stiffness", "contact.wall_stiffness": "stiffness",
    "contact.damping": "damping",
    "contact.walls.stiffness": "stiffness", "contact.walls.damping": "damping",
    **{f"contact.walls.{s}.{k}": d for s in ("left", "right", "bottom", "top")
       for k, d in (("stiffness", "stiffness"), ("damping", "damping"))},
    "contact.tangential_stiffness": "stiffness", "contact.tangential_damping": "damping",
    "contact.youngs_modulus": "pressure", "contact.impact_velocity": "velocity",
    "time.end": "time", "time.dt": "time",
    "output.interval": "time", "output.series_interval": "time",
    "output.checkpoint_interval": "time",
    "output.probe.point": "length", "output.probe.points": "length",
    "output.probe.box": "length", "output.probe.line": "length",
    "output.average.start": "time", "output.average.end": "time",
    "output.average.every": "time",
    "time.stop.window": "time",
    "fluid.darcy.initial_pressure": "pressure",
    "fluid.boundaries.*.pressure": "pressure", "fluid.boundaries.*.velocity": "velocity",
    "fluid.boundaries.*.flux": "flux", "fluid.boundaries.*.span": "length",
    "fluid.boundaries.*.wall_velocity": "velocity",
    "domain.boundaries.*.span": "length",
}

#: the arrays of tables whose keys :data:`CONVERSIONS` names
ARRAY_TABLES = ("particles.region", "particles.insert", "output.probe", "time.stop",
                "output.average")

#: keys that a darcy-units case may not give (P0 follows from Pe, eq. 2.18)
DARCY_CONFLICTS = ("fluid.darcy.background_pressure",)


def factor(key: str, scales: dict) -> float:
    """SI value / darcy-units value of ``key`` of :data:`CONVERSIONS`."""
    return DIMENSIONS[CONVERSIONS[key]][1](scales)


def file_scale(scales: dict | None) -> tuple[float, float]:
    """(length, velocity) factors of the ``particles.file`` columns (1, 1 in an SI case)."""
    if not scales:
        return (1.0, 1.0)
    length = {factor(f"particles.file.{c}", scales) for c in ("x", "y", "radius")}
    velocity = {factor(f"particles.file.{c}", scales) for c in ("vx", "vy")}
    assert len(length) == 1 and len(velocity) == 1, "columns of one kind share a factor"
    return length.pop(), velocity.pop()


def kappa_scale(radius, kozeny=5.0):
    """Carman-Kozeny permeability scale ``kappa0 = a^2 / (9 K)``, m^2 (seed eq. 2.16)."""
    return radius**2 / (9 * kozeny)


def darcy_scales(pe: float, fr: float = 1.0, viscosity: float = 1.8e-5,
                 grain_density: float = 2700.0, g: float = G_STANDARD,
                 kozeny: float = 5.0) -> dict:
    """Characteristic scales of the Darcy model (seed eqs. 2.14-2.18).

    Parameters
    ----------
    pe, fr : Peclet and Froude numbers.
    viscosity : gas viscosity mu, Pa s.
    grain_density : grain material density rho_p, kg/m^3.
    g : gravitational acceleration, m/s^2.
    kozeny : Carman-Kozeny constant K (5 for spheres).

    Returns
    -------
    dict with l0 (m), U0 (m/s), tau (s), P0 (Pa), kappa0 (m^2), pe, fr.
    """
    if not (pe > 0 and fr > 0):
        raise ValueError(f"Pe and Fr must be > 0, got Pe = {pe}, Fr = {fr}")
    l0 = (81.0 * kozeny**2 * viscosity**2 * fr / (grain_density**2 * g)) ** (1.0 / 3.0)
    kappa0 = kappa_scale(l0, kozeny)
    U0 = kappa0 * grain_density * g / viscosity
    return {"l0": l0, "U0": U0, "tau": l0 / U0, "P0": grain_density * l0 * g / pe, "kappa0": kappa0,
                "pe": float(pe), "fr": float(fr)}


def _scale(value, s):
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, (int, float)):
        return float(value) * s
    if isinstance(value, (list, tuple)):
        return [_scale(v, s) for v in value]
    return value  # strings ("auto") and tables are left alone


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _pos(x) -> bool:
    """A finite number > 0 (not a bool, not NaN)."""
    return _num(x) and math.isfinite(x) and x > 0


def _table(raw: dict, dotted: str):
    """The table ``raw[a][b]...`` of a dotted section name, or None."""
    t = raw
    for part in dotted.split("."):
        t = t.get(part) if isinstance(t, dict) else None
    return t


def _direction(v):
    """A gravity vector with its direction kept and the magnitude g (seed units: g = 1)."""
    if isinstance(v, list) and len(v) == 2 and all(map(_num, v)):
        norm = math.hypot(*v)
        return [G_STANDARD * x / norm for x in v] if norm > 0 else [0.0, 0.0]
    return v


def darcy_raw_to_si(raw: dict, file: str, problems: list) -> dict:
    """Convert a raw case table in the seed's Darcy units to SI.

    Parameters
    ----------
    raw : the parsed ``case.toml`` (sections case, domain, particles, contact,
        fluid, time, output); Pe and Fr are read from ``[fluid.darcy]``.
    file : path of the case file, for messages.
    problems : list, receives one line per problem (nothing is raised).

    Returns
    -------
    dict, a new raw table in SI; ``raw`` is not modified. ``[case] units`` is
    kept (the loader knows the case was converted), and the scales are under the
    key ``"__darcy_scales__"`` (the loader pops it and scales ``particles.file``).
    """
    out = copy.deepcopy(raw)
    darcy = (out.get("fluid") or {}).get("darcy") or {}
    pe, fr = darcy.get("pe"), darcy.get("fr", 1.0)
    if not _pos(pe):
        problems.append(f"{file}: units = \"darcy\" needs 'fluid.darcy.pe' (a finite number "
                        f"> 0, dimensionless Peclet number, seed eq. 2.14), got {pe!r}")
        darcy.pop("pe", None)  # one line: not again from the [fluid.darcy] check
        return out
    if not _pos(fr):
        problems.append(f"{file}: 'fluid.darcy.fr' = {fr!r} must be a finite number > 0 "
                        "(dimensionless Froude number, seed eq. 2.15)")
        darcy.pop("fr", None)
        return out
    for key in DARCY_CONFLICTS:
        if _table(out, key.rsplit(".", 1)[0]) and key.rsplit(".", 1)[1] in \
                _table(out, key.rsplit(".", 1)[0]):
            problems.append(f"{file}: '{key}' conflicts with 'fluid.darcy.pe' in darcy units "
                            "(P0 = rho_p l0 g / Pe, eq. 2.18)")
    parts = out.get("particles") or {}
    rho_p = parts.get("density")
    if not _pos(rho_p):
        problems.append(f"{file}: units = \"darcy\" needs 'particles.density' "
                        f"(a finite number > 0, kg/m^3), got {rho_p!r}")
        return out
    sc = darcy_scales(pe, fr, darcy.get("viscosity", 1.8e-5), rho_p, G_STANDARD,
                      darcy.get("kozeny", 5.0))
    d = parts.get("diameter")
    dmean = _scale(d, sc["l0"])
    dmean = (float(dmean) if _num(dmean) else 0.5 * sum(dmean)
             if isinstance(dmean, list) and dmean and all(map(_num, dmean)) else None)
    if dmean is not None:
        sc["m"] = math.pi / 6.0 * dmean**3 * rho_p  # the force unit is m g
    arrays = {}
    for key in ARRAY_TABLES:
        head, name = key.rsplit(".", 1)
        items = (_table(out, head) or {}).get(name) or []
        arrays[key] = [items] if isinstance(items, dict) else items
    bcs = []
    for side, b in ((out.get("fluid") or {}).get("boundaries") or {}).items():
        for k, t in enumerate(b if isinstance(b, list) else [b]):  # a side, or its patches
            if isinstance(t, dict) and any(isinstance(t.get(q), dict)
                                           for q in ("velocity", "flux")):
                problems.append(f"{file}: 'fluid.boundaries.{side}"
                                f"{f'[{k}]' if isinstance(b, list) else ''}': a velocity or "
                                "flux that varies in time (table or sinusoid) is read in SI "
                                "only: write this case with units = \"SI\"")
            bcs.append(t)
    grain_patches = [t for b in ((out.get("domain") or {}).get("boundaries") or {}).values()
                     if isinstance(b, list) for t in b if isinstance(t, dict)]
    for key, dim in CONVERSIONS.items():
        sec, name = key.rsplit(".", 1)
        if sec == "particles.file" or (dim in ("stiffness", "damping") and "m" not in sc):
            continue  # the loader scales the file (file_scale); no mass, no force unit
        tables = (arrays[sec] if sec in arrays else
                  [b for b in bcs if isinstance(b, dict)] if sec == "fluid.boundaries.*" else
                  grain_patches if sec == "domain.boundaries.*" else [_table(out, sec)])
        for t in tables:
            if not isinstance(t, dict) or name not in t:
                continue
            if dim == "direction":
                t[name] = _direction(t[name])
            elif isinstance(t[name], dict) and name == "diameter":  # a size distribution
                t[name] = scale_spec(t[name], DIMENSIONS[dim][1](sc))
            else:
                t[name] = _scale(t[name], DIMENSIONS[dim][1](sc))
    dom = out.setdefault("domain", {})
    if "depth" not in dom and dmean is not None:
        dom["depth"] = 2.0 * dmean / 3.0  # D = 4a/3: SI force == seed eq. 2.13 (docs/darcy.md)
    # the loader scales a particles.file (CSV) with these and then drops the key
    out["__darcy_scales__"] = sc
    return out


def report_lines(sc: dict) -> list[str]:
    """``fvdem check`` lines: l0, P0, U0, tau, Pe, Fr."""
    return [(f"darcy scales: l0 = {sc['l0']:.4e} m, P0 = {sc['P0']:.4e} Pa, "
            f"U0 = {sc['U0']:.4e} m/s, tau = {sc['tau']:.4e} s, Pe = {sc['pe']:.4g}, "
            f"Fr = {sc['fr']:.4g}")]


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def scale_spec(spec, s):
    """A size distribution ``spec`` (a diameter, [min, max] or a table: normal, lognormal,
    bounds, sizes in m) with its lengths multiplied by ``s`` (the darcy units' l0)."""
    if _number(spec):
        return float(spec) * s
    if isinstance(spec, list):
        return [float(v) * s if _number(v) else v for v in spec]
    if isinstance(spec, dict):
        return {k: ([float(v) * s if _number(v) else v for v in val]
                    if k in ("normal", "lognormal", "bounds", "sizes") and isinstance(val, list)
                    else val) for k, val in spec.items()}
    return spec
