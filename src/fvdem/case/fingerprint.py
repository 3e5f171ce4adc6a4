"""The physics fingerprint of a case: what a resumed run must share with its checkpoint.

:func:`physics_fingerprint` flattens the resolved case (SI units, every default
explicit, ``dt = "auto"`` already resolved to seconds) to dotted keys and keeps
every key that changes what the run computes from its state: ``domain.*`` (size,
origin, depth, gravity, grain boundaries), ``particles.diameter`` and ``density``,
``contact.*``, ``fluid.*`` (model, cells, void mapping, gas boundaries, the model's
section, not another model's section the case also holds for ``fvdem compare``),
``time.dt``, ``time.fluid_every``, ``time.integrator``, and any key added to those
sections later (a new key counts as physics until listed below). Three
derived keys describe the grains: ``particles.count``, ``particles.free`` and
``particles.radii_sha256`` (SHA-256 of the radii and fixed flags); for a gas side with an
inflow table, ``fluid.boundaries.<side>.tables`` holds the file name and SHA-256 of its
rows (an edited table changes the physics as an edited constant does).

Left out, because a resumed run continues the same computation without them:

* ``case.seed``: it sets the initial fills and the random generator's starting
  state; both are in the checkpoint (the grains, and ``meta["rng"]``, the
  reinsertion generator's state), so the seed is never read again;
* ``case.title``, ``case.description``, ``case.units`` (values are SI here);
* ``time.end`` (extending a run is what ``--resume --set time.end=...`` is for),
  ``time.stop`` (stop conditions), ``time.check_every`` and ``time.max_overlap``
  (blow-up detection only), ``time.steps_per_contact`` (only through ``time.dt``,
  which is kept);
* ``[output]`` (what is written and when);
* ``particles.file``, ``particles.region``, ``particles.max_initial_overlap``: they
  build the initial grains only (the grains themselves are in the checkpoint and in
  the derived keys above).

:func:`fingerprint_changes` names each key that differs, with both values and the
unit. It compares the linear solver a gas model uses, not the size threshold of
``solver = "auto"`` (``fluid.darcy.direct_below``, ``fluid.simple.direct_below``): a new
default threshold (12000 -> 25000 Darcy cells, 2026-12-15) changes nothing on a mesh
whose solver stays the same, and it would otherwise refuse every older checkpoint.
A key added to the physics after a checkpoint was written (:data:`ADDED_KEYS`) is read
as its default where the checkpoint lacks it: the older run computed with that default.
docs/reliability.md lists the same rules.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

__all__ = ["EXCLUDED", "as_json", "fingerprint_changes", "physics_fingerprint"]

EXCLUDED = ("case", "output", "time.end", "time.stop", "time.check_every", "time.max_overlap",
            "time.steps_per_contact", "particles.file", "particles.region",
            "particles.max_initial_overlap")
_ABSENT = object()

#: physics keys added later, with the value every older run computed with
ADDED_KEYS = {"fluid.simple.viscous": False, "fluid.simple.convection": "upwind"}
#: the key (under ``fluid.boundaries.<side>``) of the inflow tables' contents; a checkpoint
#: written before it was recorded (2026-12-25) lacks it, and its tables are not compared
TABLES = "tables"


def _excluded(key: str) -> bool:
    return any(key == e or key.startswith(e + ".") for e in EXCLUDED)


def _flat(tree: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def as_json(value):
    """The value as it reads back from JSON (tuples -> lists, numpy -> Python)."""
    return json.loads(json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist")
                                 else str(o)))


def physics_fingerprint(case) -> dict[str, object]:
    """Every key of ``case`` that changes the physics, flat dotted names, SI values.

    Parameters
    ----------
    case : fvdem.case.Case
        A loaded case (its ``resolved()`` table and ``initial`` grains are used).

    Returns
    -------
    dict of str -> number, str, bool or list
        JSON-able; store it in a checkpoint's ``meta["physics"]`` and compare it on
        resume with :func:`fingerprint_changes`.
    """
    resolved = case.resolved()
    model = resolved.get("fluid", {}).get("model")
    for name in [k for k, v in resolved.get("fluid", {}).items() if isinstance(v, dict)]:
        if name not in (model, "boundaries"):  # another model's section (fvdem compare)
            del resolved["fluid"][name]
    fp = {k: v for k, v in _flat(resolved).items() if not _excluded(k)}
    init = getattr(case, "initial", None) or {}
    radius = np.ascontiguousarray(init.get("radius", np.zeros(0)), dtype=np.float64)
    fixed = np.ascontiguousarray(init.get("fixed", np.zeros(radius.size, bool)), dtype=bool)
    fp["particles.count"] = int(radius.size)
    fp["particles.free"] = int((~fixed).sum())
    fp["particles.radii_sha256"] = hashlib.sha256(radius.tobytes() + fixed.tobytes()).hexdigest()
    fp.update(_table_contents(case))
    return dict(sorted(as_json(fp).items()))


def _table_contents(case) -> dict:
    """``fluid.boundaries.<side>.tables``: for a side whose gas value (or a patch's) is an
    inflow table, the file name and SHA-256 of the rows read (the resolved case names the
    file only, so an edited table would resume silently)."""
    from fvdem.case.schedule import Schedule
    out = {}
    if getattr(case.fluid, "model", "none") == "none":
        return out
    for side, spec in (getattr(case.fluid, "boundaries", None) or {}).items():
        tables = []
        for p in getattr(spec, "patches", ()):
            v = p.value
            if isinstance(v, Schedule) and v.sine_args is None:
                rows = np.ascontiguousarray(np.column_stack([v.times, v.values]), np.float64)
                digest = hashlib.sha256(rows.tobytes()).hexdigest()[:16]
                tables.append(f"{v.source} sha256 {digest}")
        if tables:
            out[f"fluid.boundaries.{side}.{TABLES}"] = tables[0] if len(tables) == 1 else tables
    return out


def _units() -> dict[str, str]:
    from fvdem.schema.keys import describe_section
    from fvdem.models.base import get_model, model_names
    from fvdem.case.sections import SECTIONS
    units = {}
    for name, cls in SECTIONS.items():
        units.update({r["key"]: r["unit"] for r in describe_section(cls, name)})
    for m in model_names():
        units.update({r["key"]: r["unit"]
                      for r in describe_section(get_model(m).Options, f"fluid.{m}")})
    return units


#: the gas models' solver keys whose ``"auto"`` the ``direct_below`` threshold resolves
_AUTO_SOLVERS = {"darcy": "solver", "simple": "pressure_solver"}


def _solvers_resolved(fp: dict) -> dict:
    """``fp`` with each ``solver = "auto"`` replaced by the method it picks on the
    case's mesh ("direct" below ``direct_below`` cells, else "amg") and the
    ``direct_below`` keys dropped: what the run computes with."""
    fp = dict(fp)
    cells = fp.get("fluid.cells")
    for model, key in _AUTO_SOLVERS.items():
        below = fp.pop(f"fluid.{model}.direct_below", None)
        name = f"fluid.{model}.{key}"
        if below is not None and fp.get(name) == "auto" and cells:
            fp[name] = "direct" if int(np.prod(cells)) < below else "amg"
    return fp


def fingerprint_changes(old: dict, new: dict) -> list[str]:
    """One line per key whose value differs between two fingerprints.

    Parameters
    ----------
    old : dict
        The fingerprint stored in the checkpoint (``meta["physics"]``).
    new : dict
        :func:`physics_fingerprint` of the case as it is now.

    Returns
    -------
    list of str
        ``"domain.gravity: [0.0, -9.81] -> [0.0, 9.81] m/s^2"``, sorted by key; a key
        present on one side only shows ``(absent)`` on the other. Empty when the
        physics is the same (values compared exactly, as JSON reads them back; the
        gas solvers as resolved on the mesh, :func:`_solvers_resolved`).
    """
    old, new = (_solvers_resolved(as_json(f or {})) for f in (old, new))
    for key, default in ADDED_KEYS.items():
        if key not in old and key in new and any(k.startswith(key.rsplit(".", 1)[0] + ".")
                                                 for k in old):
            old[key] = default
    if old and not any(k.endswith("." + TABLES) for k in old):  # older than the record
        new = {k: v for k, v in new.items() if not k.endswith("." + TABLES)}
    changed = sorted(k for k in set(old) | set(new) if old.get(k, _ABSENT) != new.get(k, _ABSENT))
    units = _units() if changed else {}
    def text(v):
        return "(absent)" if v is _ABSENT else repr(v)

    lines = []
    for k in changed:
        unit = units.get(k, "")
        lines.append(f"{k}: {text(old.get(k, _ABSENT))} -> {text(new.get(k, _ABSENT))}"
                     + (f" {unit}" if unit else ""))
    return lines
