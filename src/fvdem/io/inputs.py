"""The edge of the input: text files decoded, overrides normalised, magnitudes checked.

docs/architecture.md rule 4: every problem with what a user gives is one line naming the file,
the key or line, and the allowed values. :func:`read_text_file` and
:func:`decode_text` read ``case.toml`` and ``particles.csv`` as UTF-8 (a byte-order
mark is dropped) and name the first undecodable byte; :func:`parse_override` reads
``--set key=value`` (:func:`key_problem` checks the key), :func:`set_dotted` applies it to
the case table (``particles.region[0].count`` indexes an array of tables) and
:func:`normal_overrides` accepts the forms of ``load_case(path, overrides)``;
:func:`contact_scales` refuses
grain masses and contact laws a float cannot run (mass underflow, no finite contact
time, a dashpot faster than the step) before they become a ZeroDivisionError.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

from fvdem.errors import CaseError

__all__ = ["MASS_RANGE", "contact_scales", "decode_text", "key_problem", "normal_overrides",
           "parse_override", "read_text_file", "set_dotted"]

# a part of a dotted key: a bare TOML key, optionally indexed (``region[0]``)
_KEY_PART = re.compile(r"[A-Za-z0-9_-]+(\[[^\]]*\])?")
_INDEXED = re.compile(r"(.+)\[(.*)\]")
#: the arrays of tables a key may index; a single table of these counts as one entry
INDEXABLE = ("particles.region", "particles.insert", "output.probe", "time.stop",
             "output.average")


def parse_override(text: str):
    """``"key=value"`` -> (key, value) with the value read as a TOML literal."""
    if "=" not in text:
        raise CaseError(f"--set {text!r}: expected key=value, e.g. time.end=0.5")
    key, val = text.split("=", 1)
    key, val = key.strip(), val.strip()
    bad = key_problem(key)
    if bad:
        raise CaseError(f"--set {text!r}: {bad}")
    try:
        value = tomllib.loads(f"v = {val}")["v"]
    except tomllib.TOMLDecodeError:
        value = val
    return key, value


def key_problem(key: str) -> str | None:
    """Why ``key`` is not a dotted case key (``time.end``, ``particles.region[0].count``),
    or None."""
    if not all(_KEY_PART.fullmatch(p) for p in key.split(".")):
        return (f"{key!r} is not a dotted key such as time.end or particles.region[0].count "
                "(letters, digits, _ and - between the dots)")
    return None


def set_dotted(raw: dict, key: str, value, problems: list, where: str = "--set") -> None:
    """Set dotted ``key`` of the case table ``raw`` to ``value`` (in place).

    A part ``name[k]`` is entry ``k`` of an array of tables (:data:`INDEXABLE`; a single
    table of one counts as one entry). A key that cannot be set adds a line to
    ``problems`` naming it, and ``raw`` is left as it was.
    """
    parts = key.split(".")
    d = raw
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        m = _INDEXED.fullmatch(part)
        if m is None:
            if last:
                d[part] = value
                return
            if not isinstance(d.get(part, {}), dict):
                here = ".".join(parts[:depth + 1])
                rest = ".".join(parts[depth + 1:])
                got = d.get(part)
                hint = (f" but an array of {len(got)} tables ([[{here}]]): give the index of "
                        f"one, e.g. '{here}[0].{rest}'" if isinstance(got, list) and got and
                        all(isinstance(t, dict) for t in got) else "")
                problems.append(f"{where}: '{key}': '{part}' is not a table{hint}")
                return
            d = d.setdefault(part, {})
            continue
        name, idx = m.groups()
        pre = ".".join(parts[:depth] + [name])
        cur = d.get(name)
        if pre not in INDEXABLE or not (cur is None or isinstance(cur, (dict, list))):
            problems.append(f"{where}: '{key}': '{pre}' is not an array of tables (indices "
                            f"apply to {', '.join(INDEXABLE)})")
            return
        tables = [cur] if isinstance(cur, dict) else list(cur or [])
        n = len(tables)
        if n == 0:
            problems.append(f"{where}: '{key}': the case has 0 [[{pre}]] tables: give the "
                            f"whole array instead, --set '{pre}=[{{...}}, ...]'")
            return
        if not (idx.isdigit() and int(idx) < n):
            problems.append(f"{where}: '{key}': [{idx}] is not an index of the {n} [[{pre}]] "
                            f"tables (indices 0 to {n - 1}, e.g. {pre}[0])")
            return
        k = int(idx)
        if last:
            tables[k] = value
        elif not isinstance(tables[k], dict):
            problems.append(f"{where}: '{key}': '{pre}[{k}]' is not a table")
            return
        d[name] = tables  # a single table becomes the array of one it stands for
        if last:
            return
        d = tables[k]


def normal_overrides(overrides) -> dict:
    """``overrides`` as a dict: a mapping, or ``["key=value", ...]`` / ``[(key, value), ...]``."""
    if overrides is None:
        return {}
    if hasattr(overrides, "items"):
        items = list(overrides.items())
    elif isinstance(overrides, (list, tuple)):
        items = [parse_override(o) if isinstance(o, str) else tuple(o) for o in overrides]
    else:
        raise TypeError(f"load_case overrides must be a dict of dotted key -> value or a list "
                        f"of 'key=value' strings, got {type(overrides).__name__}")
    for item in items:
        if len(item) != 2 or not isinstance(item[0], str):
            raise TypeError(f"load_case override {item!r} is not a (dotted key, value) pair")
    return dict(items)


MAX_TEXT_BYTES = 4 << 30  # an input file larger than this is a mistake (a device, a dump)


def read_input_bytes(file, what="case file") -> bytes:
    """The bytes of an input file: a regular file below :data:`MAX_TEXT_BYTES`, or an
    OSError (``/dev/zero`` or a FIFO would otherwise be read until memory runs out)."""
    import errno
    import os
    import stat
    st = os.stat(file)
    if not stat.S_ISREG(st.st_mode):
        raise OSError(errno.EINVAL, f"not a regular file (a {what} must be one)")
    if st.st_size > MAX_TEXT_BYTES:
        raise OSError(errno.EFBIG, f"{st.st_size / 1e9:.3g} GB, more than a {what} can be "
                      f"({MAX_TEXT_BYTES / 1e9:.3g} GB)")
    return Path(file).read_bytes()


def read_text_file(file, what="case file") -> str:
    """UTF-8 text of ``file`` (a UTF-8 BOM is dropped); a :class:`CaseError` otherwise."""
    try:
        data = read_input_bytes(file, what)
    except OSError as exc:
        raise CaseError(f"{file}: the {what} cannot be read: {exc.strerror or exc}") from None
    return decode_text(data, file, what)


def decode_text(data: bytes, file, what="case file") -> str:
    """``data`` decoded as UTF-8 (a BOM is dropped), or a :class:`CaseError` naming the byte."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise CaseError(f"{file}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line}, "
                        f"column {col}): save the {what} as UTF-8") from None


