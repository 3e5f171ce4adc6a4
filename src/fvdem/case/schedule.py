"""Boundary values that change in time: a (t, value) table or a sinusoid (issue 20 item 2).

Wherever a gas velocity or flux is a number (a side or a patch, :mod:`fvdem.case.boundaries`),
it may instead be a table of the same shape in time::

    bottom = { velocity = { table = "inflow.csv" } }      # columns t, u, v (s, m/s)
    bottom = { flux = { table = "flux.csv" } }            # columns t, q (s, m^2/s)
    bottom = { velocity = { mean = [0.0, 2.0], amplitude = [0.0, 0.5], frequency = 4.0 } }
    bottom = { flux = { mean = 0.01, amplitude = 0.002, frequency = 4.0 } }

A table (CSV, comma separated, one optional header line, times strictly increasing, at
least two rows; its path relative to the case directory) is interpolated linearly in t
and held at its first / last row outside its range. A sinusoid is
``mean + amplitude sin(2 pi frequency t)`` (frequency in Hz). The models' start-up
ramp (``ramp_time``) multiplies the value as it multiplies a constant one.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["Schedule", "parse_schedule"]


class Schedule:
    """A value of ``m`` components (1: a number, 2: [u, v]) as a function of time.

    ``Schedule(times, values, source=...)`` a table (times (k,) s, values (k, m));
    ``Schedule.sine(mean, amplitude, frequency)`` a sinusoid (mean, amplitude (m,)).
    Calling it with t (s) gives a float (m = 1) or a tuple of m floats.
    """

    def __init__(self, times=None, values=None, source=None, sine=None):
        self.times = None if times is None else np.asarray(times, dtype=float)
        self.values = None if values is None else np.asarray(values, dtype=float)
        self.source, self.sine_args = source, sine
        self.m = (len(sine[0]) if sine is not None else self.values.shape[1])

    @classmethod
    def sine(cls, mean, amplitude, frequency):
        return cls(sine=(tuple(map(float, mean)), tuple(map(float, amplitude)),
                         float(frequency)))

    def __call__(self, t):
        t = float(t)
        if self.sine_args is not None:
            mean, amp, f = self.sine_args
            s = math.sin(2.0 * math.pi * f * t)
            out = tuple(m + a * s for m, a in zip(mean, amp))
        else:
            out = tuple(float(np.interp(t, self.times, self.values[:, k]))
                        for k in range(self.m))
        return out[0] if self.m == 1 else out

    def __eq__(self, other):
        return isinstance(other, Schedule) and self.to_toml() == other.to_toml() and (
            self.sine_args is not None or (np.array_equal(self.times, other.times)
                                           and np.array_equal(self.values, other.values)))

    __hash__ = None

    def to_toml(self) -> dict:
        """The table the case file gives (case.resolved.toml)."""
        if self.sine_args is not None:
            mean, amp, f = self.sine_args
            one = self.m == 1
            return {"mean": mean[0] if one else list(mean),
                    "amplitude": amp[0] if one else list(amp), "frequency": f}
        return {"table": str(self.source)}

    def describe(self) -> str:
        """For ``fvdem check``: the table's range or the sinusoid."""
        def fmt(v):
            return f"{v[0]:g}" if self.m == 1 else "[" + ", ".join(f"{x:g}" for x in v) + "]"
        if self.sine_args is not None:
            mean, amp, f = self.sine_args
            return f"{fmt(mean)} + {fmt(amp)} sin(2 pi {f:g} Hz t)"
        v0, v1 = self.values[0], self.values[-1]
        return (f"from table {self.source} ({len(self.times)} rows, t = {self.times[0]:g} .. "
                f"{self.times[-1]:g} s: {fmt(v0)} .. {fmt(v1)}, linear)")


def parse_schedule(raw, m, where, file, problems, cdir=None, unit=""):
    """A :class:`Schedule` of ``m`` components from a TOML table, or None after a problem."""
    allowed = (f'{{table = "file.csv"}} (columns t, {"u, v" if m == 2 else "q"}) or '
               f'{{mean, amplitude, frequency}} ({unit}, {unit}, Hz)')
    if set(raw) == {"table"}:
        return _table(raw["table"], m, where, file, problems, cdir, allowed)
    if set(raw) == {"mean", "amplitude", "frequency"}:
        def vec(x):
            if m == 1 and _num(x):
                return (float(x),)
            if m == 2 and isinstance(x, list) and len(x) == 2 and all(map(_num, x)):
                return tuple(map(float, x))
            return None
        mean, amp, f = vec(raw["mean"]), vec(raw["amplitude"]), raw["frequency"]
        for key, v in (("mean", mean), ("amplitude", amp)):
            if v is None:
                problems.append(f"{file}: '{where}.{key}' = {raw[key]!r} must be "
                                f"{'[u, v] in m/s' if m == 2 else 'a number in ' + unit}")
        if not (_num(f) and f >= 0):
            problems.append(f"{file}: '{where}.frequency' = {f!r} must be a number >= 0, in Hz")
            return None
        return None if mean is None or amp is None else Schedule.sine(mean, amp, f)
    problems.append(f"{file}: '{where}' = {raw!r} is not allowed (allowed: {allowed})")
    return None


def _float_text(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _table(name, m, where, file, problems, cdir, allowed):
    key = f"{where}.table"
    if not isinstance(name, str) or not name:
        problems.append(f"{file}: '{key}' = {name!r} must be a file name (allowed: {allowed})")
        return None
    path = Path(cdir or ".") / name
    from fvdem.errors import CaseError
    from fvdem.io.inputs import read_text_file
    try:
        text = read_text_file(path, "inflow table")
    except CaseError as exc:
        problems.append(f"{file}: '{key}' = {name!r}: {exc.problems[0]}")
        return None
    rows = [ln.split(",") for ln in text.splitlines() if ln.strip() and not
            ln.lstrip().startswith("#")]
    if rows:
        try:
            [float(x) for x in rows[0]]
        except ValueError:
            rows = rows[1:]  # the header line
    try:
        data = np.array([[float(x) for x in r] for r in rows], dtype=float)
    except ValueError:
        bad = next(r for r in rows if not all(_float_text(x) for x in r))
        problems.append(f"{file}: '{key}' = {name!r}: {path} holds a value that is not a "
                        f"number in the row {','.join(bad).strip()!r}: comma-separated "
                        f"columns t, {'u, v' if m == 2 else 'q'} in s, "
                        f"{'m/s' if m == 2 else 'm^2/s'} (one optional header line)")
        return None
    if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != m + 1 or \
            not np.all(np.isfinite(data)) or not np.all(np.diff(data[:, 0]) > 0):
        problems.append(f"{file}: '{key}' = {name!r}: {path} must have {m + 1} columns (t, "
                        f"{'u, v' if m == 2 else 'q'}), at least two rows, finite numbers and "
                        "strictly increasing times in s")
        return None
    return Schedule(data[:, 0], data[:, 1:], source=name)
