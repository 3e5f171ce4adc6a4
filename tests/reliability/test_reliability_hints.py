"""Issue 21, probes 6-11 and the practitioner's items: every command fvdem proposes is
accepted when it is run, with the case's path; a checkpoint of another case is named as
such; one line for a NaN region; no numpy warning before a blow-up; a stopped sweep says
how to continue (docs/reliability.md rows 6a, 6b, 9e)."""

from __future__ import annotations

import errno
import os
import re
import shlex
import shutil
import signal
import warnings

import pytest
from test_reliability_outputs import _fill_at, disk  # noqa: F401  (the fixture)
from test_reliability_resume import run

import fvdem
import fvdem.run.activities.reporter
import fvdem.io.atomic
import fvdem.io.series
from fvdem.tools.cli import main

SHORT = {"time.end": 0.01, "output.interval": 0.005, "output.checkpoint_interval": 0.005}


def proposed(err: str) -> list[str]:
    """The command in the message's "continue with `...`" (as argv after ``fvdem``)."""
    m = re.search(r"(?:continue with|carry on from the last checkpoint:) `([^`]*)`", err)
    assert m, err
    argv = shlex.split(m.group(1))
    assert argv[:2] == ["fvdem", "run"] and "CASE" not in argv
    return argv[1:]


# ------------------------------------------------------------ probe 6: before a checkpoint
@pytest.mark.parametrize("where", ["every file", "the log"])
def test_a_full_disk_before_the_first_checkpoint_proposes_a_command_that_runs(
        case_dir, capsys, disk, monkeypatch, where):  # noqa: F811
    d = case_dir("box", SHORT, name="full")
    if where == "the log":
        import builtins
        monkeypatch.setattr(fvdem.io.series, "open", builtins.open, raising=False)
        monkeypatch.setattr(fvdem.io.atomic, "open", builtins.open, raising=False)
    disk.errno = errno.ENOSPC  # full from the start: the t = 0 checkpoint never written
    assert run(d) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not list((d / "checkpoints").glob("checkpoint_*"))
    argv = proposed(err)
    assert "--resume" not in argv and argv[1] == str(d)  # nothing to resume: start it
    disk.errno = 0
    assert main([*argv, "--no-progress"]) == 0  # the proposed command is accepted
    assert fvdem.read(d).times[-1] == pytest.approx(0.01)


# ------------------------------------------------------------ probe 8: read-only, never ran
def test_a_read_only_case_that_never_ran_proposes_no_placeholder(case_dir, capsys,
                                                                  monkeypatch):
    d = case_dir("box", SHORT, name="ro")
    real = os.open

    def read_only(path, flags, *a, **k):
        if str(path).endswith(".fvdem.lock") and flags & os.O_CREAT:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return real(path, flags, *a, **k)
    with monkeypatch.context() as m:
        m.setattr(os, "open", read_only)
        assert run(d) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Read-only file system (EROFS)" in err
    assert "fvdem run CASE" not in err
    argv = proposed(err)
    assert argv == ["run", str(d)]
    assert main([*argv, "--no-progress"]) == 0


# ------------------------------------------------------------ probe 7: another case's
def test_a_checkpoint_of_another_case_is_named_with_its_own_step(case_dir, capsys):
    other = case_dir("box", {**SHORT, "case.seed": 4}, name="other")  # same radii, count
    d = case_dir("box", SHORT, name="mine")
    assert run(other) == 0 and run(d) == 0
    src = sorted((other / "checkpoints").glob("checkpoint_*.npz"))[-1]
    step = int(src.stem.split("_")[1])
    shutil.copy(src, d / "checkpoints" / "checkpoint_000999999.npz")  # a later name
    capsys.readouterr()
    assert run(d, "--resume", "--set", "time.end=0.02") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "a row was edited" not in err
    assert (f"checkpoint_000999999.npz: was written by a run of another case ({other}, at "
            f"step {step}, t = 0.01 s, as its contents say)") in err
    assert "999999" not in err.split("checkpoint_000999999.npz")[1]
    assert run(d, "--set", "time.end=0.02") == 2  # a plain run: no --resume proposed
    err = capsys.readouterr().err
    assert ("the newest checkpoint, checkpoint_000999999.npz, was written by a run of "
            f"another case ({other})") in err and "--resume`" not in err
    (d / "checkpoints" / "checkpoint_000999999.npz").unlink()  # moved out: its own resume
    assert run(d, "--resume", "--set", "time.end=0.015") == 0


def test_a_moved_case_or_a_new_seed_still_resumes(case_dir, capsys):
    d = case_dir("box", SHORT, name="a")
    assert run(d) == 0
    moved = d.parent / "b"
    d.rename(moved)
    assert run(moved, "--resume", "--set", "time.end=0.015") == 0
    assert run(moved, "--resume", "--set", "time.end=0.02", "--set", "case.seed=9") == 0


# ------------------------------------------------------------ a finished run (practitioner)
def test_a_plain_resume_of_a_finished_run_says_how_to_extend_it(case_dir, capsys):
    d = case_dir("box", SHORT)
    assert run(d) == 0
    capsys.readouterr()
    assert run(d, "--resume") == 0
    err = capsys.readouterr().err
    assert "already reached time.end = 0.01 s: nothing was run" in err
    cmd = err.split("to extend it: `")[1].split("`")[0]
    assert cmd == f"fvdem run {d} --resume --set time.end=LATER"
    assert run(*shlex.split(cmd.replace("LATER", "0.015"))[2:]) == 0
    assert fvdem.read(d).times[-1] == pytest.approx(0.015)


