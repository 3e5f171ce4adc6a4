"""One parser for the boundary sides of a case: the gas's and the grains' (DESIGN.md "Boundaries").

A side is one value, or a list of patches that exactly covers it::

    [fluid.boundaries]
    bottom = [{ span = [0.0, 0.045], kind = "closed" },
              { span = [0.045, 0.055], velocity = [0.0, 20.0] },
              { span = [0.055, 0.1], kind = "closed" }]
    top = { pressure = 0.0 }

``span = [s0, s1]`` is in m along the side, in the case's coordinates (x along the
bottom and top, y along the left and right sides, from ``domain.origin``). Spans are
given in order and meet end to end, from the side's start to its end. A value with no
number of its own is ``kind = "..."`` in a patch and the bare string on a whole side.

Gas values (:data:`GAS_KINDS`): ``"closed"`` (no normal flow; free slip for a viscous
gas), ``"no-slip"``, ``{wall_velocity = [u, v]}`` (a moving wall, normal component 0),
``{velocity = [u, v]}`` (superficial, m/s), ``{flux = q}`` (m^2/s into the domain
through the patch, spread evenly over its faces), ``{pressure = P}`` (Pa), ``"outflow"``
(zero normal gradient of the velocity, SIMPLE only) and ``"periodic"`` (whole sides, both
opposite sides). A velocity or flux may vary in time (:mod:`fvdem.case.schedule`).
Grain values (:data:`GRAIN_KINDS`): ``"wall"``, ``"reflect"``, ``"periodic"``,
``"reinsert"``, ``"grains"``, ``"outlet"``.

The gas mesh's faces are given to the patches by :func:`fvdem.grid.operators.faces.face_patches`
(a face belongs to the patch that holds its centre); a patch that holds no face centre
is refused here. Each problem is one line naming the file, the key, the patch index, the
allowed values and units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fvdem.grid.operators.faces import face_patches
from fvdem.case.schedule import Schedule, parse_schedule

__all__ = ["GAS_KINDS", "GRAIN_KINDS", "SIDES", "Patch", "SideSpec", "parse_side",
           "side_extent"]

SIDES = ("left", "right", "bottom", "top")
#: gas values: the bare strings, then the tables by their key
GAS_WORDS = ("closed", "no-slip", "outflow", "periodic")
GAS_TABLES = ("wall_velocity", "velocity", "flux", "pressure")
GAS_KINDS = GAS_WORDS + GAS_TABLES
GRAIN_KINDS = ("wall", "reflect", "periodic", "reinsert", "grains", "outlet")
WHOLE_SIDE_ONLY = ("periodic", "reinsert", "grains")
_UNITS = {"wall_velocity": "[u, v] m/s", "velocity": "[u, v] m/s", "flux": "m^2/s",
          "pressure": "Pa"}
GAS_ALLOWED = ('"closed", "no-slip", "outflow", "periodic", {wall_velocity = [u, v] m/s}, '
               '{velocity = [u, v] m/s}, {flux = m^2/s}, {pressure = Pa}; a velocity or flux '
               'may be {table = "file.csv"} or {mean, amplitude, frequency}')
GRAIN_ALLOWED = ", ".join(f'"{k}"' for k in GRAIN_KINDS)


@dataclass(frozen=True)
class Patch:
    """One patch of a side: ``span`` (s0, s1) in m along the side, ``kind`` and ``value``
    (Pa, m^2/s, (u, v) m/s, a :class:`fvdem.case.schedule.Schedule`, or None)."""

    span: tuple
    kind: str
    value: object = None

    def at(self, t):
        """The value at time ``t`` (s): a schedule evaluated, else the constant."""
        return self.value(t) if isinstance(self.value, Schedule) else self.value


@dataclass(frozen=True)
class SideSpec:
    """A side of the domain as patches (one patch spanning the whole side for one value).

    ``kind`` and ``value`` are the single patch's for a whole-side value (what the code
    written for one value per side reads) and ``"patches"`` / None for several.
    """

    side: str
    patches: tuple
    whole: bool = True   # given as one value (not a list)

    @property
    def kind(self) -> str:
        return self.patches[0].kind if len(self.patches) == 1 else "patches"

    @property
    def value(self):
        return self.patches[0].value if len(self.patches) == 1 else None

    @property
    def kinds(self) -> set:
        return {p.kind for p in self.patches}

    @property
    def varying(self) -> bool:
        """Whether a patch's value changes in time."""
        return any(isinstance(p.value, Schedule) for p in self.patches)

    def to_toml(self):
        """The value as a case file gives it (case.resolved.toml)."""
        def one(p, span):
            v = p.value.to_toml() if isinstance(p.value, Schedule) else (
                list(p.value) if isinstance(p.value, tuple) else p.value)
            body = {"kind": p.kind} if v is None else {p.kind: v}
            if not span:
                return p.kind if v is None else body
            return {"span": list(p.span), **body}
        if self.whole:
            return one(self.patches[0], False)
        return [one(p, True) for p in self.patches]

    def describe(self) -> str:
        """One line for ``fvdem check``: each patch's span and value."""
        def val(p):
            if isinstance(p.value, Schedule):
                return f"{p.kind} {p.value.describe()}"
            if p.value is None:
                return p.kind
            v = p.value
            v = f"[{v[0]:g}, {v[1]:g}]" if isinstance(v, tuple) else f"{v:g}"
            return f"{p.kind} {v} {_UNITS[p.kind].split(' ')[-1]}"
        if self.whole:
            return val(self.patches[0])
        return "; ".join(f"[{p.span[0]:g}, {p.span[1]:g}] m {val(p)}" for p in self.patches)


