"""What a practitioner watches: log.fvdem (banner, table, breakdown), stdout on a pipe,
CSV headers with units, --version, --threads."""

from __future__ import annotations

import re
import subprocess
import sys
import time

import pytest

import fvdem
from fvdem.tools.cli import main
from fvdem.io.series import split_unit


def _log(path):
    # drop the "date time LEVEL " prefix
    return [line.split(" ", 3)[3] for line in path.read_text().splitlines()]


def _breakdown(lines):
    k = next(i for i, ln in enumerate(lines) if ln.startswith("wall time by phase"))
    total = float(re.search(r"\(([\d.e+-]+) s\)", lines[k]).group(1))
    rows = {}
    for ln in lines[k + 1:]:
        m = re.match(r"\s+(.+?)\s+([\d.e+-]+) s\s+([\d.]+) %", ln)
        if m:
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return total, rows


def test_log_has_banner_table_and_breakdown(make_case):
    case = make_case("box", {"time.end": 0.02}, load_overrides={"contact.restitution": 0.8})
    sim = fvdem.Simulation(case)
    t0 = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - t0
    lines = _log(case.path / "log.fvdem")
    assert lines[0] == f"fvdem {fvdem.__version__}"
    for head in ("command", "case", "host", "python", "threads   numba", "contact   t_c"):
        assert any(ln.startswith(head) for ln in lines), head
    assert "overrides time.end = 0.02, contact.restitution = 0.8" in lines
    k = next(i for i, ln in enumerate(lines) if ln.split()[:2] == ["time", "[s]"])
    table = [ln.split() for ln in lines[k + 1:] if re.match(r"\s*[\d.e+-]+\s+\d+\s", ln)]
    assert len(table) >= 2  # at the start and at the end
    assert float(table[0][0]) == 0.0 and float(table[-1][0]) == 0.02
    assert int(table[-1][1]) == sim.step_count
    assert float(table[-1][2]) == pytest.approx(sim.particles.kinetic_energy(), rel=1e-3)
    total, rows = _breakdown(lines)
    assert set(rows) == {"dem", "output", "other"}
    assert sum(s for s, _ in rows.values()) == pytest.approx(total, rel=1e-3)
    assert sum(p for _, p in rows.values()) == pytest.approx(100.0, abs=0.5)
    assert 0 < total <= wall and rows["dem"][0] > 0
    assert any("ns per particle-step" in ln for ln in lines)


def test_gas_phases_in_the_breakdown(make_case):
    case = make_case("bed", {"time.end": 0.01, "output.interval": 0.005})
    fvdem.Simulation(case).run()
    total, rows = _breakdown(_log(case.path / "log.fvdem"))
    gas = [name for name in rows if name.startswith("gas")]
    assert gas and sum(rows[n][0] for n in gas) > 0
    assert sum(s for s, _ in rows.values()) == pytest.approx(total, rel=1e-3)
    lines = _log(case.path / "log.fvdem")
    assert any(ln.startswith("fluid     SIMPLE gas") for ln in lines)


