"""The case-file reference (``docs/case-reference.md``), generated from the code.

Table rows come from the section dataclasses of :mod:`fvdem.case.load` and the ``Options``
of the registered gas models via :func:`fvdem.schema.keys.describe_section`: exactly the
keys the loader accepts, with type, unit, default, allowed values and doc (docs/architecture.md
rules 4-5). Hand-written paragraphs cover ``[[particles.region]]``, ``[fluid.boundaries]``,
``--set``, ``units = "darcy"`` and ``particles.csv``, with their key lists again taken
from the code. Regenerate with ``python -m fvdem.case.reference > docs/case-reference.md``;
``tests/tools/test_reference.py`` fails when a key of the code is missing from it.
"""

from __future__ import annotations

import dataclasses
import typing

from fvdem.schema import units
from fvdem.case.load import ARRAY_TABLES, PARTICLE_SIDES, SECTIONS, SIDES, Region
from fvdem.schema.keys import describe_section
from fvdem.models.base import NoOptions, get_model, model_names
from fvdem.particles.fill import CSV_COLUMNS

HEADER = ("| key | type | unit | default | allowed | description |\n"
          "|---|---|---|---|---|---|")


def _literal(v) -> str:
    """A default value as it would be written in TOML."""
    if v == "(required)" or v is None:
        return "**required**" if v else "unset"
    if isinstance(v, (list, tuple)):
        return "`[" + ", ".join(_literal(x).strip("`") for x in v) + "]`"
    text = ("true" if v else "false") if isinstance(v, bool) else \
        f'"{v}"' if isinstance(v, str) else repr(v)
    return f"`{text}`"


def _cell(text) -> str:
    """Table cell text: pipes escaped, no newlines."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def _typed_fields(cls, where: str):
    """(dotted key, type, metadata) of every field, nested dataclasses included."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            yield from _typed_fields(hints[f.name], f"{where}.{f.name}")
        else:
            yield f"{where}.{f.name}", hints[f.name], f.metadata


def section_rows(cls, where: str) -> list[dict]:
    """describe_section rows of ``cls``, with list lengths and registry choices added."""
    rows = describe_section(cls, where)
    md = {k: m for k, _, m in _typed_fields(cls, where)}
    for r in rows:
        m = md.get(r["key"], {})
        n = m.get("length") if m else None
        tp = r["type"].replace("a list of a number", "list of numbers").replace(
            "a list of an integer", "list of integers")
        if n is not None:
            tp = tp.replace("list of", f"list of {n}")
            if r["allowed"]:
                r["allowed"] = f"each {r['allowed']}"
        r["type"] = tp
        if r["key"] == "fluid.model" and not r["allowed"]:
            r["allowed"] = ", ".join(sorted(model_names()))
    return rows


def table(rows: list[dict]) -> str:
    """Markdown table of describe_section rows (one row per key)."""
    lines = [HEADER]
    for r in rows:
        cells = [f"`{r['key']}`", r["type"], r["unit"] or "-", _literal(r["default"]),
                 r["allowed"] or "-", r["doc"]]
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines)


def model_sections() -> list[tuple[str, type]]:
    """(name, Options) of every registered gas model that has a coefficient section."""
    out = []
    for name in sorted(model_names()):
        opts = get_model(name).Options
        if opts is NoOptions or not dataclasses.fields(opts):
            continue
        out.append((name, opts))
    return out


