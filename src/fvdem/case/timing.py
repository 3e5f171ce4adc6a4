"""The keys of ``case.toml`` that shape a run: the automatic step, the output intervals,
``[[output.probe]]`` and ``[[time.stop]]`` (docs/running.md; loaded by :mod:`fvdem.case.load`).

``dt = "auto"`` is t_c / ``time.steps_per_contact`` (seed 3.1.4: the step resolves the
contact time), shortened to the largest step for which every interval given in
``[output]`` (``interval``, ``series_interval``, ``checkpoint_interval``) is a whole number
of steps, so outputs fall exactly on the requested times. It never depends on
``time.end``: a run extended with ``--resume --set time.end=LATER`` steps exactly as a
run made straight to the later end. Intervals not given are derived from ``time.end``
*after* dt and rounded to whole steps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from fvdem.schema.keys import load_section
from fvdem.io.run_output import DEM_UNITS
from fvdem.case.sections import GAS_AVERAGES, GRAIN_AVERAGES, PROBE_KINDS

__all__ = ["array_of_tables", "auto_dt", "check_averages", "check_overrides", "check_probes",
           "check_stops", "default_intervals"]

_WHOLE = 1e-9
#: the geometric key each probe kind needs
PROBE_KEY = {"pressure": "point", "pressure_difference": "points", "bed_height": "box",
             "solid_fraction": "box", "grain_velocity": "box", "flux": "line"}
_GAS_PROBES = ("pressure", "pressure_difference", "flux")
_OPTIONAL_BOX = ("bed_height", "solid_fraction", "grain_velocity")


def _whole(r):
    return abs(r - round(r)) <= _WHOLE * max(r, 1.0) and round(r) >= 1


def check_overrides(overrides) -> None:
    """``load_case(overrides=...)`` must be None or a dict of dotted key -> value."""
    if overrides is not None and not isinstance(overrides, Mapping):
        raise TypeError(f"load_case(overrides=...) must be a dict of dotted key -> value, e.g. "
                        f"{{'time.end': 0.5}}; got {type(overrides).__name__} {overrides!r} "
                        "(command-line text 'key=value' goes through fvdem.case.parse_override)")
    for key in overrides or {}:
        if not isinstance(key, str) or not key or any(p == "" for p in key.split(".")):
            raise TypeError(f"load_case(overrides=...): key {key!r} is not a dotted key such "
                            "as 'time.end'")


def auto_dt(dt_max: float, intervals) -> float:
    """Largest dt <= ``dt_max`` (s) that divides every given interval (None: not given).

    The smallest interval I is split into n = ceil(I / dt_max), n + 1, ... steps until the
    others are whole numbers of steps too; intervals with no common step within 10^4
    tries are left to the schedules (outputs then come on the first step at or after
    each multiple), and only the smallest is divided.
    """
    iv = sorted({float(i) for i in intervals if i is not None})
    if not iv:
        return dt_max
    base, rest = iv[0], iv[1:]
    n0 = max(math.ceil(base / dt_max - _WHOLE), 1)
    for n in range(n0, n0 + 10000):
        dt = base / n
        if all(_whole(i / dt) for i in rest):
            return dt
    return base / n0


def default_intervals(t, o) -> None:
    """Fill the intervals of ``[output]`` not given, in whole steps of ``t.dt``."""
    from fvdem.case.sizing import MAX_STEPS
    dt = t.dt
    if not t.end / dt <= MAX_STEPS:  # refused by sizing.check_case; no round() of inf here
        for key in ("interval", "series_interval", "checkpoint_interval"):
            if getattr(o, key) is None:
                setattr(o, key, t.end)
        return
    if o.interval is None:
        o.interval = max(round(t.end / 100.0 / dt), 1) * dt
    if o.series_interval is None:
        o.series_interval = o.interval
    if o.checkpoint_interval is None:
        o.checkpoint_interval = max(max(round(t.end / 10.0 / dt), 1) * dt, o.interval)


def array_of_tables(raw, key, cls, f, problems, hint="") -> list:
    """Load the array of tables ``[[key]]`` (``"output.probe"``) of the raw case; ``hint``
    follows the table's name in the message for a value that is not an array of tables."""
    sec, name = key.split(".")
    table = raw.get(sec)
    items = table.get(name, []) if isinstance(table, dict) else []
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        problems.append(f"{f}: '{key}' must be an array of tables ([[{key}]]{hint}), "
                        f"got {items!r}")
        return []
    out = []
    for k, item in enumerate(items):
        obj = load_section(cls, item, where=f"{key}[{k}]", file=f, problems=problems)
        if obj is not None:
            out.append(obj)
    return out


