"""Case directories: ``case.toml`` -> a validated :class:`Case` (docs/architecture.md).

:func:`load_case` reads the TOML file, applies ``--set`` style overrides, converts a
case written in the seed's Darcy units to SI (:mod:`fvdem.schema.units`), validates every
section strictly (:mod:`fvdem.schema.keys`, the sections in :mod:`fvdem.case.sections`, the gas
model's in :mod:`fvdem.case.fluid`), checks keys against each other
(:mod:`fvdem.case.checks`), builds the initial grains (:mod:`fvdem.particles.fill`) and
checks them (inside the domain, overlap at start, time step against the contact time).
Every problem found is reported at once, as one line naming the file, the key, the
allowed values and the unit, in a :class:`~fvdem.errors.CaseError`.
"""

from __future__ import annotations

import copy
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


from fvdem.schema.keys import load_section, section_to_dict
from fvdem.errors import CaseError
from fvdem.case.fingerprint import fingerprint_changes, physics_fingerprint  # noqa: F401
from fvdem.models.base import model_names
from fvdem.io.inputs import (contact_scales, normal_overrides, parse_override,  # noqa: F401
                     read_text_file, set_dotted)
from fvdem.case.sections import (ARRAY_TABLES, PARTICLE_SIDES, SECTIONS, SIDES, CaseInfo,  # noqa: F401
                       Contact, Domain, Fluid, Output, ParticleBoundaries, Particles, Probe,
                       Region, Stop, Time)
from fvdem.case.checks import check_consistency, resolve
from fvdem.case.fluid import GasBoundary, load_fluid  # noqa: F401


# ------------------------------------------------------------------------------ Case
@dataclass
class Case:
    """A validated case; see docs/architecture.md for the meaning of each section."""

    path: Path
    file: Path
    raw: dict
    info: CaseInfo
    domain: Domain
    particles: Particles
    regions: list
    contact: Contact
    fluid: Fluid
    time: Time
    output: Output
    initial: dict  # arrays: position, velocity, radius, fixed
    critical: dict  # contact time etc. of the stiffest, lightest pair
    probes: list = field(default_factory=list)  # [[output.probe]] (sections.Probe)
    stops: list = field(default_factory=list)  # [[time.stop]] (sections.Stop)
    overrides: dict = field(default_factory=dict)  # the --set overrides it was loaded with
    scales: dict | None = None  # units = "darcy": the seed's scales (units.darcy_scales)
    averages: list = field(default_factory=list)  # [[output.average]] (sections.Average)
    sizes: list = field(default_factory=list)  # per region: stated and realised sizes (a line)
    inserts: list = field(default_factory=list)  # [[particles.insert]] (sections.Insert)

    @property
    def seed(self) -> int:
        return self.info.seed

    @property
    def units(self) -> str:
        return self.info.units

    @property
    def title(self) -> str:
        return self.info.title

    @property
    def mean_diameter(self) -> float:
        """Mean diameter of the free grains (of all grains if every grain is fixed), m."""
        r, fixed = self.initial["radius"], self.initial["fixed"]
        if (~fixed).any():
            r = r[~fixed]
        if r.size:
            return float(2.0 * r.mean())
        from fvdem.particles.sizes import mean_d  # no grain yet: [[particles.insert]]
        return float(mean_d(self.particles.diameter))

    def resolved(self) -> dict:
        """Every section with every default explicit (written as case.resolved.toml)."""
        out = {}
        for name in SECTIONS:
            d = section_to_dict(getattr(self, "info" if name == "case" else name))
            out[name] = d
        out["case"]["units"] = "SI"  # values below are in SI whatever the input units
        if self.regions:
            out["particles"]["region"] = [section_to_dict(r) for r in self.regions]
        if self.inserts:
            out["particles"]["insert"] = [section_to_dict(r) for r in self.inserts]
        fl = out["fluid"]
        fl["boundaries"] = {s: b.to_toml() for s, b in self.fluid.boundaries.items()}
        sections = getattr(self.fluid, "sections", None) or {self.fluid.model: self.fluid.options}
        for name, opts in sections.items():  # the model's own, and any other model's given
            if name != "none" and opts is not None:
                fl[name] = section_to_dict(opts)
        if self.probes:
            out["output"]["probe"] = [section_to_dict(p) for p in self.probes]
        if self.stops:
            out["time"]["stop"] = [section_to_dict(s) for s in self.stops]
        if self.averages:
            out["output"]["average"] = [section_to_dict(a) for a in self.averages]
        return out


