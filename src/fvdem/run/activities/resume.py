"""Resuming a run from its checkpoints: exactly, or on purpose with changed settings.

``Simulation(case, resume=True)`` (``fvdem run CASE --resume``) restores the newest
checkpoint that reads back intact (:func:`fvdem.io.checkpoint.latest_good_checkpoint`;
a damaged newer one is skipped with a warning, and renamed ``*.npz.bad`` while the
case lock is held). The checkpoint must hold the case's grains, and its physics
fingerprint (``meta["physics"]``, :func:`fvdem.case.physics_fingerprint`) must equal
the case's: a changed key is refused with a :class:`~fvdem.errors.CaseError` naming
each key with both values and its unit, so a resumed run is always the exact
continuation of the run it resumes.

``changed=True`` (``--resume --changed``) continues from the checkpoint with the
case as it is now on purpose, e.g. a smaller ``time.dt`` after a blow-up: the log
and a warning list the changed keys and say that the run is no longer an exact
continuation. A new ``dt`` keeps the time: the step counter continues at
``time / dt`` (rounded up to a whole step when the time is not one, which the log
says); a new ``particles.density`` gives the grains their new masses. Keys whose
state the checkpoint could not fit (:data:`FIXED`: the grains, the gas model and
its mesh, the domain) cannot change.
"""

from __future__ import annotations

import json
import math
import shlex

import numpy as np

from fvdem.errors import CaseError
from fvdem.io import checkpoint as ckio
from fvdem.run.activities.gasview import view_from

__all__ = ["FIXED", "case_time", "continue_command", "continue_line",
           "overwrite_command", "resume", "resume_command", "toml_inline"]

#: keys a checkpoint's state cannot follow: refused even with ``changed=True``
FIXED = ("particles.count", "particles.free", "particles.radii_sha256", "fluid.model",
         "fluid.cells", "domain.size", "domain.origin")


def resume_command(case, changed=False, extra=None) -> str:
    """The shell command that continues a run of ``case``, its ``--set`` overrides included.

    Parameters
    ----------
    case : fvdem.Case
    changed : bool, add ``--changed`` (continue with changed settings)
    extra : dict, more overrides (they replace the case's own of the same key)
    """
    return _command(case, ["--resume"] + (["--changed"] if changed else []), extra)


def _verdict(case):
    """What ``fvdem run CASE --resume`` would answer now, found as :func:`resume` finds it:
    ``(kind, text, command)`` with ``kind`` one of ``"resume"`` (accepted as it is),
    ``"changed"`` (needs ``--changed``), ``"extend"`` (finished: needs a later
    ``time.end`` to run on; its command, accepted, ends at once), ``"none"`` (no readable
    checkpoint) and ``"cannot"`` (another case's grains, or a key the state cannot
    follow); ``command`` is the one that is accepted, or None."""
    from fvdem.case.load import fingerprint_changes, physics_fingerprint
    from fvdem.errors import FvdemError
    try:
        path, arrays, meta, _ = ckio.latest_good_checkpoint(case.path / "checkpoints")
    except (FvdemError, OSError):
        path = None
    if path is None:
        return "none", "that run left no readable checkpoint to continue from", None
    if _foreign(meta, case):
        return "cannot", (f"the newest checkpoint, {path.name}, was written by a run of "
                          f"another case ({meta['origin'].get('case')}): move it out of "
                          "checkpoints/ to continue this case's own run"), None
    ps = arrays.get("particles") or {}
    radii = np.asarray(case.initial["radius"])
    fixed0 = np.asarray(case.initial.get("fixed", np.zeros(len(radii), bool)), bool)
    if "radius" in ps and not same_grains({"fixed": fixed0, **ps}, radii, fixed0,
                                          bool(getattr(case, "inserts", None))):
        return "cannot", (f"that run ({path.name}) holds {len(ps['radius'])} grains that differ "
                          f"from the case's {len(radii)} (number, radii or fixed grains): it "
                          "cannot be continued with this case"), None
    then = meta.get("physics")
    lines = fingerprint_changes(then, physics_fingerprint(case)) if then is not None else []
    fixed = [ln for ln in lines if ln.split(":", 1)[0] in FIXED]
    if fixed:
        return "cannot", ("that run cannot be continued with the case as it is now "
                          f"({'; '.join(fixed)}: its state cannot follow)"), None
    t_then = float(meta.get("time", 0.0))
    if t_then > 0 and t_then >= case.time.end * (1.0 - 1e-12):
        cmd = _command(case, ["--resume"] + (["--changed"] if lines else []),
                       drop=("time.end",))
        differs = (f"; the case also differs from it ({'; '.join(lines)}), hence --changed"
                   if lines else "")
        return "extend", (f"that run already reached t = {case_time(case, t_then)} >= "
                          f"time.end = {case_time(case, case.time.end)}, so a plain --resume "
                          f"has nothing to do; to extend it, resume with a later end: `{cmd} "
                          f"--set time.end=LATER` (in the case's time unit; Python: "
                          f"Simulation(case, resume=True) with a later time.end){differs}"), \
            _command(case, ["--resume"] + (["--changed"] if lines else []))  # accepted: ends
    if lines:
        cmd = resume_command(case, changed=True)
        return "changed", ("the case differs from that run "
                           f"({'; '.join(lines)}), so a plain --resume is refused; to continue "
                           f"it from t = {case_time(case, t_then)} with the new settings (no "
                           f"longer an exact continuation): `{cmd}`"), cmd
    cmd = resume_command(case)
    return "resume", (f"to continue that run: `{cmd}` (Python: Simulation(case, "
                      "resume=True))"), cmd