def probe_columns(probes) -> list[str]:
    """Bare column names of probes.csv after ``time``, repeats kept (to find them)."""
    out = []
    for p in probes:
        out += [f"{p.name}_x", f"{p.name}_y"] if p.kind == "grain_velocity" else [p.name]
    return out


def _inside(domain, x, y, eps=1e-12):
    (x0, y0), (lx, ly) = domain.origin, domain.size
    return x0 - eps <= x <= x0 + lx + eps and y0 - eps <= y <= y0 + ly + eps


def check_probes(probes, domain, fluid, f, problems) -> None:
    """One problem line per inconsistent ``[[output.probe]]`` table."""
    cols = probe_columns(probes)
    dup = sorted({c for c in cols if cols.count(c) > 1} | ({"time"} & set(cols)))
    if dup:
        problems.append(f"{f}: [[output.probe]] column names must be unique and not 'time': "
                        f"{', '.join(dup)}")
    for k, p in enumerate(probes):
        w = f"{f}: 'output.probe[{k}]' ({p.name}, kind {p.kind!r})"
        need = PROBE_KEY[p.kind]
        for key in ("point", "points", "box", "line"):
            given = getattr(p, key) is not None
            if key == need and not given and p.kind not in _OPTIONAL_BOX:
                problems.append(f"{w}: needs '{key}' in m")
            elif key != need and given:
                problems.append(f"{w}: '{key}' does not apply (kind {p.kind!r} takes "
                                f"'{need}'; kinds: {', '.join(PROBE_KINDS)})")
        if p.kind in _GAS_PROBES and fluid.model == "none":
            problems.append(f"{w}: needs a gas model ([fluid] model = \"darcy\" or \"simple\")")
        pts = [p.point] if p.point else (p.points or [])
        for pt in pts:
            if not _inside(domain, *pt):
                problems.append(f"{w}: point {pt!r} lies outside the domain")
        for key in ("box", "line"):
            b = getattr(p, key)
            if b is None:
                continue
            if not (_inside(domain, b[0], b[1]) and _inside(domain, b[2], b[3])):
                problems.append(f"{w}: '{key}' = {b!r} lies outside the domain")
            if key == "box" and not (b[0] < b[2] and b[1] < b[3]):
                problems.append(f"{w}: 'box' = {b!r} must be [x0, y0, x1, y1] with x0 < x1 "
                                "and y0 < y1, in m")
            if key == "line" and not ((b[1] == b[3]) != (b[0] == b[2])):
                problems.append(f"{w}: 'line' = {b!r} must be horizontal (y0 = y1) or vertical "
                                "(x0 = x1), of non-zero length, in m")


_STOP_KEYS = {"reinsertions": ("count",), "column": ("series", "column"),
              "steady": ("series", "column", "window", "tol")}


def check_stops(stops, probes, f, problems, domain=None, fluid=None) -> None:
    """One problem line per inconsistent ``[[time.stop]]`` table (also one that could
    never fire: a gas series without a gas model, reinsertions without a reinsert top)."""
    for k, s in enumerate(stops):
        w = f"{f}: 'time.stop[{k}]' (kind {s.kind!r})"
        if s.series == "fluid" and fluid is not None and fluid.model == "none":
            problems.append(f"{w}: series = \"fluid\" needs a gas model ([fluid] model = "
                            "\"darcy\" or \"simple\")")
        if s.kind == "reinsertions" and domain is not None and \
                domain.boundaries.top != "reinsert":
            problems.append(f"{w}: needs 'domain.boundaries.top' = \"reinsert\" (no grain "
                            f"is reinserted with top = {domain.boundaries.top!r}, so the run "
                            "would never stop on it)")
        need = _STOP_KEYS[s.kind] + (("above", "below") if s.kind == "column" else ())
        for key in ("count", "series", "column", "above", "below", "window", "tol"):
            given = getattr(s, key) is not None
            if key in _STOP_KEYS[s.kind] and not given:
                problems.append(f"{w}: needs '{key}'")
            elif key not in need and given:
                problems.append(f"{w}: '{key}' does not apply (kind {s.kind!r} takes "
                                f"{', '.join(need)})")
        if s.kind == "column" and (s.above is None) == (s.below is None):
            problems.append(f"{w}: give exactly one of 'above' or 'below'")
        if s.series == "probes" and not probes:
            problems.append(f"{w}: series = \"probes\" needs [[output.probe]] tables")
        allowed = {"dem": [c for c in DEM_UNITS if c != "time"],
                   "probes": probe_columns(probes)}.get(s.series)
        if allowed and s.column is not None and s.column not in allowed:
            problems.append(f"{w}: column = {s.column!r} is not a column of {s.series}.csv "
                            f"(allowed: {', '.join(allowed)})")


