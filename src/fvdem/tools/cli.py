"""Command line: ``fvdem run | check | new | clean | plot | snapshot | sweep | compare``
(docs/architecture.md).

A bad case exits with status 2 and one line per problem; no traceback unless
``--debug``. Every other failure is one line too, with the exit status of its kind
(:mod:`fvdem.errors`, docs/reliability.md): 3 output/OS, 4 numerical, 5 case busy,
128 + n stopped by signal n, 1 internal error.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import warnings
from pathlib import Path

from fvdem.errors import (EXIT_INTERNAL, EXIT_OUTPUT, CaseError, FvdemError, FvdemWarning,
                          output_error)
from fvdem.io.casedir import OUTPUTS, RUN_OUTPUTS, remove_outputs

#: what ``fvdem new`` leaves behind besides the run outputs: what studies and plots write
NOT_COPIED = ("figures", "results", "__pycache__")


def _overrides(sets):
    from fvdem.case.load import parse_override
    out = {}
    for s in sets or ():
        k, v = parse_override(s)
        out[k] = v
    return out


def set_threads(n):
    """``--threads N``: numba's thread count for this process (1 <= N <= NUMBA_NUM_THREADS)."""
    import numba
    top = numba.config.NUMBA_NUM_THREADS
    if n is None:
        return
    if not 1 <= n <= top:
        raise CaseError(f"--threads {n}: must be between 1 and {top} (the threads numba "
                        "started with; set the environment variable NUMBA_NUM_THREADS "
                        "before starting fvdem for more)")
    numba.set_num_threads(n)


def _preflight(case, a):
    """Refuse at once what Simulation.run() would refuse after building the models: a
    case in use by a live run (exit 5), a fresh run beside an earlier run's outputs (2).
    Simulation checks again under the lock; this only saves the wait."""
    from fvdem.run.activities.resume import continue_line, overwrite_command
    from fvdem.io.casedir import refuse_existing
    from fvdem.io.lock import CaseLock
    CaseLock(case.path).check()
    if not a.resume and not a.overwrite:
        refuse_existing(case.path, lambda: continue_line(case), overwrite_command(case))


