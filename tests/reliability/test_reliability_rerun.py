"""Issue 21's rerun: the probe groups that had no test of their own (tests/reliability/
probes.py lists all 48 and the test holding each): a resume or an --overwrite stopped
between any two file operations, a signal to `fvdem compare`, and the adversarial pass's
F1-F4 and F6 (`fvdem new` with and without --at, every grain leaving, grain patches in
darcy units, a missing start-state gas file)."""

from __future__ import annotations

import os
import shlex
import signal

import pytest
from test_reliability_deletes import Interrupt
from test_reliability_resume import REINSERT, outputs, run

import fvdem
from fvdem.io import list_checkpoints, load_checkpoint
from fvdem.tools.cli import main

SHORT = {"time.end": 0.01, "output.interval": 0.005, "output.checkpoint_interval": 0.005}


def _killed_after(d, t):
    """What a SIGKILL after the checkpoint at ``t`` leaves: the later checkpoints gone."""
    for _, p in list_checkpoints(d / "checkpoints"):
        if load_checkpoint(p)[1]["time"] > t + 1e-12:
            p.unlink()


# ------------------------------------------------------------ B2: a resume stopped anywhere
@pytest.mark.parametrize("at", [0, 1, 2, 4, 8, 16, 32])
def test_a_resume_stopped_at_any_file_operation_resumes_to_the_same_files(case_dir, at,
                                                                          monkeypatch):
    """Ctrl-C or a kill between two file operations of a resume (cutting the series,
    rebuilding indexes, writing frames and checkpoints), then a plain --resume: the files
    of a straight run, byte for byte."""
    over = {**REINSERT, "time.end": 0.03}
    straight, d = case_dir("box", over, name="straight"), case_dir("box", over, name="part")
    assert run(straight) == 0 and run(d) == 0
    _killed_after(d, 0.01)
    with monkeypatch.context() as m:
        stop = Interrupt(m, at)
        status = run(d, "--resume")
    assert status == (130 if stop.fired else 0)
    if stop.fired:
        assert run(d, "--resume") == 0
    assert outputs(d) == outputs(straight)


# ------------------------------------------------------------ B3: an --overwrite stopped
@pytest.mark.parametrize("at", range(0, 14, 2))
def test_an_overwrite_stopped_at_any_file_operation_leaves_a_case_that_reruns(
        case_dir, at, monkeypatch, capsys):
    """An --overwrite stopped while it deletes the earlier run or writes the new one:
    either the earlier run is refused whole (a plain run refuses, naming --overwrite) or
    the next --overwrite gives the files of a run in a fresh directory."""
    fresh, d = case_dir("box", SHORT, name="fresh"), case_dir("box", SHORT, name="d")
    assert run(fresh) == 0 and run(d, "--set", "contact.restitution=0.5") == 0
    with monkeypatch.context() as m:
        stop = Interrupt(m, at)
        status = run(d, "--overwrite")
    assert status == (130 if stop.fired else 0)
    assert run(d, "--overwrite") == 0
    assert outputs(d) == outputs(fresh)


# ------------------------------------------------------------ B5: a signal to fvdem compare
def test_a_signal_to_compare_exits_143_with_the_command_to_continue(case_dir, capsys,
                                                                     monkeypatch):
    import fvdem.tools.compare.runner
    d = case_dir("twogas", SHORT)

    def runs(*a, **k):
        os.kill(os.getpid(), signal.SIGTERM)
        signal.pause()
        raise AssertionError("the signal did not stop the compare")
    monkeypatch.setattr(fvdem.tools.compare.runner, "run_compare", runs)
    argv = ["compare", str(d), "--no-progress"]
    assert main(argv) == 143
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"continue with the same command: `{shlex.join(['fvdem', *argv])}`" in err


# ------------------------------------------------------------ F1, F2: fvdem new
def test_a_plain_new_copies_once_and_a_nested_source_folder_is_refused(case_dir, capsys):
    src = case_dir("box", SHORT, name="b2")
    (src / "figures").mkdir()
    (src / "figures" / "x.png").write_bytes(b"png")
    (src / "data").mkdir()
    dst = src.parent / "n2"
    assert main(["new", str(dst), "--from", str(src)]) == 0  # F1: was EEXIST, exit 3
    assert (dst / "case.toml").read_bytes() == (src / "case.toml").read_bytes()
    assert not (dst / "figures").exists() and (dst / "data").is_dir()
    capsys.readouterr()
    inner = src / "data" / "inner"  # F1b: was RecursionError and 503 nested folders
    assert main(["new", str(inner), "--from", str(src)]) == 2
    assert "is inside the case it would copy" in capsys.readouterr().err
    assert not inner.exists() and sorted(p.name for p in (src / "data").iterdir()) == []


def test_new_at_a_time_into_its_own_source_is_refused(case_dir, capsys):
    src = case_dir("box", SHORT, name="r1")
    assert run(src) == 0
    capsys.readouterr()
    assert main(["new", str(src / "inner"), "--from", str(src), "--at", "0.005"]) == 2  # F2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not (src / "inner").exists()


# ------------------------------------------------------------ F3: every grain leaves
def test_a_run_whose_grains_all_leave_through_an_outlet_ends_and_resumes(case_dir, capsys):
    d = case_dir("box", {"domain.boundaries.bottom": "outlet", "time.end": 0.06,
                         "output.interval": 0.01, "output.checkpoint_interval": 0.01,
                         "particles.region": [{"fill": "hex", "box": [0.0, 0.0, 0.05, 0.005],
                                               "velocity": [0.0, -1.0]}]})
    assert run(d) == 0  # was: internal error, zero-size array (radius.max of no grain)
    r = fvdem.read(d)
    assert len(r.particles(-1)["radius"]) == 0 and len(r.particles(0)["radius"]) == 12
    assert run(d, "--resume", "--set", "time.end=0.07") == 0


# ------------------------------------------------------------ F4: grain patches, darcy units
def test_grain_patches_of_a_darcy_units_case_are_converted(make_case):
    half = 20.0  # l0: the darcy-layer box is 40 l0 wide
    case = make_case("darcy-layer", {"domain.boundaries.top": [
        {"span": [0.0, half], "kind": "wall"}, {"span": [half, 40.0], "kind": "outlet"}]})
    l0 = case.scales["l0"]
    spans = [p.span for p in case.domain.boundaries.specs["top"].patches]
    assert spans[0][1] == pytest.approx(half * l0) and spans[1][1] == pytest.approx(40 * l0)


# ------------------------------------------------------------ F6: a missing start-state gas
def test_a_missing_start_state_gas_file_names_its_key(case_dir, capsys):
    src = case_dir("twogas", SHORT, name="src")
    assert run(src) == 0
    dst = src.parent / "s11"
    assert main(["new", str(dst), "--from", str(src), "--at", "0.005"]) == 0
    gas = dst / "state" / "fluid.npz"
    if not gas.exists():
        pytest.skip("this start state holds no gas file")
    gas.unlink()
    capsys.readouterr()
    assert main(["check", str(dst)]) == 2  # was exit 3, "cannot write"
    err = capsys.readouterr().err
    assert "cannot write" not in err and "particles.state" in err

