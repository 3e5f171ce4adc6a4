"""``fvdem new NAME --from CASE --at TIME``: a new case from the state of another case's
output (the state's format and its use at start: :mod:`fvdem.io.state`)."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np

from fvdem.errors import CaseError
from fvdem.io.state import STATE_DIR

__all__ = ["new_from_state"]


def _pick_output(r, src, time):
    times = r.times
    if times.size == 0:
        raise CaseError(f"{src}: no VTK output to start from (run it first: fvdem run {src})")
    k = r.index(time)
    spacing = float(np.min(np.diff(times))) if times.size > 1 else 0.0
    if abs(times[k] - time) > 0.5 * spacing + 1e-9 * max(1.0, abs(time)):
        raise CaseError(f"{src}: --at {time:g} s is outside its outputs (t = {times[0]:g} to "
                        f"{times[-1]:g} s, every {spacing:g} s)")
    return k, float(times[k])


def check_copy(src: Path, dst: Path) -> None:
    """The refusals of ``fvdem new NAME --from CASE`` (with or without ``--at``): CASE must
    hold a case.toml, NAME must not exist and must not lie inside CASE (a copy into itself
    never ends); CaseError otherwise."""
    if not (src / "case.toml").is_file():
        raise CaseError(f"{src}: no case.toml to copy (give a case directory with --from)")
    if dst.exists():
        raise CaseError(f"{dst}: already exists; choose a new name")
    inside = dst.resolve()
    if inside == src.resolve() or src.resolve() in inside.parents:
        raise CaseError(f"{dst}: is inside the case it would copy ({src}); copying a folder "
                        "into itself never ends: give a NAME outside it, e.g. "
                        f"`fvdem new {src.resolve().parent / (src.resolve().name + '-copy')} "
                        f"--from {src}`")


def new_from_state(src, dst, time) -> list[str]:
    """Make case ``dst`` from case ``src`` with the grains (and gas) of its output at
    ``time`` (s; the nearest output). Returns the lines to print."""
    from fvdem.case.load import load_case
    from fvdem.io.casedir import OUTPUTS
    from fvdem.io.lock import LOCK_NAME
    from fvdem.io.read import read
    from fvdem.schema.units import file_scale
    src, dst = Path(src), Path(dst)
    check_copy(src, dst)
    if not (isinstance(time, (int, float)) and math.isfinite(time)):
        raise CaseError(f"--at {time!r}: must be an output time of {src} in s")
    case = load_case(src)
    r = read(src)
    k, t = _pick_output(r, src, float(time))
    g = r.particles(k)
    ls, vs = file_scale(case.scales)
    cols = {"x": g["position"][:, 0] / ls, "y": g["position"][:, 1] / ls,
            "vx": g["velocity"][:, 0] / vs, "vy": g["velocity"][:, 1] / vs,
            "radius": g["radius"] / ls, "fixed": g["fixed"].astype(int),
            "omega": g.get("angular_velocity", np.zeros(len(g["radius"]))) * ls / vs}
    state = {"file": f"{STATE_DIR}/particles.csv", "case": str(src.resolve()), "time": t,
             "model": case.fluid.model}
    gas = None
    if case.fluid.model != "none" and r._index("fluid"):
        f = r.fluid(k)
        if "pressure" in f and "gas_velocity" in f:
            gas = {"pressure": np.asarray(f["pressure"], float),
                   "gas_velocity": np.asarray(f["gas_velocity"], float)}
            state["gas"] = f"{STATE_DIR}/fluid.npz"
            state["cells"] = [int(c) for c in case.fluid.cells]
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(*OUTPUTS, LOCK_NAME, STATE_DIR))
    (dst / STATE_DIR).mkdir()
    names = list(cols)
    rows = np.column_stack([cols[c] for c in names])
    with open(dst / state["file"], "w", encoding="utf-8") as fh:
        fh.write(", ".join(names) + "\n")
        for row in rows:
            fh.write(", ".join(repr(float(v)) if j != 5 else str(int(v))
                               for j, v in enumerate(row)) + "\n")
    if gas is not None:
        np.savez(dst / state["gas"], **gas)
    _set_state_key(dst / "case.toml", state)
    lines = [f"fvdem: created {dst} from {src} at its output t = {t:g} s: "
             f"{len(rows)} grains in {state['file']}"
             + (f", gas fields ({case.fluid.model}) in {state['gas']}" if gas is not None else
                ", no gas state (the case has no gas output)")]
    load_case(dst)  # the new case loads (grains on spring walls within max_initial_overlap)
    return lines


def _toml_value(v) -> str:
    """``v`` as one line of TOML (tomli_w writes arrays over several lines)."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    import tomli_w
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


def _set_state_key(file: Path, state: dict) -> None:
    """Set ``particles.state`` in ``file``, keeping the user's text and comments: a line
    after the ``[particles]`` header (replacing a ``state = ...`` line there); the whole
    table rewritten only when the file has no such header."""
    import tomllib
    text = file.read_text(encoding="utf-8")
    inline = "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in state.items()) + " }"
    line = f"state = {inline}  # written by fvdem new --from --at: the state to start from"
    lines = text.splitlines()
    head = next((i for i, s in enumerate(lines) if re.fullmatch(r"\s*\[particles\]\s*(#.*)?", s)),
                None)
    if head is not None:
        end = next((i for i in range(head + 1, len(lines))
                    if re.match(r"\s*\[", lines[i])), len(lines))
        lines = [s for i, s in enumerate(lines)
                 if not (head < i < end and re.match(r"\s*state\s*=", s))]
        lines.insert(head + 1, line)
        new = "\n".join(lines) + "\n"
    else:
        import tomli_w
        raw = tomllib.loads(text)
        raw.setdefault("particles", {})["state"] = state
        new = tomli_w.dumps(raw)
    tomllib.loads(new)  # still TOML
    file.write_text(new, encoding="utf-8")