def case_time(case, t: float) -> str:
    """A simulated time ``t`` (s) as the case gives its times: ``0.0204514 s``, or for a
    ``units = "darcy"`` case ``14 tau (0.0204514 s)``."""
    tau = (getattr(case, "scales", None) or {}).get("tau")
    if getattr(getattr(case, "info", None), "units", None) == "darcy" and tau:
        return f"{t / tau:.6g} tau ({t:.6g} s)"
    return f"{t:.6g} s"


def continue_line(case) -> str:
    """The "to continue that run" line of a refusal to start beside an earlier run: the
    ``--resume`` command when it would succeed, otherwise why not and what would.

    The newest readable checkpoint is compared with ``case`` as :func:`resume` would
    compare it (grains, physics fingerprint, time against ``time.end``), so the line
    never proposes a command that is refused in turn.
    """
    return _verdict(case)[1]


def continue_command(case) -> str:
    """The full command that carries on with ``case`` after a failure, checked to be
    accepted now: the ``--resume`` command (with ``--changed`` when that is what resuming
    needs) when a checkpoint of it can be resumed; else
    ``--overwrite`` when the case holds an earlier run's outputs; else the plain run
    (a case that never wrote a checkpoint)."""
    from fvdem.io.casedir import existing_outputs
    kind, _, cmd = _verdict(case)
    if cmd is not None:
        return cmd
    return overwrite_command(case) if existing_outputs(case.path) else _command(case, [])


def overwrite_command(case) -> str:
    """The shell command that deletes a case's outputs and runs it again from t = 0."""
    return _command(case, ["--overwrite"])


def _command(case, flags, extra=None, drop=()) -> str:
    args = ["fvdem", "run", str(case.path), *flags]
    over = {**(getattr(case, "overrides", None) or {}), **(extra or {})}
    over = {k: v for k, v in over.items() if k not in drop}
    for k, v in over.items():
        args += ["--set", f"{k}={toml_inline(v)}"]
    return shlex.join(args)