def test_on_a_pipe_the_log_lines_go_to_stdout_without_carriage_returns(case_dir):
    d = case_dir("box", {"time.end": 0.01})
    out = subprocess.run([sys.executable, "-m", "fvdem.tools.cli", "run", str(d)],
                         capture_output=True,
                         text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stderr
    assert "\r" not in out.stdout and "\r" not in out.stderr
    assert out.stderr == ""  # no progress bar on a pipe
    lines = out.stdout.splitlines()
    assert lines[0] == f"fvdem {fvdem.__version__}"
    assert any(ln.split()[:2] == ["time", "[s]"] for ln in lines)
    assert any(ln.startswith("wall time by phase") for ln in lines)
    assert "reached t = 0.01 s" in lines[-1]


def test_csv_headers_carry_units(make_case):
    case = make_case("bed", {"time.end": 0.004, "output.interval": 0.002,
                             "domain.boundaries.top": "reinsert"})
    fvdem.Simulation(case).run()
    pp = case.path / "postProcessing"
    assert (pp / "dem.csv").read_text().splitlines()[0] == (
        "time [s],step [1],kinetic_energy [J],potential_energy [J],contacts [1],"
        "max_overlap [1],momentum_x [kg m/s],momentum_y [kg m/s]")
    assert (pp / "reinsertions.csv").read_text().splitlines()[0] == (
        "time [s],id [1],x_out [m],y_out [m],x_in [m],y_in [m]")
    head = (pp / "fluid.csv").read_text().splitlines()[0].split(",")
    units = dict(split_unit(h) for h in head)
    assert units["time"] == "s" and units["pressure_drop"] == "Pa"
    assert all(u and u != "?" for u in units.values()), units


def test_version_and_threads(case_dir, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"fvdem {fvdem.__version__}"
    d = case_dir("box", {"time.end": 0.002})
    assert main(["run", str(d), "--threads", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "threads   numba 1 of" in out
    assert f"command   fvdem run {d} --threads 1 --no-progress" in out
    assert main(["run", str(d), "--threads", "0"]) == 2
    assert "--threads 0: must be between 1 and" in capsys.readouterr().err


def test_progress_bar_and_errors_in_the_log(make_case, capsys):
    sim = fvdem.Simulation(make_case("box", {"time.end": 0.005}), progress="bar", write=False)
    sim.run()
    err = capsys.readouterr().err
    assert "step" in err and f"{sim.n_end}/{sim.n_end}" in err
    case = make_case("box", {"time.end": 0.01}, name="failing")
    sim = fvdem.Simulation(case)
    sim.add_callback("bad", lambda s: 1 / 0, fvdem.run.activities.IterationInterval(100))
    with pytest.raises(ZeroDivisionError):
        sim.run()
    log = (case.path / "log.fvdem").read_text()
    assert "ERROR run failed at t = " in log and "ZeroDivisionError" in log
    assert "wall time by phase" in log  # the log is closed properly after an error


def test_each_run_has_a_logger_of_its_own(make_case):
    """A Simulation's logger is its own, outside logging's registry: a later Simulation
    that reuses an earlier one's id() never inherits its logger, nor the handlers that
    others (pytest's log capture) attach to registered loggers; a warning noted before
    log.fvdem opens (a skipped checkpoint) is then always written into it."""
    import logging
    case = make_case("box", {"time.end": 0.005})
    a = fvdem.Simulation(case, write=False)
    b = fvdem.Simulation(case, write=False)
    assert a.log is not b.log and a.log.name != b.log.name
    assert a.log.name not in logging.Logger.manager.loggerDict
    assert [type(h) for h in b.log.handlers] == [logging.NullHandler] and not b.log.propagate


def test_banner_says_when_the_dem_steps_on_one_thread(case_dir, capsys):
    # below PARALLEL_MIN grains the engine steps serially whatever --threads says
    import numba

    from fvdem.particles.engine import PARALLEL_MIN
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba started with one thread: --threads 2 is refused (tested apart)")
    d = case_dir("box", {"time.end": 0.002})
    assert main(["run", str(d), "--threads", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    n = fvdem.read(d).particles(0)["radius"].size
    assert n < PARALLEL_MIN
    assert f"the DEM steps on one thread: {n} grains < {PARALLEL_MIN}" in out
    assert main(["check", str(d)]) == 0  # and check says the case holds a run
    out = capsys.readouterr().out  # the same advice as the refusal of a plain run
    assert ("outputs   this case holds an earlier run's outputs, so a plain `fvdem run` is "
            "refused: that run already reached") in out


def test_small_systems_hold_one_thread_for_the_loop_and_give_the_threads_back(make_case):
    """Below PARALLEL_MIN the drivers' loops pin numba at one thread once (not twice per
    step); callbacks see the caller's count, which also comes back afterwards, and the
    steps give the bits of the unpinned engine.step."""
    import numba
    import numpy as np

    from fvdem.run.activities.schedules import IterationInterval

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread: nothing to pin")
    old = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        case = make_case("box", {"time.end": 0.002})
        sim = fvdem.Simulation(case, write=False)
        assert sim.engine.serial
        seen = []
        sim.add_callback("threads", lambda s: seen.append(numba.get_num_threads()),
                         IterationInterval(5))
        sim.run()
        # callbacks (and every activity) see the caller's threads: a larger system
        # stepped from one runs in parallel; the DEM steps in between on one thread
        assert len(seen) > 2 and set(seen) == {2} and numba.get_num_threads() == 2
        with sim.engine.pinned():
            assert numba.get_num_threads() == 1
            with sim.engine.released():
                assert numba.get_num_threads() == 2
            assert numba.get_num_threads() == 1
        ref = fvdem.Simulation(make_case("box", {"time.end": 0.002}, name="ref"), write=False)
        ref._start()
        for _ in range(sim.step_count):  # engine.step alone: switched per step
            ref._advance(False)
            assert numba.get_num_threads() == 2
        np.testing.assert_array_equal(ref.particles.position, sim.particles.position)
    finally:
        numba.set_num_threads(old)