INTRO = """# Case-file reference

A case is a directory holding `case.toml` (and optionally `particles.csv`).
`fvdem check CASE` validates it and prints its time scales; `fvdem run CASE`
runs it. This page lists every key the loader accepts. It is generated from
the code by `python -m fvdem.case.reference > docs/case-reference.md`; do not edit
it by hand.

Rules that hold for every section:

* Units are SI (m, s, kg, N, Pa) unless `[case] units = "darcy"` (below).
* Keys are strict: an unknown key or section is an error, with a
  "did you mean" suggestion. Every problem of a case is reported at once, one
  line each, naming the file, the key, the allowed values and the unit.
* "allowed" gives the inclusive (`>=`, `<=`) or exclusive (`>`, `<`) bounds of
  a number, the choices of a string, and for lists the bound of each entry.
* Numbers may be written as integers (`density = 2700`); integers must be
  integers (`seed = 7`, not `7.0`); lists are TOML arrays (`size = [0.2, 0.3]`).
* A default written "unset" means the key is optional and its value is derived
  (see its description). The run writes `case.resolved.toml` next to
  `case.toml` with every default and every derived value made explicit.
"""


def _regions() -> str:
    return f"""## `[[particles.region]]`: filled regions

An array of tables: each `[[particles.region]]` block adds grains in one
rectangular box, in the order given, after the walls of grains and the CSV
grains. A single table `[particles.region]` is accepted as one region. Errors
name the region by its index, `particles.region[0]`, ...

* `fill = "random"`: random sequential addition without overlap (reproducible
  from `[case] seed`); give exactly one of `count` (grains) or `fraction`
  (area fraction of the box). Each grain is tried at 200 random places, then
  among the remaining free places (an exhaustive search); equal discs fill a box
  up to an area fraction of 0.53 (measured, docs/running.md "Filling"; the
  jamming limit of random sequential addition is 0.547), a `fraction` above 0.55
  is refused at once, and a box that cannot take the grains is an error (use
  `"pour"` or `"hex"` for dense packs).
* `fill = "pour"`: the grains (`count` or `fraction`, as for random) fall from a
  loose column over the box's width and settle under gravity, without gas, before
  the run starts, onto the floor of the box and the grains placed before them:
  dense random packings (area fraction ~0.8), the bed's height following from the
  grains; the settling is one `sizes` line of `fvdem check` and of the log.
* `fill = "square"` / `"hex"`: a lattice of spacing `pitch` with every grain
  fully inside the box; `count` and `fraction` are not used.
* The box must lie inside the domain; `diameter` overrides
  `particles.diameter` for this region; `fixed = true` makes immobile grains
  (porous media, obstacles).

{table(section_rows(Region, "particles.region"))}
"""


def _csv() -> str:
    return f"""## `particles.csv`: grains from a file

`particles.file` names a CSV file (relative to the case directory) with the
header `{", ".join(CSV_COLUMNS)}`: centre `x`, `y` (m), velocity `vx`, `vy`
(m/s, default 0), `radius` (m, > 0), `fixed` (0/1, default 0) and `omega`
(angular velocity, rad/s counter-clockwise, default 0; grains turn only with
`contact.friction` > 0). Only `x`,
`y` and `radius` are required columns. In a case with `[case] units = "darcy"`
the columns are in the case's units, like every other length and velocity:
{_file_units()}.
Free grains must lie inside the domain and may overlap by at most
`particles.max_initial_overlap` of the smaller radius.
"""


def _file_units() -> str:
    """'x, y, radius in l0; vx, vy in U0 = l0 / tau' from the one conversion table."""
    by_unit: dict[str, list[str]] = {}
    for key, dim in ((k, d) for k, d in units.CONVERSIONS.items() if "file." in k):
        by_unit.setdefault(units.DIMENSIONS[dim][0], []).append(f"`{key.rsplit('.', 1)[1]}`")
    return "; ".join(f"{', '.join(cols)} in {u}" for u, cols in by_unit.items())