def toml_inline(value) -> str:
    """``value`` as a one-line TOML literal that ``--set`` reads back to the same value
    (arrays and inline tables included: ``[{fill = "hex", box = [0.0, 0.0, 0.1, 0.1]}]``)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0
                                                                          else "-inf"))
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_inline(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_inline(v) for v in value) + "]"
    return json.dumps(str(value))


def _key(k) -> str:
    k = str(k)
    return k if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii() \
        else json.dumps(k)


def same_grains(ps, radius, fixed, inserted=False) -> bool:
    """Whether a checkpoint's grains ``ps`` are the case's (``radius``, ``fixed``), or a
    subset of them by id (an outlet removed the others); with ``inserted``
    (``[[particles.insert]]``) also free grains of ids beyond the case's, each once."""
    r = np.asarray(ps["radius"])
    if r.shape == np.shape(radius) and not inserted:
        return np.array_equal(r, radius) and np.array_equal(ps["fixed"], fixed)
    ids = np.asarray(ps.get("id", []), dtype=np.int64)
    n0 = len(radius)
    old = ids < n0
    if inserted:  # grains inserted during the run: free, ids above the case's, unique
        new = ~old
        if ids.size != r.size or np.unique(ids).size != ids.size or \
                np.asarray(ps["fixed"], bool)[new].any():
            return False
        ids, r, fx = ids[old], r[old], np.asarray(ps["fixed"])[old]
        if ids.size == n0:
            return np.array_equal(r, radius) and np.array_equal(fx, fixed)
        ps = {"id": ids, "radius": r, "fixed": fx}
    return (ids.size == r.size and r.size < n0 and bool(np.all(np.diff(ids) > 0))
            and ids.min(initial=0) >= 0 and ids.max(initial=-1) < n0
            and np.array_equal(r, np.asarray(radius)[ids])
            and np.array_equal(ps["fixed"], np.asarray(fixed)[ids]))


def _foreign(meta, case) -> bool:
    """Whether a checkpoint's ``meta`` says another case's run wrote it: its case folder
    and its initial grains both differ from ``case``'s (False for a checkpoint written
    before fvdem recorded them)."""
    was = meta.get("origin")
    if not isinstance(was, dict):
        return False
    from fvdem.run.activities.checkpointer import origin
    now = origin(case)
    return was.get("case") != now["case"] and was.get("initial_sha256") != now["initial_sha256"]


def _check_origin(path, meta, sim, changed) -> None:
    """Refuse a checkpoint written by a run of another case (its directory and its
    initial grains both differ), naming it and the step and time its contents hold."""
    if not _foreign(meta, sim.case):
        return
    was = meta["origin"]
    what = (f"{path}: was written by a run of another case ({was.get('case')}, at step "
            f"{meta.get('step')}, t = {case_time(sim.case, float(meta.get('time', 0.0)))}, "
            "as its contents say): its grains started elsewhere than this case's")
    if changed:
        sim.note("warning", f"{what}; continuing from it on purpose (--changed)")
        return
    raise CaseError(f"{what}, so its series and this case's do not continue each other; "
                    "move it out of checkpoints/ (this case's own checkpoints are then used), "
                    "or continue from it on purpose with "
                    f"`{resume_command(sim.case, changed=True)}`")


def _check_grains(path, arrays, sim):
    ps, p = arrays["particles"], sim.particles
    if not same_grains(ps, p.radius, p.fixed, bool(getattr(sim.case, "inserts", None))):
        raise CaseError(f"{path}: holds {len(ps['radius'])} grains that differ from the "
                        f"case's {p.n} (number, radii or fixed grains); resume needs the case "
                        "the checkpoint was written with (or start again with --overwrite)")


def _physics(path, meta, sim, changed):
    """The changed-key lines; refuses what may not change."""
    from fvdem.case.load import fingerprint_changes, physics_fingerprint
    then = meta.get("physics")
    if then is None:  # a checkpoint without a fingerprint: compare dt at least
        if abs(meta["dt"] - sim.dt) <= 1e-15 * sim.dt:
            return []
        lines = [f"time.dt: {meta['dt']!r} -> {sim.dt!r} s"]
    else:
        lines = fingerprint_changes(then, physics_fingerprint(sim.case))
    fixed = [ln for ln in lines if ln.split(":", 1)[0] in FIXED]
    if fixed:
        raise CaseError([f"{path}: these settings differ from the checkpoint's and its state "
                         "cannot follow them, even with --changed:"] + [f"  {ln}" for ln in fixed]
                        + ["restore them, or start again with --overwrite"])
    if lines and not changed:
        over = meta.get("overrides") or {}
        was = " ".join(f"--set {k}={toml_inline(v)}" for k, v in over.items()) or \
            "no --set options"
        auto = ("; time.dt follows the [output] intervals when dt = \"auto\" (they must "
                "be whole numbers of steps): keep the intervals to keep dt"
                if any(ln.startswith("time.dt:") for ln in lines)
                and getattr(sim.case, "raw", {}).get("time", {}).get("dt", "auto") == "auto"
                else "")
        raise CaseError([f"{path}: the case's physics changed since this checkpoint was "
                         f"written (it was written with {was}){auto}:"]
                        + [f"  {ln}" for ln in lines] + [
            "resume needs the same case and --set options; to continue from this state with "
            f"the new settings (no longer an exact continuation): "
            f"`{resume_command(sim.case, changed=True)}`"])
    return lines