class _LateSignals:
    """SIGTERM/SIGUSR1 handlers under the run's own (which it gives back when it ends): a
    second signal that arrives after the run stopped for a first one, while the process
    exits, is ignored, so the exit status is the first's (128 + n) and not the default
    action's; before or without an interruption they act as the default (the process
    ends at once, as before the run had installed anything)."""

    def __init__(self, sim):
        import signal
        self.sim, self.old = sim, {}
        for s in (signal.SIGTERM, signal.SIGUSR1):
            try:
                self.old[s] = signal.signal(s, self._on)
            except (ValueError, OSError):  # not the main thread
                break

    def _on(self, signum, frame):
        import os
        import signal
        if getattr(self.sim, "_interrupt", 0):
            return  # stopping for an earlier signal: its checkpoint is written
        old = self.old.get(signum)
        signal.signal(signum, old if old is not None else signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    def restore(self):
        import signal
        for s, old in self.old.items():
            try:
                signal.signal(s, old)
            except (ValueError, OSError, TypeError):
                pass
        self.old = {}


def cmd_run(a):
    from fvdem.case.load import load_case
    from fvdem.errors import RESUME_HINT, OutputError, with_resume
    if a.resume and a.overwrite:
        raise CaseError("--resume and --overwrite exclude each other: --resume continues the "
                        "earlier run, --overwrite deletes it and starts again")
    if a.changed and not a.resume:
        raise CaseError("--changed needs --resume: it continues from the newest checkpoint "
                        "with the case's changed settings")
    set_threads(a.threads)
    case = load_case(a.case, _overrides(a.set))
    try:
        return _run_case(case, a)
    except OutputError as exc:  # a writer's placeholder: the command that is accepted now
        if RESUME_HINT not in exc.reason:
            raise
        from fvdem.run.activities.resume import continue_command
        raise with_resume(exc, continue_command(case)) from exc


def _run_case(case, a):
    from fvdem.run.activities.resume import case_time, continue_command
    from fvdem.errors import Interrupted
    from fvdem.run.simulation import Simulation
    _preflight(case, a)
    sim = Simulation(case, resume=a.resume, progress="lines" if a.no_progress else True,
                     command=["fvdem", *sys.argv[1:]] if a.argv is None else a.argv,
                     overwrite=a.overwrite, changed=a.changed)
    late = _LateSignals(sim)
    try:
        sim.run()
    except Interrupted as exc:
        print(f"fvdem: {exc}", file=sys.stderr)
        return exc.exit_status  # the late handlers stay: a second signal changes nothing
    except KeyboardInterrupt:  # a second Ctrl-C: stop at once, no checkpoint
        print("fvdem: stopped by a second Ctrl-C; to carry on from the last checkpoint: "
              f"`{continue_command(case)}`", file=sys.stderr)
        return 130
    finally:
        if not sim._interrupt:
            late.restore()
    reached = sim.stop_reason.startswith(("reached time.end", "already past"))
    end = f"time.end = {case_time(case, sim.end_time)}"
    how = ("reached" if sim.stop_reason.startswith("reached time.end") else
           f"already past {end} (a resumed run is not shortened): stays at"
           if sim.stop_reason.startswith("already past") else
           f"stopped ({sim.stop_reason}) at")
    print(f"fvdem: {case.path}: {how} t = {case_time(case, sim.time)}"
          + (f" ({end})" if how == "reached" else "")
          + f"; output in {case.path / 'VTK'} and {case.path / 'postProcessing'}")
    if a.resume and reached and sim._steps_run == 0:
        from fvdem.run.activities.resume import _command
        print(f"fvdem: that run had already reached {end}: nothing was run; to extend it: "
              f"`{_command(case, ['--resume'], drop=('time.end',))} --set time.end=LATER` "
              "(LATER in the case's time unit)", file=sys.stderr)
    return 0


def cmd_check(a):
    from fvdem.case.load import load_case
    from fvdem.tools.check import check_report
    case = load_case(a.case, _overrides(a.set))
    for line in check_report(case, full=getattr(a, "full", False),
                             reproducible=getattr(a, "reproducible", False)):
        print(line)
    print("check     OK")
    return 0


def cmd_new(a):
    src = Path(a.from_case)
    dst = Path(a.name)
    if getattr(a, "at", None) is not None:  # start from CASE's state at that output time
        from fvdem.tools.state import new_from_state
        for line in new_from_state(src, dst, a.at):
            print(line)
        return 0
    from fvdem.tools.state import check_copy
    check_copy(src, dst)
    from fvdem.io.lock import LOCK_NAME  # a running source case's lock stays with it
    # the outputs of runs, plots and studies (figures/, results/) stay with the source; the
    # copy is made beside dst and renamed into place, so a copy stopped half-way (Ctrl-C, a
    # full disk) never leaves a dst that looks whole and blocks the next `fvdem new`
    import os
    import uuid
    dst.parent.mkdir(parents=True, exist_ok=True)
    part = dst.parent / f".{dst.name}.copying-{uuid.uuid4().hex[:8]}"
    try:
        shutil.copytree(src, part, ignore=shutil.ignore_patterns(
            *OUTPUTS, *NOT_COPIED, LOCK_NAME, ".*.deleting-*", ".*.copying-*"))
        os.rename(part, dst)
    except BaseException:
        shutil.rmtree(part, ignore_errors=True)
        raise
    print(f"fvdem: created {dst} from {src}")
    return 0


def cmd_clean(a):
    from fvdem.io.lock import CaseLock
    cdir = Path(a.case)
    if not (cdir / "case.toml").is_file():
        raise CaseError(f"{cdir}: not a case directory (no case.toml)")
    with CaseLock(cdir, command=f"fvdem clean {cdir}") as lock:  # a live run: LockError, 5
        for sub in OUTPUTS[len(RUN_OUTPUTS):]:  # a live sweep's or compare's runs too
            top = cdir / sub
            if top.is_dir() and not top.is_symlink():
                for d in (top, *sorted(p for p in top.iterdir() if p.is_dir())):
                    CaseLock(d).check()
        if lock.takeover:
            print(f"fvdem: {lock.takeover}", file=sys.stderr)
        removed = remove_outputs(cdir)
    print(f"fvdem: removed {', '.join(removed) if removed else 'nothing'} from {cdir}")
    return 0


def cmd_plot(a):
    from fvdem.tools.plot import monitor_plots
    for path in monitor_plots(a.case, a.output):
        print(path)
    return 0


def cmd_snapshot(a):
    import math

    from fvdem.tools.snapshot import snapshot
    if a.time is not None and not math.isfinite(a.time):
        raise CaseError(f"--time {a.time}: must be a finite simulated time in s (the nearest "
                        "output is drawn; leave it out for the last)")
    print(snapshot(a.case, a.time, a.field, a.output))
    return 0


def build_parser():
    ap = argparse.ArgumentParser(prog="fvdem", description="Grains in a gas in 2-D: DEM + "
                                 "Darcy / SIMPLE gas models on a staggered mesh.")
    from fvdem.version import __version__
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    ap.add_argument("--version", action="version", version=f"fvdem {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case directory")
    r.add_argument("case")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a case key, e.g. --set time.end=0.5")
    r.add_argument("--resume", action="store_true",
                   help="continue from the newest good checkpoint")
    r.add_argument("--overwrite", action="store_true",
                   help="delete the outputs of an earlier run (VTK, series, checkpoints, log) "
                        "and start again")
    r.add_argument("--changed", action="store_true",
                   help="with --resume: continue although the physics changed (e.g. a "
                        "smaller time.dt after a blow-up); no longer an exact continuation")
    r.add_argument("--no-progress", action="store_true",
                   help="no progress bar: the log lines go to stdout instead")
    r.add_argument("--threads", type=int, metavar="N",
                   help="numba threads for the DEM kernels (default: all cores)")
    r.set_defaults(func=cmd_run, argv=None)
    c = sub.add_parser("check", help="validate a case and print its time scales and estimates")
    c.add_argument("case")
    c.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a case key as fvdem run does, e.g. --set time.end=0.5")
    c.add_argument("--full", action="store_true",
                   help="build the gas model for its report even on a large mesh")
    c.add_argument("--reproducible", action="store_true",
                   help="leave out what depends on this machine or on earlier outputs (run-time "
                        "estimate, memory, disk), as the samples in docs/ do")
    c.set_defaults(func=cmd_check)
    n = sub.add_parser("new", help="copy a case directory without its outputs")
    n.add_argument("name")
    n.add_argument("--from", dest="from_case", required=True, metavar="CASE",
                   help="the case directory to copy")
    n.add_argument("--at", type=float, metavar="TIME",
                   help="start from CASE's grains (and gas) at its output nearest TIME "
                        "(s, SI also in a darcy-units case: the times of fvdem.read)")
    n.set_defaults(func=cmd_new)
    k = sub.add_parser("clean", help="remove a case's outputs")
    k.add_argument("case")
    k.set_defaults(func=cmd_clean)
    p = sub.add_parser("plot", help="PNG monitor plots of a case's series into CASE/plots")
    p.add_argument("case")
    p.add_argument("--output", metavar="DIR", help="folder for the PNGs (default CASE/plots)")
    p.set_defaults(func=cmd_plot)
    s = sub.add_parser("snapshot", help="PNG of the grains and a gas field at one output")
    s.add_argument("case")
    s.add_argument("--time", type=float, help="simulated time, s (nearest output; default last)")
    s.add_argument("--field", help="gas field (default pressure; 'none': grains only)")
    s.add_argument("--output", metavar="FILE", help="PNG path (default CASE/plots/...)")
    s.set_defaults(func=cmd_snapshot)
    from fvdem.tools.sweep.cli import add_parser as add_sweep_parser  # fvdem sweep (docs/sweeps.md)
    add_sweep_parser(sub)
    from fvdem.tools.compare.cli import add_parser as add_compare_parser  # docs/compare.md
    add_compare_parser(sub)
    for sp in sub.choices.values():  # `fvdem run CASE --debug` as well as `fvdem --debug run`
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show tracebacks")
    return ap


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, FvdemWarning):
        print(f"warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv=None) -> int:
    """Run the command line; return the exit status (table in :mod:`fvdem.errors`)."""
    ap = build_parser()
    a = ap.parse_args(argv)
    if getattr(a, "cmd", None) == "run" and argv is not None:
        a.argv = ["fvdem", *argv]
    a.command_line = ["fvdem", *(sys.argv[1:] if argv is None else argv)]
    debug = a.debug or "--debug" in (argv or sys.argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", FvdemWarning)
            warnings.showwarning = _show_warning
            return a.func(a)
    except CaseError as exc:
        if debug:
            raise
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return exc.exit_status
    except FvdemError as exc:
        if debug:
            raise
        from fvdem.errors import RESUME_HINT
        text = str(exc)
        if getattr(a, "cmd", None) != "run":  # the placeholder hint is a run's
            text = text.replace(f"then continue with `{RESUME_HINT}`", "then run the command "
                                "again")
        for line in text.splitlines() or [type(exc).__name__]:
            print(f"error: {line}", file=sys.stderr)
        return int(getattr(exc, "exit_status", EXIT_INTERNAL))
    except BrokenPipeError:  # `fvdem check CASE | head`: the reader left, say nothing
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:  # a writer outside fvdem.io.atomic: same message as it gives
        if debug:
            raise
        is_run = getattr(a, "cmd", None) == "run"
        print(f"error: {output_error(exc, resume=None if is_run else '')}", file=sys.stderr)
        return EXIT_OUTPUT
    except MemoryError:
        if debug:
            raise
        print("error: out of memory; `fvdem check CASE` estimates what the case needs "
              "(lower 'fluid.cells', the grain count or the domain size)", file=sys.stderr)
        return EXIT_OUTPUT
    except KeyboardInterrupt:
        if debug:
            raise
        print("fvdem: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug: one line, the traceback with --debug
        if debug:
            raise
        print(f"error: internal error (a bug in fvdem): {type(exc).__name__}: {exc}; rerun "
              "with --debug for the traceback and report it", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