def test_a_darcy_units_case_ends_with_its_own_time_unit(case_dir, capsys):
    d = case_dir("darcy-layer", {"time.end": 0.2, "output.interval": 0.1})
    assert run(d) == 0
    out = capsys.readouterr().out.splitlines()[-1]
    tau = fvdem.load_case(d).scales["tau"]
    assert re.search(r"reached t = 0\.2 tau \(([0-9.e+-]+) s\) \(time\.end = 0\.2 tau", out), out
    t_si = float(re.search(r"tau \(([0-9.e+-]+) s\)", out).group(1))
    assert t_si == pytest.approx(0.2 * tau, rel=1e-5)
    assert "run ended at t = 0.2 tau (" in (d / "log.fvdem").read_text()
    assert ": reached time.end = 0.2 tau (" in (d / "log.fvdem").read_text()


# ------------------------------------------------------------ probes 9 and 10, the region hint
def test_a_nan_in_a_region_is_one_line(case_dir, capsys):
    d = case_dir("box", SHORT)
    assert main(["check", str(d), "--set", "particles.region[0].velocity=[nan, 0.0]"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'particles.region[0].velocity'" in err
    assert "must be finite" in err and "no grains" not in err


def test_a_region_key_without_its_index_hints_the_index(case_dir, capsys):
    d = case_dir("box", SHORT)
    assert main(["check", str(d), "--set", "particles.region.count=10"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "an array of 1 tables ([[particles.region]])" in err
    assert "'particles.region[0].count'" in err
    assert main(["check", str(d), "--set", "particles.region[0].count=10"]) == 0


def test_an_absurd_velocity_blows_up_without_a_numpy_warning(case_dir, capsys):
    d = case_dir("box", SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a leaked warning fails the run
        assert run(d, "--set", "particles.region[0].velocity=[1e308, 0.0]") == 4
    err = capsys.readouterr().err
    assert err.startswith("error: blow-up at t = ") and "RuntimeWarning" not in err
    assert err.count("\n") == 1


# ------------------------------------------------------------ probe 11: SIGTERM to a sweep
@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGUSR1, 138),
                                         (signal.SIGINT, 130)])
def test_a_signal_to_a_sweep_exits_128_plus_n_with_the_command_to_continue(
        case_dir, capsys, monkeypatch, sig, status):
    """The signal arrives while the sweep runs (a hook in place of the cluster)."""
    import fvdem.tools.sweep.runner
    d = case_dir("box", SHORT)
    seen = {}

    def runs(*a, **k):
        seen["handler"] = signal.getsignal(signal.SIGTERM)
        os.kill(os.getpid(), sig)
        signal.pause() if sig != signal.SIGINT else None  # the handler raises first
        raise AssertionError("the signal did not stop the sweep")
    monkeypatch.setattr(fvdem.tools.sweep.runner, "run_sweep", runs)
    # as in a fresh `fvdem sweep` process: Python's own Ctrl-C handler (an earlier in-process
    # `fvdem run` that was interrupted keeps its late-signal handlers, as its process would
    # until it exits)
    old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    before = signal.getsignal(signal.SIGTERM)
    argv = ["sweep", str(d), "--vary", "contact.stiffness=6400,8000", "--no-progress"]
    assert main(argv) == status
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"continue with the same command: `{shlex.join(['fvdem', *argv])}`" in err
    assert signal.getsignal(signal.SIGTERM) is before  # given back
    signal.signal(signal.SIGINT, old_int)


# ------------------------------------------------------------ dp of the first line after --resume
def _table(out: str) -> dict:
    """{step: dp column} of the log table lines in ``out``."""
    rows = {}
    for line in out.splitlines():
        cells = line.split()
        if len(cells) == 10 and cells[1].isdigit() and cells[7] != "-":
            rows.setdefault(int(cells[1]), []).append(cells[7])
    return rows


def test_the_first_log_line_after_a_resume_shows_the_pressure_drop_of_before(case_dir,
                                                                           capsys):
    """A checkpoint at a gas step (step 200, fluid_every = 10) of falling grains: the
    restored model recomputes its grain fields, not its last solve's numbers (was: dp
    0.9687 Pa on the resumed line where the run had shown 1.016)."""
    d = case_dir("twogas", {"time.end": 0.01, "time.dt": 5e-5, "output.interval": 0.005,
                            "output.checkpoint_interval": 0.005})
    assert run(d) == 0
    before = _table(capsys.readouterr().out)
    assert run(d, "--resume", "--set", "time.end=0.015") == 0
    after = _table(capsys.readouterr().out)
    last = max(before)
    assert last == 200 and min(after) == last
    assert after[last][0] == before[last][-1]
    csv = fvdem.read(d).series("fluid")
    assert float(after[last][0]) == pytest.approx(csv["pressure_drop"].iloc[2], rel=1e-3)


# ------------------------------------------------------------ probe 4: far-off coordinates
def test_a_domain_far_from_zero_is_refused_naming_domain_origin(case_dir, capsys):
    def shifted(x0):
        return ["--set", f"domain.origin=[{x0!r}, 0.0]",
                "--set", f"particles.region[0].box=[{x0!r}, 0.0, {x0 + 0.05!r}, 0.05]"]
    d = case_dir("box", SHORT)
    assert main(["check", str(d), *shifted(1e12)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'domain.origin' = [1000000000000.0, 0.0] m" in err
    assert "resolved only to 0.000122 m" in err and "domain.origin = [0.0, 0.0]" in err
    # an origin the check accepts runs as at 0: the energies agree to 1e-9
    far = case_dir("box", SHORT, name="far")
    assert run(d) == 0 and run(far, *shifted(1000.0)) == 0
    a, b = fvdem.read(d).series("dem"), fvdem.read(far).series("dem")
    assert b["kinetic_energy"].to_numpy() == pytest.approx(a["kinetic_energy"].to_numpy(),
                                                           rel=1e-9)