def side_extent(domain, side):
    """``(start, end)`` of ``side`` along it, m, in the case's coordinates."""
    x0, y0 = (domain.origin or (0.0, 0.0))
    lx, ly = domain.size
    return (float(y0), float(y0 + ly)) if side in ("left", "right") else (float(x0),
                                                                           float(x0 + lx))


def _number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _pair(x):
    return isinstance(x, (list, tuple)) and len(x) == 2 and all(_number(v) for v in x)


def parse_side(raw, side, where, file, extent, gas, problems, faces=None, cdir=None):
    """Parse one side; one line per problem appended to ``problems``.

    Parameters
    ----------
    raw : the TOML value of the side (a string, a table, or a list of patch tables).
    side : one of :data:`SIDES`.  where : dotted key, e.g. ``"fluid.boundaries.bottom"``.
    file : the case file (for messages).  extent : (start, end) m along the side.
    gas : True for ``[fluid.boundaries]``, False for ``domain.boundaries``.
    faces : (number of gas faces along the side) or None: patches must hold a face.
    cdir : the case directory (schedule tables are read relative to it).

    Returns
    -------
    :class:`SideSpec`, or None after a problem.
    """
    n0 = len(problems)
    if isinstance(raw, list):
        patches = tuple(_patch(p, k, side, where, file, gas, problems, cdir)
                        for k, p in enumerate(raw))
        if len(problems) > n0:
            return None
        if not patches:
            problems.append(f"{file}: '{where}' = [] holds no patch: give one value or a list "
                            "of { span = [s0, s1], ... } covering the side")
            return None
        _check_cover(patches, where, file, extent, problems)
        if len(problems) == n0 and faces:
            _check_faces(patches, where, file, extent, faces, problems)
        if len(problems) > n0:
            return None
        _check_wall_velocity(patches, side, where, file, problems)
        for k, p in enumerate(patches):
            if p.kind in WHOLE_SIDE_ONLY:
                problems.append(f"{file}: '{where}[{k}]' = \"{p.kind}\" is only allowed on a "
                                f"whole side ({where} = \"{p.kind}\"), not on a patch")
        return None if len(problems) > n0 else SideSpec(side, patches, whole=False)
    p = _value(raw, extent, where, file, gas, problems, cdir)
    if p is not None:
        _check_wall_velocity((p,), side, where, file, problems, patch=False)
    return None if len(problems) > n0 or p is None else SideSpec(side, (p,), whole=True)


def _check_wall_velocity(patches, side, where, file, problems, patch=True):
    """A moving wall moves along itself: the normal component of wall_velocity is 0."""
    k = 0 if side in ("left", "right") else 1
    for i, p in enumerate(patches):
        if p.kind == "wall_velocity" and p.value[k] != 0.0:
            key = f"{where}[{i}]" if patch else where
            problems.append(f"{file}: '{key}.wall_velocity' = {list(p.value)!r} m/s: a wall "
                            f"on the {side} moves along itself, so its "
                            f"{'u' if k == 0 else 'v'} (normal) component must be 0 (use "
                            "{velocity = [u, v]} for an inflow)")