def _new_step(sim, t0, dt_old):
    """Continue at the same time with the case's dt: the step counter becomes t0 / dt."""
    r = t0 / sim.dt
    k = round(r)
    whole = abs(r - k) <= 1e-9 * max(r, 1.0)
    sim.step_count = int(k if whole else math.ceil(r))
    sim.note("warning", f"dt changed from {dt_old!r} s to {sim.dt!r} s: the run continues at "
             f"step {sim.step_count}" + (f" (t = {sim.output_time!r} s)" if whole else
                                         f", t = {sim.time!r} s ({sim.time - t0:.3g} s after "
                                         f"the checkpoint's t = {t0!r} s: the next whole step)"))


def resume(sim, changed=False, quarantine=False) -> None:
    """Restore ``sim`` from the newest good checkpoint of its case directory.

    Parameters
    ----------
    sim : fvdem.Simulation
    changed : bool, continue although the physics changed (logged; not exact)
    quarantine : bool, rename damaged newer checkpoints ``*.npz.bad`` (lock held)

    Raises
    ------
    fvdem.CaseError
        No checkpoint; other grains; changed physics (without ``changed``); a key of
        :data:`FIXED` changed.
    fvdem.errors.CheckpointError
        Checkpoints exist but none reads back intact.
    """
    from fvdem.run.activities.checkpointer import restore
    d = sim.case.path / "checkpoints"
    path, arrays, meta, skipped = ckio.latest_good_checkpoint(d, quarantine=quarantine)
    if path is None:
        from fvdem.io.casedir import existing_outputs
        raise CaseError(f"{d}: no checkpoint to resume from; start the run without --resume"
                        + (" (with --overwrite: the case holds an earlier run's outputs)"
                           if existing_outputs(sim.case.path) else ""))
    for bad, why in skipped:
        sim.note("warning", f"{bad}: skipped, {why}" + ("; renamed *.npz.bad" if quarantine
                                                        else "")
                 + f"; resuming from the newest good checkpoint, {path.name} (t = "
                 f"{meta['time']:.6g} s)")
    _check_origin(path, meta, sim, changed)
    _check_grains(path, arrays, sim)
    lines = _physics(path, meta, sim, changed)
    restore(sim, arrays, meta)
    if lines:
        sim.note("warning", f"continuing from {path} (t = {meta['time']:.6g} s) with changed "
                 "settings: " + "; ".join(lines) + ". This is no longer an exact continuation "
                 "of the run that wrote the checkpoint")
        keys = {ln.split(":", 1)[0] for ln in lines}
        if "particles.density" in keys:
            _new_masses(sim)
        if meta["dt"] != sim.dt:
            _new_step(sim, float(meta["time"]), meta["dt"])
    sim.fluid_view = view_from(sim.fluid, arrays.get("gas_outputs"), meta.get("gas_outputs"),
                               meta.get("gas_diagnostics")) or sim.fluid
    sim.resumed_from = path
    sim.resumed_series = meta.get("series")  # what the writers check their files against


def _new_masses(sim):
    p = sim.particles
    p.density = float(sim.case.particles.density)
    p.mass[...] = (4.0 / 3.0) * np.pi * p.radius ** 3 * p.density
    inertia = getattr(p, "inertia", None)
    if isinstance(inertia, np.ndarray):
        inertia[...] = 0.4 * p.mass * p.radius ** 2