def _boundaries() -> str:
    return f"""## `[fluid.boundaries]`: gas boundary per side, or patches

Keys {", ".join(f"`{s}`" for s in SIDES)}; each side not given is `"closed"`.
A side is one value, or a list of patches that covers it (next section).
Values (each also the value of a patch):

| value | meaning |
|---|---|
| `"closed"` | no gas crosses the side (zero normal velocity or pressure gradient); free slip |
| `"no-slip"` | a wall: no normal flow, no tangential gas velocity (Darcy: closed) |
| `{{wall_velocity = [u, v]}}` | moving wall (m/s): tangential part imposed, normal 0 |
| `{{velocity = [u, v]}}` | superficial gas velocity through the side, m/s |
| `{{flux = q}}` | volume flow per unit depth into the domain through the side or patch, m^2/s |
| `{{pressure = P}}` | gauge pressure P at the side, Pa |
| `"outflow"` | SIMPLE only: zero normal gradient of the gas velocity (below) |
| `"periodic"` | Darcy only: the side is joined to the opposite side (both sides, whole) |

A flux patch's flow is spread evenly over its faces. `"outflow"`: each face takes the
superficial velocity of the face behind it, and with no pressure face anywhere the outflow
faces are scaled together to the inflow plus the change of gas volume (mass conserved to
round-off). The Darcy model refuses it (its gas has no velocity of its own to set a
gradient on): use `{{pressure = 0.0}}` for an open outlet.

Example: `bottom = {{ velocity = [0.0, 2.5] }}`, `top = {{ pressure = 0.0 }}`.

**Inflow that changes in time.** Where a velocity or flux is a number it may be a
table of the same shape in time: `{{ velocity = {{ table = "inflow.csv" }} }}` (CSV
columns `t, u, v` in s, m/s; `{{ flux = {{ table = "flux.csv" }} }}`: `t, q`; one
optional header line, strictly increasing times, the path relative to the case
directory), interpolated linearly and held at the first / last row outside the
table; or a sinusoid `{{ velocity = {{ mean = [u, v], amplitude = [u, v], frequency = f
}} }}` (`mean + amplitude sin(2 pi f t)`, f in Hz; for a flux mean and amplitude are
numbers). The model's `ramp_time` multiplies it as it multiplies a constant value;
the value of a gas step is the one at its end. SI cases only. `fvdem check` prints
every side and patch.

## Patches: a side made of several values

```toml
[fluid.boundaries]
bottom = [{{ span = [0.0, 0.036], velocity = [0.0, 1.0] }},      # aeration
          {{ span = [0.036, 0.044], velocity = [0.0, 30.0] }},   # a jet
          {{ span = [0.044, 0.08], kind = "closed" }}]
```

`span = [s0, s1]` in m along the side in the case's coordinates (x on the bottom and
top, y on the left and right, from `domain.origin`). The patches are listed in order and
meet end to end from the side's start to its end (a gap, an overlap or a span beyond the
side is refused, naming the patch's index). A value without numbers is given as
`kind = "..."`. The gas mesh's faces are shared out by their centres: **a face belongs
to the patch that holds its centre** (a centre on a patch boundary goes to the later
patch), so put patch boundaries on face edges (multiples of the cell size from the
side's start) to get exactly the span; a patch that holds no face centre is refused.
`"periodic"` is for whole sides only.

The grain boundaries are set separately, in `[domain] boundaries`
({", ".join(f'`"{s}"`' for s in PARTICLE_SIDES)}): `"wall"` spring walls,
`"reflect"` the seed's reflecting walls (seed 3.1.5), `"periodic"` (both
opposite sides), `"reinsert"` (top only: grains leaving at the top re-enter at
a random free place at the bottom, seed 3.4) and `"grains"` (a row of fixed
grains of the largest diameter centred on the side) and `"outlet"` (a grain whose
centre crosses the side leaves the run; it is logged with its time, id, position and
velocity in `postProcessing/outlet.csv`). A grain side goes through the same parser and
may be patches: `bottom = [{{ span = [0.0, 0.015], kind = "wall" }}, {{ span = [0.015,
0.035], kind = "outlet" }}, {{ span = [0.035, 0.05], kind = "wall" }}]` (spans exact, not
snapped to a mesh; `"wall"`, `"reflect"`, `"outlet"` on patches, `"periodic"`,
`"reinsert"`, `"grains"` whole sides only). A grain over a patch gets that patch's
condition; a wall patch ends at its span, and a grain beside its end touches the end
(a corner contact), so grains slide off the edge of an outlet. See docs/dem.md.
"""