def _patch(raw, k, side, where, file, gas, problems, cdir):
    key = f"{where}[{k}]"
    span_text = "span = [s0, s1] in m along the side"
    if not isinstance(raw, dict) or "span" not in raw:
        problems.append(f"{file}: '{key}' = {raw!r} must be a table {{ {span_text}, ... }} "
                        f"with a value ({GAS_ALLOWED if gas else GRAIN_ALLOWED})")
        return None
    span = raw["span"]
    if not _pair(span) or not span[0] < span[1]:
        problems.append(f"{file}: '{key}.span' = {span!r} must be [s0, s1] with s0 < s1, "
                        "in m along the side")
        return None
    body = {kk: v for kk, v in raw.items() if kk != "span"}
    keys = ("span", "kind", *GAS_TABLES) if gas else ("span", "kind")
    unknown = [kk for kk in body if kk not in keys]
    if unknown:  # a typo is not a second value
        import difflib
        near = difflib.get_close_matches(str(unknown[0]), keys, n=1)
        problems.append(f"{file}: unknown key '{key}.{unknown[0]}'"
                        + (f" (did you mean '{key}.{near[0]}'?)" if near else "")
                        + f" (allowed in a patch: {', '.join(keys)})")
        return None
    if list(body) == ["kind"]:
        body = body["kind"]
        if isinstance(body, str) and body in GAS_TABLES:
            problems.append(f"{file}: '{key}.kind' = {body!r} needs its value: write "
                            f"{{ span = [...], {body} = {_UNITS[body]} }}")
            return None
    elif "kind" in body:
        others = ", ".join(k2 for k2 in body if k2 != "kind")
        problems.append(f"{file}: '{key}' gives 'kind' and {others}: give one value per "
                        f"patch (allowed: {GAS_ALLOWED if gas else GRAIN_ALLOWED})")
        return None
    p = _value(body, (float(span[0]), float(span[1])), key, file, gas, problems, cdir,
               in_patch=True)
    return p


def _value(raw, span, where, file, gas, problems, cdir, in_patch=False):
    """A :class:`Patch` over ``span`` from a side's or patch's value, or None."""
    allowed = GAS_ALLOWED if gas else GRAIN_ALLOWED
    words = GAS_WORDS if gas else GRAIN_KINDS
    label = f"'{where}.kind'" if in_patch and isinstance(raw, str) else f"'{where}'"
    if isinstance(raw, str):
        if raw in words:
            return Patch(tuple(span), raw)
        import difflib
        near = difflib.get_close_matches(raw, list(words), n=1)
        problems.append(f"{file}: {label} = {raw!r} is not allowed"
                        f"{'; did you mean ' + repr(near[0]) + '?' if near else ''} "
                        f"(allowed: {allowed})")
        return None
    if gas and isinstance(raw, dict) and len(raw) == 1:
        (kind, val), = raw.items()
        key = f"{where}.{kind}"
        if kind in ("pressure", "flux") and _number(val):
            return Patch(tuple(span), kind, float(val))
        if kind in ("velocity", "wall_velocity") and _pair(val):
            return Patch(tuple(span), kind, (float(val[0]), float(val[1])))
        if kind in ("velocity", "flux") and isinstance(val, dict):
            n = len(problems)
            sch = parse_schedule(val, 2 if kind == "velocity" else 1, key, file, problems,
                                 cdir, _UNITS[kind])
            return None if len(problems) > n else Patch(tuple(span), kind, sch)
        if kind in GAS_TABLES:
            problems.append(f"{file}: '{where}' = {raw!r} is not allowed: {kind} takes "
                            f"{_UNITS[kind]} (allowed: {allowed})")
            return None
    problems.append(f"{file}: {label} = {raw!r} is not allowed (allowed: {allowed})")
    return None


def _check_cover(patches, where, file, extent, problems):
    """Patches in order, end to end, from the side's start to its end."""
    s0, s1 = extent
    tol = 1e-9 * max(abs(s1 - s0), 1e-300)
    side_text = f"the side runs from {s0:g} to {s1:g} m"
    if abs(patches[0].span[0] - s0) > tol:
        problems.append(f"{file}: '{where}[0].span' starts at {patches[0].span[0]:g} m: the "
                        f"patches must cover the side from its start ({side_text})")
    for k in range(1, len(patches)):
        a, b = patches[k - 1].span[1], patches[k].span[0]
        if abs(a - b) > tol:
            what = "leaves a gap" if b > a else "overlaps it"
            problems.append(f"{file}: '{where}[{k}].span' starts at {b:g} m where patch "
                            f"{k - 1} ends at {a:g} m: it {what}; patches meet end to end, "
                            f"in order along the side, in m")
    if abs(patches[-1].span[1] - s1) > tol:
        problems.append(f"{file}: '{where}[{len(patches) - 1}].span' ends at "
                        f"{patches[-1].span[1]:g} m: the patches must cover the side to its "
                        f"end ({side_text})")


def _check_faces(patches, where, file, extent, n, problems):
    """Every patch holds at least one face centre of the gas mesh's ``n`` faces."""
    s0, s1 = extent
    h = (s1 - s0) / n
    owner = face_patches([p.span[1] for p in patches[:-1]], s0, h, n)
    counts = [int((owner == k).sum()) for k in range(len(patches))]
    for k, c in enumerate(counts):
        if c == 0:
            a, b = patches[k].span
            problems.append(f"{file}: '{where}[{k}].span' = [{a:g}, {b:g}] m holds no face "
                            f"of the gas mesh (faces {h:.4g} m wide along the side; a face "
                            "belongs to the patch that holds its centre): widen the patch or "
                            "refine fluid.cells")
