"""fvdem check's run-time estimate (src/fvdem/tools/estimate.py): what it counts, not how fast."""

import math

import fvdem
from fvdem.tools.estimate import _since_process_start, estimate_lines, estimate_run


def test_estimate_counts_the_run_and_measures_whole_gas_intervals(make_case):
    case = make_case("bed", {"time.end": 0.05})
    e = estimate_run(case, budget=0.05)
    steps = math.ceil(0.05 / case.time.dt - 1e-9)
    assert e.method == "measured" and e.steps == steps
    assert e.gas_steps == math.ceil(steps / case.time.fluid_every)
    # the measured stretch holds whole gas intervals: one gas step per fluid_every steps
    every = case.time.fluid_every
    assert e.measured_gas_steps == e.measured_steps // every
    assert e.total_s == e.startup_s + e.dem_s + e.gas_s + e.output_s
    assert e.gas_s > 0 and e.dem_s >= 0 and e.output_s > 0
    assert e.startup_s <= _since_process_start()  # counted once
    assert "gas" in estimate_lines(case, budget=0.02)[0]


def test_startup_is_the_process_age_counted_once(make_case, monkeypatch):
    """The age of the process at the first step already holds the case's set-up and the
    first step; they were added to it a second time."""
    import fvdem.tools.estimate as estimate
    case = make_case("bed", {"time.end": 0.05})
    monkeypatch.setattr(estimate, "_since_process_start", lambda: 30.0)
    e = estimate_run(case, budget=0.02)
    assert e.startup_s <= 30.0 and e.startup_s == 30.0
    monkeypatch.undo()
    e = estimate_run(case, budget=0.02)
    assert 0.0 < e.startup_s <= estimate._since_process_start()


def test_large_cases_are_modelled_not_stepped(make_case):
    case = make_case("box", {"time.end": 0.01})
    case.initial = {**case.initial, "radius": range(300_000)}  # only its length is read
    e = estimate_run(case)
    assert e.method == "modelled" and e.gas_steps == 0
    assert e.dem_s == fvdem.tools.estimate.DEM_NS * 1e-9 * 300_000 * e.steps


def test_a_case_with_stop_conditions_is_estimated_as_an_upper_bound(make_case):
    # the estimate runs to time.end; a [[time.stop]] may end the run much sooner
    # (cases/dispersion: estimate ~70 s, run 5 s), so the check says so
    stopped = estimate_lines(make_case("dispersion", {"time.end": 20.0}, name="stop"),
                             budget=0.02)
    assert len(stopped) == 2 and "upper bound" in stopped[1] and "reinsertions" in stopped[1]
    plain = estimate_lines(make_case("dispersion", {"time.end": 20.0, "time.stop": []},
                                     name="plain"),
                           budget=0.02)
    assert len(plain) == 1


def test_numba_compilation_is_left_out_of_the_estimate(make_case, monkeypatch):
    """The check compiles into the cache the run loads, so compiling is not the run's
    cost: the clock counts a fresh kernel's compile time, and an estimate whose first
    step and measured stretch compile (here: made to look so) leaves it out."""
    import time

    import numba

    from fvdem.tools import estimate as est

    with est._CompileClock() as clock:
        numba.njit(lambda x: x + 1)(1.0)  # a new function: compiled now
    assert clock.total > 0.0
    done = clock.total
    numba.njit(lambda x: x * 3)(1.0)  # the clock is uninstalled
    assert clock.total == done

    case = make_case("box", {"time.end": 0.05})
    # the start-up is at least the process's age, which grows by the first estimate's own
    # time (over 0.5 s on a loaded machine): both estimates count from their own start
    monkeypatch.setattr(est, "_since_process_start", lambda: 0.0)
    base = estimate_run(case, budget=0.2)
    real_step = fvdem.Simulation.step

    def slow_compiling_step(self, n=1):  # "compiles" 1 s in its first two calls: the
        calls = getattr(self, "_calls", 0)  # first step and the first measured stretch
        self._calls = calls + 1
        if calls < 2:
            est.nb_event.start_event("numba:compile")
            time.sleep(1.0)
            est.nb_event.end_event("numba:compile")
        return real_step(self, n)

    monkeypatch.setattr(fvdem.Simulation, "step", slow_compiling_step)
    e = estimate_run(case, budget=0.2)
    assert e.total_s < base.total_s + 0.5  # the 2 s of compiling are not in it