_set_dotted = set_dotted  # the name fvdem.tools.sweep.plan imports


def load_case(path, overrides=None) -> Case:
    """Read, convert and validate a case directory (or a case.toml file).

    Parameters
    ----------
    path : str or Path, the case directory (or its case.toml)
    overrides : dict of dotted key -> value, e.g. ``{"time.end": 0.1}``, or a list of
        ``"key=value"`` strings as ``fvdem run --set`` takes them

    Raises
    ------
    fvdem.CaseError
        With one line per problem.
    TypeError
        ``path`` or ``overrides`` of the wrong type.
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"load_case path must be a str or Path, got {type(path).__name__}")
    overrides = normal_overrides(overrides)
    from fvdem.case.timing import check_overrides
    check_overrides(overrides)
    try:
        return _load_case(path, overrides)
    except CaseError as exc:
        if not overrides or type(exc) is not CaseError:
            raise
        raise CaseError(_blame_overrides(exc.problems, overrides)) from None


def _blame_overrides(problems, overrides) -> list[str]:
    """Name the ``--set`` in each problem line about an overridden key: "case.toml: unknown
    key 'time.ned'" sends a user looking for a key that is not in the file."""
    out = []
    for line in problems:
        names = re.findall(r"'([A-Za-z0-9_.\[\]-]+)'", line)
        names += re.findall(r"unknown section \[([A-Za-z0-9_.-]+)\]", line)
        names = [re.sub(r"\[\d+\]", "", q) for q in names]
        hit = next((key for key in overrides for q in names
                    if q == key or q.startswith(key + ".") or key.startswith(q + ".")), None)
        if hit and ": " in line and not line.startswith("--set"):  # "--set: ..." names it
            head, rest = line.split(": ", 1)
            line = f"{head} (--set {hit}): {rest}"
        out.append(line)
    return out


def _load_case(path, overrides) -> Case:
    path = Path(path)
    file = path if path.suffix == ".toml" else path / "case.toml"
    cdir = file.parent
    if not file.is_file():
        raise CaseError(f"{file}: no such case file (a case directory holds case.toml)")
    try:
        raw = tomllib.loads(read_text_file(file))
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{file}: not valid TOML: {exc}") from None
    problems: list[str] = []
    for key, value in overrides.items():
        _set_dotted(raw, key, value, problems)
    info = raw.get("case")
    if isinstance(info, dict) and info.get("units") == "darcy":
        from fvdem.schema.units import darcy_raw_to_si
        raw = darcy_raw_to_si(copy.deepcopy(raw), str(file), problems)
    scales = raw.pop("__darcy_scales__", None)
    # a particles.file of a darcy-units case is in its units too (units.CONVERSIONS)
    from fvdem.schema.units import file_scale
    csv_scale = file_scale(scales)
    try:
        case = _validated(raw, file, cdir, overrides, problems, csv_scale)
        case.scales = scales
        return case
    except CaseError as exc:
        if scales is None or type(exc) is not CaseError:
            raise
        # the lines above quote values converted to SI; the file holds darcy units
        raise CaseError(list(exc.problems) + [_units_note(file, scales)]) from None


def _units_note(file, scales) -> str:
    return (f"{file}: (units = \"darcy\": the values above are in SI; in this case's units "
            f"1 tau = {scales['tau']:.6g} s, 1 l0 = {scales['l0']:.6g} m (a grain radius), "
            f"1 U0 = {scales['U0']:.6g} m/s, 1 P0 = {scales['P0']:.6g} Pa; docs/darcy.md)")


def _inserts(raw, arrays, secs, f, problems) -> list:
    """The ``[[particles.insert]]`` tables, checked; with them a case may start empty."""
    inserts = arrays["particles.insert"]
    if inserts or (raw.get("particles") or {}).get("insert"):  # grains come during the run
        problems[:] = [p for p in problems if "no grains: give 'particles.file'" not in p]
        from fvdem.particles.insert import check_inserts
        check_inserts(inserts, secs["domain"], secs["particles"].diameter, f, problems)
    return inserts