def _cross_checks() -> str:
    return """## Checks across keys

Besides the per-key checks in the tables, `fvdem check` rejects:

* `domain.boundaries`: `"periodic"` on one side without the opposite side;
  `"reinsert"` anywhere but the top, or with a periodic bottom.
* `contact`: both `damping` and `restitution` (give one; neither means
  eta = 0, no dissipation); both `tangential_stiffness` and
  `tangential_stiffness_ratio`, or both `tangential_damping` and
  `tangential_damping_ratio`; `friction > 0` with `damping_mode = "relative"`
  or `time.integrator = "seed"`; `rolling_friction > 0` without friction.
* `time.dt`: a string other than `"auto"`, a number <= 0, or a number above
  t_c/10 (t_c the contact time of the lightest pair, docs/dem.md); `time.end`
  shorter than one step.
* `particles.diameter = [min, max]` with min > max; a case without grains
  (no `particles.file` and no region).
* grains: a free grain outside the domain; two grains overlapping by more
  than `particles.max_initial_overlap` of the smaller radius (fixed-fixed
  pairs excepted); a region box outside the domain or holding no grain.
* `[fluid]`: `cells` missing for a gas model; an unknown model (with a "did
  you mean"); whatever the chosen model's own validation rejects.
* `[[output.probe]]`: a missing key of its kind, or a key of another kind; a point,
  box or line outside the domain; a line neither horizontal nor vertical; repeated
  column names; a gas probe without a gas model.
* `[[time.stop]]`: a missing key of its kind, or a key of another kind; `column`
  without exactly one of `above` / `below`; a column that the series does not have
  (`fluid` columns are checked when the run starts).
"""


def _overrides() -> str:
    return """## `--set` overrides

`fvdem run CASE --set key=value` and `fvdem check CASE --set key=value`
(repeatable), or `fvdem.load_case(CASE, overrides={"key": value})` in Python,
replace one key before validation. The key is dotted (`time.end`,
`contact.restitution`, `fluid.darcy.pe`, `domain.boundaries.top`); the value
is read as a TOML literal (`0.5`, `"normal"`, `[0.0, -9.81]`, `true`), and a
value that is not valid TOML is taken as a string. Overrides are validated
exactly like the file, so a misspelt key gets a "did you mean". The values
actually used are in `case.resolved.toml`.
"""


def unit_keys() -> list[tuple[str, str]]:
    """(dotted key, unit) of every numeric key with a unit: sections, regions, gas models."""
    tables = list(SECTIONS.items()) + [("particles.region", Region)]
    tables += [(f"fluid.{m}", opts) for m, opts in model_sections()]
    return [(key, md["unit"]) for where, cls in tables
            for key, tp, md in _typed_fields(cls, where)
            if md.get("unit") and any(a is float or typing.get_origin(a) is list
                                      for a in (typing.get_args(tp) or (tp,)))]


def darcy_si_keys() -> list[str]:
    """Keys with a unit that ``units = "darcy"`` leaves in SI: those not in
    :data:`fvdem.schema.units.CONVERSIONS` (``tests/tools/test_reference.py`` converts a probe
    case to check that the conversion leaves exactly these unchanged)."""
    return [k for k, _ in unit_keys()
            if k not in units.CONVERSIONS and k not in units.DARCY_CONFLICTS]