MASS_RANGE = (1e-30, 1e30)  # kg: a float resolves every force, acceleration and energy


def contact_scales(law, m_min, r_min, case, f, problems, i=0, moving=True):
    """``law.critical(m_min)``, or None with one problem line when the numbers cannot work.

    Parameters
    ----------
    law : fvdem.particles.contact.ContactLaw
    m_min : float, mass of the lightest free grain, kg
    r_min : float, its radius, m
    case : the case being loaded (``contact``, ``particles``, ``time`` sections)
    f : str, the case file, for messages
    problems : list, receives one line per problem
    i : int, index of the lightest grain, for messages
    moving : bool, some grains are free (with every grain fixed no contact moves, so the
        dashpot cannot destabilise the step)
    """
    c, p = case.contact, case.particles
    if not MASS_RANGE[0] <= m_min <= MASS_RANGE[1]:
        problems.append(f"{f}: the lightest grain ({i}: radius {r_min:.4g} m, "
                        f"'particles.density' = {p.density:g} kg/m^3) has mass {m_min:.4g} kg; "
                        f"the grains' radius (m) and density (kg/m^3) must give masses in "
                        f"[{MASS_RANGE[0]:g}, "
                        f"{MASS_RANGE[1]:g}] kg ('particles.diameter', 'particles.density', "
                        "the radius column of 'particles.file')")
        return None
    try:
        crit = law.critical(m_min, r_min)
    except (OverflowError, ZeroDivisionError, ValueError):
        crit = None
    if crit is None or not all(math.isfinite(crit[k]) and crit[k] >= 0 for k in ("t_c", "zeta")) \
            or crit["t_c"] <= 0:
        if c.model == "hertz":
            problems.append(f"{f}: [contact] 'youngs_modulus' = {c.youngs_modulus:g} Pa with "
                            f"the lightest grain (mass {m_min:.4g} kg, radius {r_min:.4g} m) "
                            "gives no finite contact time: use a modulus that a float resolves")
            return None
        problems.append(f"{f}: [contact] 'stiffness' = {c.stiffness:g} N/m, 'damping' = "
                        f"{c.damping!r} kg/s with the lightest grain's mass {m_min:.4g} kg give "
                        "no finite contact time: use a stiffness and damping that a float "
                        "resolves (zeta = eta / (2 sqrt(k m*)) below ~10)")
        return None
    eta = law.eta + law.c_zeta * math.sqrt(crit["k"] * crit["m_eff"])
    dt = case.time.dt if not isinstance(case.time.dt, str) else crit["t_c"] / \
        case.time.steps_per_contact
    if moving and eta * dt > 2.0 * crit["m_eff"] and dt > crit["t_c"] / 10.0:
        # the step itself is too long: the time.dt check (after this) names the cause
        return crit
    if moving and eta * dt > 2.0 * crit["m_eff"]:
        problems.append(f"{f}: 'contact.damping' = {c.damping!r} kg/s damps the lightest pair "
                        f"(m* = {crit['m_eff']:.4g} kg) in {crit['m_eff'] / eta:.4g} s, less "
                        f"than half a step dt = {dt:.4g} s: the dashpot would make the explicit "
                        f"step unstable (zeta = {crit['zeta']:.4g}); lower 'contact.damping' "
                        f"below {2.0 * crit['m_eff'] / dt:.4g} kg/s or use 'contact.restitution'")
        return None
    return crit