def _validated(raw, file, cdir, overrides, problems, csv_scale) -> Case:
    """Validate the SI raw table of a case file (after overrides and unit conversion)."""
    f = str(file)
    for key in raw:
        if key == "compare":  # how fvdem compare maps the case onto each model (its own check)
            from fvdem.case.compare import check_compare_section
            check_compare_section(raw[key], f, problems)
            continue
        if key not in SECTIONS:
            import difflib
            near = difflib.get_close_matches(key, list(SECTIONS), n=1)
            problems.append(f"{f}: unknown section [{key}]"
                            f"{'; did you mean [' + near[0] + ']?' if near else ''} "
                            f"(allowed: {', '.join([*SECTIONS, 'compare'])})")
    secs = {}
    for name, cls in SECTIONS.items():
        data = raw.get(name)
        if name == "particles" and isinstance(data, dict):
            data = {k: v for k, v in data.items() if k != "region"}
        if name == "fluid" and isinstance(data, dict):
            data = {k: v for k, v in data.items()
                    if k != "boundaries" and k not in model_names()}
        if isinstance(data, dict):  # arrays of tables ([[output.probe]], [[time.stop]])
            data = {k: v for k, v in data.items() if f"{name}.{k}" not in ARRAY_TABLES}
        tables = tuple(k.split(".", 1)[1] for k in [*ARRAY_TABLES, "particles.region"]
                       if k.split(".", 1)[0] == name)
        secs[name] = load_section(cls, data, where=name, file=f, problems=problems,
                                  tables=tables)
    if any(v is None for v in secs.values()):
        if secs["contact"] is None:  # its model-dependent required keys, named with the rest
            from fvdem.particles.contact import missing_keys
            missing_keys(raw.get("contact"), f, problems)
        raise CaseError(problems)

    from fvdem.case.timing import array_of_tables, check_probes, check_stops
    regions = array_of_tables(raw, "particles.region", Region, f, problems,
                              " with fill, box, ...")
    arrays = {key: array_of_tables(raw, key, cls, f, problems)
              for key, cls in ARRAY_TABLES.items()}

    fluid, model_cls = load_fluid(secs["fluid"], raw, f, problems, secs["domain"], cdir)

    n_bad = len(problems)
    check_consistency(secs, regions, f, problems)
    if n_bad and not regions and (raw.get("particles") or {}).get("region") not in (None, []):
        # the regions were given but refused above: "no grains" would be a second, wrong line
        problems[:] = [p for p in problems if "no grains: give 'particles.file'" not in p]
    inserts = _inserts(raw, arrays, secs, f, problems)
    check_probes(arrays["output.probe"], secs["domain"], fluid, f, problems)
    check_stops(arrays["time.stop"], arrays["output.probe"], f, problems, secs["domain"], fluid)
    from fvdem.case.timing import check_averages
    check_averages(arrays["output.average"], fluid, secs["time"], f, problems)
    if problems:
        raise CaseError(problems)
    from fvdem.case import sizing
    sizing.precheck(secs, regions, f, problems)  # before any fill allocates
    if problems:
        raise CaseError(problems)

    from fvdem.particles.fill import build_initial
    size_lines: list[str] = []
    initial = build_initial(secs["particles"], regions, secs["domain"], cdir, secs["case"].seed,
                             f, problems, csv_scale, report=size_lines,
                             contact=secs["contact"], time=secs["time"],
                             inserts=inserts)
    if not problems:
        from fvdem.case.checks import check_precision
        check_precision(secs["domain"], initial["radius"], f, problems)  # origin far off
    if problems:
        raise CaseError(problems)
    case = Case(path=cdir, file=file, raw=raw, info=secs["case"], domain=secs["domain"],
                particles=secs["particles"], regions=regions, contact=secs["contact"],
                fluid=fluid, time=secs["time"], output=secs["output"], initial=initial,
                critical={}, probes=arrays["output.probe"], stops=arrays["time.stop"],
                overrides=dict(overrides or {}), sizes=size_lines,
                averages=arrays["output.average"], inserts=inserts)
    if inserts:
        from fvdem.particles.insert import insert_lines
        case.sizes += insert_lines(inserts, case.particles.diameter, case.time.end)
    resolve(case, f, problems)
    if not problems and case.averages:
        from fvdem.case.timing import check_average_samples
        check_average_samples(case, f, problems)  # a window with no sample: refused
    if problems:
        raise CaseError(problems)
    sizing.check_case(case, problems)  # before a gas model is built (validate may build one)
    if problems:
        raise CaseError(problems)
    model_cls.validate(case, problems)
    if problems:
        raise CaseError(problems)
    return case