def _darcy_units() -> str:
    by_dim: dict[str, list[str]] = {}
    for key, dim in units.CONVERSIONS.items():
        shown = (f"`particles.file` column `{key.rsplit('.', 1)[1]}`"
                 if key.startswith("particles.file.") else f"`{key.replace('.*.', '.<side>.')}`")
        by_dim.setdefault(dim, []).append(shown)
    rows = ["| unit in a darcy case | keys |", "|---|---|"]
    rows += [f"| {_cell(units.DIMENSIONS[d][0])} | {_cell(', '.join(ks))} |"
             for d, ks in by_dim.items()]
    si = ", ".join(f"`{k}`" for k in darcy_si_keys())
    return f"""## `units = "darcy"`: the seed's dimensionless units

With `[case] units = "darcy"` a case is written in the units of the seed's
Darcy model (seed 2.2.1, eqs. 2.14-2.18): lengths in l0, times in tau,
velocities in U0 = l0/tau, pressures in P0. The scales follow from
`fluid.darcy.pe` (required) and `fluid.darcy.fr` (default 1) with the gas
viscosity and the grain density, and `fvdem check` prints l0, P0, U0, tau, Pe
and Fr. The case is converted to SI once, at load, by the one table of
`fvdem.schema.units.CONVERSIONS` that this list is generated from; everything after
that, outputs and `case.resolved.toml` included, is SI. `--set` overrides of
such a case are in its units too. m is the mass of a grain of the mean
diameter.

{chr(10).join(rows)}

* `domain.depth`, when absent, defaults to 2/3 of the mean diameter so that the
  SI force equals seed eq. 2.13 (docs/darcy.md).
* read in SI even in a darcy case (keys with a unit that the table does not
  convert): {si}.
* not allowed in a darcy case: {", ".join(f"`{k}`" for k in units.DARCY_CONFLICTS)}
  (P0 follows from Pe, eq. 2.18).
"""


def _compare() -> str:
    from fvdem.case import compare as spec
    return f"""## `[compare]`: how `fvdem compare` maps the case onto each gas model

Optional; read by `fvdem compare` only (docs/compare.md). Keys: {", ".join(f"`{k}`" for k in
spec.TOP_KEYS)} (`models`: the gas models to run, default {list(spec.DEFAULT_MODELS)};
`note`: text for the report), and one table `[compare.<model>]` per model with
{", ".join(f"`{k}`" for k in spec.MODEL_KEYS)}: `diameter` (m, or l0 in a darcy case)
scales every length of the case by `diameter / particles.diameter`, so the geometry
stays the same in grain diameters; `set` is a table of dotted keys applied after the
scaling, exactly as `--set`; `note` is shown in the report. Unknown keys are errors
with a "did you mean".
"""


def case_reference_markdown() -> str:
    """The whole case-file reference as Markdown (see the module docstring)."""
    parts = [INTRO]
    for name, cls in SECTIONS.items():
        doc = (cls.__doc__ or "").strip()
        auto = doc.startswith(cls.__name__ + "(")  # dataclass-generated signature
        parts.append(f"## `[{name}]`\n\n" + ("" if auto or not doc else doc + "\n\n")
                     + table(section_rows(cls, name)) + "\n")
        for key, tcls in ARRAY_TABLES.items():  # [[output.probe]], [[time.stop]]
            if key.split(".")[0] == name:
                parts.append(f"## `[[{key}]]`\n\n{' '.join((tcls.__doc__ or '').split())}"
                             f"\n\n{table(section_rows(tcls, key))}\n")
        if name == "particles":
            parts.append(_regions())
            parts.append(_csv())
        if name == "fluid":
            for model, opts in model_sections():
                parts.append(f"## `[fluid.{model}]`: coefficients of `model = \"{model}\"`\n\n"
                             f"Used when `[fluid] model = \"{model}\"`. One case can hold "
                             "several models' sections (for `fvdem compare`): each one given "
                             "is validated, and kept in `case.resolved.toml`.\n\n"
                             + table(section_rows(opts, f"fluid.{model}")) + "\n")
            parts.append(_boundaries())
    parts.append(_compare())
    parts.append(_cross_checks())
    parts.append(_overrides())
    parts.append(_darcy_units())
    return "\n".join(parts)


if __name__ == "__main__":
    print(case_reference_markdown(), end="")