def check_averages(averages, fluid, time, f, problems) -> None:
    """One problem line per inconsistent ``[[output.average]]`` table."""
    names = [a.name for a in averages]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        problems.append(f"{f}: [[output.average]] names must be unique: {', '.join(dup)}")
    gas_ok = GAS_AVERAGES.get(fluid.model, ())
    for k, a in enumerate(averages):
        w = f"{f}: 'output.average[{k}]' ({a.name})"
        bad = [g for g in a.grains if g not in GRAIN_AVERAGES]
        if bad:
            problems.append(f"{w}: 'grains' = {a.grains!r}: {', '.join(map(repr, bad))} not "
                            f"allowed (allowed: {', '.join(GRAIN_AVERAGES)})")
        bad = [g for g in (a.gas or []) if g not in gas_ok]
        if bad:
            problems.append(f"{w}: 'gas' = {a.gas!r}: {', '.join(map(repr, bad))} not a cell "
                            f"field of model {fluid.model!r} (allowed: "
                            f"{', '.join(gas_ok) or 'none: no gas model'})")
        if fluid.model == "none" and a.cells is None:
            problems.append(f"{w}: needs 'cells' = [nx, ny] (no gas model, so no gas mesh to "
                            "bin the grains on)")
        if fluid.model != "none" and a.cells is not None and \
                list(a.cells) != list(fluid.cells or []):
            problems.append(f"{w}: 'cells' = {a.cells!r} differs from 'fluid.cells' = "
                            f"{fluid.cells!r}: the averages live on the gas mesh (leave "
                            "'cells' out)")
        end = a.end if a.end is not None else time.end
        if not a.start < end:
            problems.append(f"{w}: the window [{a.start:g}, {end:g}] s is empty: 'start' must "
                            "be below 'end' (default: time.end); a shorter run can leave the "
                            "averages out with --set 'output.average=[]'")
        if not (a.gas or a.grains) and not (a.gas is None and gas_ok):
            problems.append(f"{w}: averages nothing: give 'gas' or 'grains' fields")


def first_sample_step(start, every, dt) -> int:
    """The first step at or after ``start`` (s) on which a schedule every ``every`` s
    (:class:`fvdem.run.activities.schedules.TimeInterval`: the first step at or after each
    multiple of ``every``, by integer arithmetic on the step counter) is due."""
    k0 = max(math.ceil(start / dt - 1e-9), 0)
    r = every / dt
    n = round(r)
    if n >= 1 and abs(r - n) <= 1e-9 * max(r, 1.0):
        return -(-k0 // n) * n

    def index(k):
        return math.floor(k / r + 1e-9)

    if k0 == 0 or index(k0) != index(k0 - 1):
        return k0
    k = max(math.ceil((index(k0) + 1 - 1e-9) * r) - 1, k0)
    while index(k) == index(k - 1):
        k += 1
    return k


def check_average_samples(case, f, problems) -> None:
    """Refuse an ``[[output.average]]`` window that would get no sample before the run's
    end (its average would be an empty file): one line naming the table, the first
    sample time it would get and the run's end (after dt and the intervals are known)."""
    t = case.time
    n_end = max(math.ceil(t.end / t.dt - 1e-9), 1)
    for k, a in enumerate(case.averages):
        every = a.every if a.every is not None else case.output.series_interval
        end = min(a.end if a.end is not None else t.end, t.end)
        step = first_sample_step(a.start, every, t.dt)
        if step > n_end or step * t.dt > end + 1e-9:
            problems.append(
                f"{f}: 'output.average[{k}]' ({a.name}): the window [{a.start:g}, "
                f"{a.end if a.end is not None else t.end:g}] s gets no sample: samples come "
                f"every {every:g} s and the first at or after 'start' is at t = "
                f"{step * t.dt:.6g} s, after the window's end or the run's (time.end = "
                f"{t.end:g} s); move 'start' and 'end' inside the run or give a shorter "
                "'every' (s)")
