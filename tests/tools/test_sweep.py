"""fvdem sweep on a local Dask cluster of two worker processes (docs/sweeps.md).

Small DEM-only runs of the ``box`` base case (60 grains, a few thousand steps each).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest

import fvdem
from fvdem.tools.cli import main
from fvdem.tools.sweep import parse_vary, plan_sweep, run_sweep
from fvdem.tools.sweep.plan import run_names, split_values
from fvdem.tools.sweep.rundir import DONE_FILE

distributed = pytest.importorskip("distributed")

SHORT = {"time.end": 0.02, "output.interval": 0.005, "output.checkpoint_interval": 0.005}


@pytest.fixture(scope="module")
def cluster():
    from fvdem.tools.sweep.runner import WORKER_ENV
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", env=dict(WORKER_ENV)) as c:
        yield c


def direct_run(case_dir, name, overrides):
    """The same case run directly (no sweep): its postProcessing/dem.csv text."""
    d = case_dir("box", overrides, name=name)
    fvdem.Simulation(fvdem.load_case(d)).run()
    return (d / "postProcessing" / "dem.csv").read_text()


# ------------------------------------------------------------------ parsing, names
def test_split_and_parse_vary():
    assert split_values("1, [0, -9.81],'a,b', x") == ["1", "[0, -9.81]", "'a,b'", "x"]
    vary = parse_vary(["contact.stiffness=6400,8e3", "domain.gravity=[0, -9.81],[0.0, -1]",
                       "contact.damping_mode=normal,\"relative\""])
    assert vary == {"contact.stiffness": [6400, 8000.0],
                    "domain.gravity": [[0, -9.81], [0.0, -1]],
                    "contact.damping_mode": ["normal", "relative"]}
    for bad in (["contact.stiffness"], ["contact.stiffness="], ["a=1", "a=2"]):
        with pytest.raises(fvdem.CaseError):
            parse_vary(bad)


def test_a_malformed_key_or_a_repeated_value_is_refused(case_dir, capsys):
    # a key with an empty part was a TypeError: exit 1, "a bug in fvdem"
    with pytest.raises(fvdem.CaseError, match="not a dotted key"):
        parse_vary(["time..end=1,2"])
    # the same value twice would run the same case twice, in two directories
    with pytest.raises(fvdem.CaseError, match=r"contact.stiffness: 1.0 given twice"):
        parse_vary(["contact.stiffness=1,1.0"])
    d = case_dir("box")
    for args in (["--vary", "time..end=1,2"], ["--vary", "case.seed=1,1"],
                 ["--vary", "case.seed=1,2", "--set", "=3"]):
        assert main(["sweep", str(d), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "internal error" not in err
    assert not (d / "sweep").exists()


def test_one_region_varied_by_index(case_dir):
    d = case_dir("box")
    runs = plan_sweep(d, {"particles.region[0].count": [10, 20]})
    assert [r.name for r in runs] == ["count=10", "count=20"]
    assert runs[1].raw["particles"]["region"][0]["count"] == 20
    assert runs[1].raw["particles"]["region"][0]["fill"] == "random"


def test_run_names_are_readable_and_unique():
    keys = ["contact.stiffness", "domain.gravity"]
    combos = [{"contact.stiffness": 6400, "domain.gravity": [0.0, -9.81]},
              {"contact.stiffness": 0.5, "domain.gravity": [0.0, -1.0]}]
    assert run_names(combos, keys) == ["stiffness=6400_gravity=0.0x-9.81",
                                       "stiffness=0.5_gravity=0.0x-1.0"]
    # keys sharing a last part are shown in full; clashing names get a hash
    names = run_names([{"a.x": 1, "b.x": "p/q"}, {"a.x": 1, "b.x": "p q"}], ["a.x", "b.x"])
    assert names[0].startswith("a.x=1_b.x=p-q-") and len(set(names)) == 2


def test_numpy_values_and_a_dry_run(case_dir):
    """plan_sweep writes nothing; numpy values (np.linspace) become plain TOML values."""
    d = case_dir("box")
    runs = plan_sweep(d, {"contact.stiffness": np.linspace(6400, 8000, 3),
                          "case.seed": np.arange(1, 3)})
    assert [r.name for r in runs][:2] == ["stiffness=6400.0_seed=1", "stiffness=6400.0_seed=2"]
    assert type(runs[0].values["contact.stiffness"]) is float
    assert type(runs[0].values["case.seed"]) is int
    assert {r.state for r in runs} == {"new"} and not (d / "sweep").exists()
    with pytest.raises(fvdem.CaseError, match="list of values"):
        plan_sweep(d, {"contact.damping_mode": "normal"})


def test_unknown_key_is_a_case_error_before_anything_runs(case_dir, capsys):
    d = case_dir("box")
    with pytest.raises(fvdem.CaseError, match="contact.stifness"):
        plan_sweep(d, {"contact.stifness": [1.0, 2.0]})
    assert main(["sweep", str(d), "--vary", "contact.stifness=6400,8000"]) == 2
    assert "unknown key 'contact.stifness'" in capsys.readouterr().err
    # a bad value in one run only: named, and nothing ran
    assert main(["sweep", str(d), "--vary", "contact.stiffness=6400,-1"]) == 2
    assert "stiffness=-1" in capsys.readouterr().err
    assert not (d / "sweep").exists()


@pytest.mark.parametrize("cmd", ["sweep", "compare"])
@pytest.mark.parametrize("workers", ["-1", "0", "x"])
def test_workers_below_one_is_refused_at_the_command_line(case_dir, capsys, cmd, workers):
    """--workers -1 waited for ever for its workers to join; 0 meant the default."""
    d = case_dir("twogas")
    more = ["--vary", "time.end=0.001,0.002"] if cmd == "sweep" else ["--models", "darcy"]
    with pytest.raises(SystemExit) as ei:
        main([cmd, str(d), *more, "--workers", workers])
    assert ei.value.code == 2
    (line,) = [x for x in capsys.readouterr().err.splitlines() if "error:" in x]
    assert f"fvdem {cmd}: error: argument --workers: " in line
    assert ("an integer >= 1" if workers != "x" else "invalid int value") in line
    assert not (d / cmd).exists()


@pytest.mark.parametrize("workers", [0, -1, 2.0, True])
def test_workers_below_one_is_a_case_error_in_python(case_dir, workers):
    with pytest.raises(fvdem.CaseError, match=r"--workers = .*an integer >= 1"):
        run_sweep(case_dir("box"), {"time.end": [0.001, 0.002]}, workers=workers)


@pytest.mark.parametrize("extra, parts", [
    (["--scheduler", "notaurl"], ["--scheduler 'notaurl' is neither a scheduler address",
                                  "tcp://host:port", "scheduler file *.json"]),
    (["--scheduler", "/nonexist.json"], ["--scheduler /nonexist.json: no such scheduler file",
                                         "tcp://host:port"]),
    (["--scheduler", "tcp://host"], ["neither a scheduler address"]),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"],
     ["--workers sizes the local cluster"]),
])
def test_bad_scheduler_is_one_line_exit_2_before_anything_runs(case_dir, capsys, extra, parts):
    d = case_dir("box")
    assert main(["sweep", str(d), "--vary", "time.end=0.001,0.002", *extra]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: ") and all(p in line for p in parts), line
    assert not (d / "sweep").exists()


def test_unreachable_scheduler_is_a_case_error_naming_it_not_a_disk_error(case_dir, capsys):
    import dask
    d = case_dir("box")
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        assert main(["sweep", str(d), "--vary", "time.end=0.001,0.002", "--no-progress",
                     "--scheduler", "tcp://127.0.0.1:1"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "--scheduler tcp://127.0.0.1:1: cannot connect to a Dask scheduler there" in line
    assert "disk" not in line and "cannot write" not in line


# --------------------------------------------------------------------------- runs
def test_local_cluster_has_one_thread_and_one_numba_thread_per_worker():
    from fvdem.tools.sweep.runner import dask_client

    def threads():  # local: pickled by value to the worker
        import numba

        from fvdem.tools.sweep.task import _one_numba_thread
        _one_numba_thread(1)
        return numba.get_num_threads(), numba.config.NUMBA_NUM_THREADS

    before = os.environ.get("NUMBA_NUM_THREADS")
    with dask_client(None, 2, 5) as client:
        assert sorted(client.nthreads().values()) == [1, 1]
        assert set(client.run(lambda: os.environ["NUMBA_NUM_THREADS"]).values()) == {"1"}
        assert client.submit(threads, pure=False).result() == (1, 1)
        # while the cluster runs, this process's numba sees its own environment (a kernel
        # first compiled here, e.g. resuming a finished run, failed on the workers' "1")
        assert os.environ.get("NUMBA_NUM_THREADS") == before


@pytest.mark.slow  # compiles every kernel cold in two workers: about a minute
def test_a_sweep_from_the_command_line_compiles_in_its_workers(case_dir, tmp_path):
    """`fvdem sweep` in a fresh process whose workers find no numba cache: the spawned
    workers import fvdem.tools.cli (numba) before a Nanny's env applies, so a compilation
    there used to fail on the changed NUMBA_NUM_THREADS (every run of a user's first
    sweep failed). Each run now compiles and runs on one numba thread; this process's
    environment is given back after the cluster started."""
    import subprocess
    import sys
    d = case_dir("box", SHORT)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cold-cache"))
    env.pop("NUMBA_NUM_THREADS", None)
    out = subprocess.run([sys.executable, "-m", "fvdem.tools.cli", "sweep", str(d), "--vary",
                          "contact.stiffness=6400,8000", "--workers", "2"],
                         env=env, capture_output=True, text=True, timeout=500)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    table = pd.read_csv(d / "sweep" / "summary.csv")
    assert list(table["status"]) == ["done", "done"], table["error"].tolist()
    for run in table["run"]:
        assert "numba 1 of 1" in (d / "sweep" / run / "log.fvdem").read_text()
    from fvdem.tools.sweep.runner import WORKER_ENV, _worker_environment
    before = {k: os.environ.get(k) for k in WORKER_ENV}
    with _worker_environment():
        import dask
        pre = dask.config.get("distributed.nanny.pre-spawn-environ")
        assert pre["NUMBA_NUM_THREADS"] == "1"
    assert {k: os.environ.get(k) for k in WORKER_ENV} == before


_LATE_ENV = """
import os, sys
import numba, numpy as np
from fvdem.tools.sweep.task import _one_numba_thread
if sys.argv[1] == "started":
    numba.set_num_threads(1)          # numba's pool runs before the env is set
os.environ["NUMBA_NUM_THREADS"] = "1"  # as Dask sets a worker's env, after the imports
_one_numba_thread(1)

@numba.njit(parallel=True)            # a kernel not in any cache: numba re-reads the env
def total(x):
    s = 0.0
    for i in numba.prange(x.size):
        s += x[i]
    return s

print(total(np.ones(10)), numba.get_num_threads(),
      numba.config.NUMBA_NUM_THREADS, os.environ["NUMBA_NUM_THREADS"])
"""


@pytest.mark.parametrize("pool", ["idle", "started"])
def test_worker_whose_numba_was_imported_before_its_env_compiles(pool):
    """A worker process spawned by the ``fvdem`` console script re-imports it (and numba)
    before Dask sets ``NUMBA_NUM_THREADS=1``: numba's pool is sized 2 and every later
    compilation raised "Cannot set NUMBA_NUM_THREADS to a different value", so that
    ``fvdem compare`` / ``fvdem sweep`` failed every run that needed a new kernel."""
    import subprocess
    import sys
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", _LATE_ENV, pool], capture_output=True,
                         text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    total, used, pool_size, env_value = out.stdout.split()
    assert float(total) == 10.0 and used == "1"
    # an idle pool takes the env's size; a started one keeps its own and the env follows
    assert (pool_size, env_value) == (("1", "1") if pool == "idle" else ("2", "2"))


def test_cross_product_summary_and_identical_results(case_dir, cluster):
    d = case_dir("box", SHORT)
    vary = {"contact.stiffness": [6400, 8000], "contact.restitution": [0.5, 0.9]}
    table = run_sweep(d, vary, scheduler=cluster)
    names = ["stiffness=6400_restitution=0.5", "stiffness=6400_restitution=0.9",
             "stiffness=8000_restitution=0.5", "stiffness=8000_restitution=0.9"]
    assert list(table["run"]) == names
    on_disk = pd.read_csv(d / "sweep" / "summary.csv")
    assert list(on_disk.columns[:6]) == ["run", "status", "wall_s", "worker",
                                         "contact.stiffness", "contact.restitution"]
    assert list(on_disk.columns[-2:]) == ["skipped", "error"]
    assert (on_disk["status"] == "done").all() and not on_disk["skipped"].any()
    assert (on_disk["wall_s"] > 0).all()
    assert set(on_disk["worker"]) <= set(cluster.scheduler_info["workers"])
    assert list(on_disk["contact.stiffness"]) == [6400, 6400, 8000, 8000]
    assert list(on_disk["contact.restitution"]) == [0.5, 0.9, 0.5, 0.9]
    for _, row in on_disk.iterrows():
        run = d / "sweep" / row["run"]
        case = fvdem.load_case(run)  # the run's own case.toml holds its values
        assert case.contact.stiffness == row["contact.stiffness"]
        assert case.contact.restitution == row["contact.restitution"]
        dem = fvdem.read(run).series("dem")
        assert row["dem.kinetic_energy"] == dem["kinetic_energy"].iloc[-1]
        assert row["time"] == pytest.approx(0.02)
    # bit for bit what the same case gives when run directly
    for name, ov in ((names[1], {"contact.stiffness": 6400, "contact.restitution": 0.9}),
                     (names[2], {"contact.stiffness": 8000, "contact.restitution": 0.5})):
        direct = direct_run(case_dir, f"direct-{name}", {**SHORT, **ov})
        assert (d / "sweep" / name / "postProcessing" / "dem.csv").read_text() == direct


def test_second_call_skips_finished_runs(case_dir, cluster):
    d = case_dir("box", SHORT)
    vary = {"contact.stiffness": [6400, 8000]}
    first = run_sweep(d, vary, scheduler=cluster)
    markers = {n: (d / "sweep" / n / DONE_FILE).stat().st_mtime_ns for n in first["run"]}
    again = run_sweep(d, vary, scheduler=cluster)
    assert again["skipped"].all() and (again["status"] == "done").all()
    assert list(again["wall_s"]) == list(first["wall_s"])  # from the markers
    assert {n: (d / "sweep" / n / DONE_FILE).stat().st_mtime_ns for n in again["run"]} == markers
    # one more value: only the new run runs
    more = run_sweep(d, {"contact.stiffness": [6400, 8000, 9000]}, scheduler=cluster)
    assert list(more["skipped"]) == [True, True, False]
    # a changed sweep (another --set value for every run) reruns them all
    changed = run_sweep(d, vary, overrides={"contact.restitution": 0.8}, scheduler=cluster)
    assert not changed["skipped"].any() and (changed["status"] == "done").all()
    marker = json.loads((d / "sweep" / "stiffness=8000" / DONE_FILE).read_text())
    assert fvdem.load_case(d / "sweep" / "stiffness=8000").contact.restitution == 0.8
    assert marker["fingerprint"] == json.loads(
        (d / "sweep" / "stiffness=8000" / "sweep-run.json").read_text())["fingerprint"]


def test_runs_of_another_fvdem_version_are_not_taken_as_finished(case_dir, cluster,
                                                                 monkeypatch):
    """A sweep finished by one fvdem version reruns under another (docs/sweeps.md)."""
    d = case_dir("box", SHORT)
    vary = {"contact.stiffness": [6400]}
    run_sweep(d, vary, scheduler=cluster)
    assert {r.state for r in plan_sweep(d, vary)} == {"done"}
    monkeypatch.setattr(fvdem.version, "__version__", fvdem.__version__ + ".post1")
    assert {r.state for r in plan_sweep(d, vary)} == {"new"}


def test_failed_run_is_a_row_and_does_not_stop_the_others(case_dir, cluster, capsys):
    """Through the command line: on the local cluster it starts (two workers), then on a
    running cluster given by its scheduler address."""
    d = case_dir("box", SHORT)
    argv = ["sweep", str(d), "--vary", "time.max_overlap=0.5,0.001", "--workers", "2",
            "--no-progress"]
    assert main(argv) == 1  # a run failed
    table = pd.read_csv(d / "sweep" / "summary.csv", keep_default_na=False)
    ok, bad = table.iloc[0], table.iloc[1]
    assert (ok["run"], ok["status"], ok["error"]) == ("max_overlap=0.5", "done", "")
    assert bad["status"] == "failed" and bad["error"].startswith("StabilityError: blow-up")
    assert "max_overlap = 0.001" in bad["error"]
    assert (d / "sweep" / "max_overlap=0.001" / "sweep-failed.json").is_file()
    assert not (d / "sweep" / "max_overlap=0.001" / DONE_FILE).exists()
    # the next call reruns the failed run only
    assert main(argv[:4] + ["--scheduler", cluster.scheduler_address]) == 1
    out = capsys.readouterr().out
    assert "1 finished earlier (skipped), 1 to run" in out
    assert "[1/1] failed max_overlap=0.001" in out


def test_killed_worker_run_is_retried_and_resumes(case_dir):
    """SIGKILL the worker running a run once it has a checkpoint: Dask reruns it on a
    worker, which resumes from that checkpoint; the result is the direct run's."""
    ov = {"time.end": 0.1, "output.interval": 0.005, "output.checkpoint_interval": 0.01}
    d = case_dir("box", ov)
    from fvdem.tools.sweep.runner import WORKER_ENV
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", env=dict(WORKER_ENV)) as c, \
            distributed.Client(c) as client:

        def killer():
            run = d / "sweep" / "stiffness=6400"
            t0 = time.monotonic()
            while time.monotonic() - t0 < 60 and not (run / DONE_FILE).exists():
                if any((run / "checkpoints").glob("checkpoint_*")):
                    for addr, keys in client.processing().items():
                        if any("stiffness=6400" in str(k) for k in keys):
                            pid = client.run(os.getpid, workers=[addr])[addr]
                            os.kill(pid, signal.SIGKILL)
                            killed.append(addr)
                            return
                time.sleep(0.01)

        t = threading.Thread(target=killer)
        t.start()
        table = run_sweep(d, {"contact.stiffness": [6400, 8000]}, scheduler=c)
        t.join()
    assert killed, "the run finished before a checkpoint was seen: no kill happened"
    assert (table["status"] == "done").all()
    marker = json.loads((d / "sweep" / "stiffness=6400" / DONE_FILE).read_text())
    assert marker["resumed"] and marker["worker"] != killed[0]
    direct = direct_run(case_dir, "direct", {**ov, "contact.stiffness": 6400})
    assert (d / "sweep" / "stiffness=6400" / "postProcessing" / "dem.csv").read_text() == direct


def test_headline_uses_sim_summary_and_keeps_our_columns(case_dir):
    """The headline numbers are sim.summary(); a headline named
    like a column of the table (its own wall_s) becomes "sim.<name>"."""
    from fvdem.tools.sweep.runner import summary_table
    from fvdem.tools.sweep.task import headline

    class WithSummary:
        def summary(self):
            return {"time": 0.5, "wall_s": 9.0, "steps": 7, "fluid.pressure_drop": 12.5}

    assert headline(WithSummary())["fluid.pressure_drop"] == 12.5
    runs = plan_sweep(case_dir("box"), {"contact.stiffness": [6400, 8000]})
    rows = {runs[0].name: dict(status="done", wall_s=1.5, worker="w", error="",
                               summary=WithSummary().summary())}
    table = summary_table(runs, rows)
    assert list(table.columns) == ["run", "status", "wall_s", "worker", "contact.stiffness",
                                   "time", "sim.wall_s", "steps", "fluid.pressure_drop",
                                   "skipped", "error"]
    assert table["wall_s"].iloc[0] == 1.5 and table["sim.wall_s"].iloc[0] == 9.0
    assert str(table["steps"].dtype) == "Int64" and table["steps"].iloc[0] == 7
    assert list(table["status"]) == ["done", "pending"]


def _hold_lock(directory, command):
    """A live process holding the lock of ``directory``, as a running sweep or run does."""
    code = ("import sys, time; from fvdem.io.lock import CaseLock; "
            "lock = CaseLock(sys.argv[1], command=sys.argv[2]).acquire(); "
            "print('held', flush=True); time.sleep(300)")
    p = subprocess.Popen([sys.executable, "-c", code, str(directory), command],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p


def test_a_second_sweep_of_a_case_is_refused_and_deletes_nothing(case_dir, capsys):
    """A sweep holds CASE/sweep/ for its length: a second one (or fvdem clean) would
    empty the run directories the first is running in."""
    d = case_dir("box", SHORT)
    (d / "sweep" / "seed=1" / "VTK").mkdir(parents=True)
    (d / "sweep" / "seed=1" / "VTK" / "particles_000000.vtu").write_text("a live run's")
    holder = _hold_lock(d / "sweep", f"fvdem sweep {d} --vary case.seed=1,2")
    try:
        capsys.readouterr()
        assert main(["sweep", str(d), "--vary", "case.seed=1,2", "--no-progress"]) == 5
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"pid {holder.pid}" in err and "fvdem sweep" in err
        assert main(["clean", str(d)]) == 5
        assert f"pid {holder.pid}" in capsys.readouterr().err
        assert sorted(p.name for p in (d / "sweep").iterdir()) == [".fvdem.lock", "seed=1"]
        assert (d / "sweep" / "seed=1" / "VTK" / "particles_000000.vtu").is_file()
    finally:
        holder.kill()
        holder.wait()


def test_a_live_run_in_a_sweep_directory_is_never_emptied(case_dir, capsys):
    """``fvdem run CASE/sweep/<run> --resume`` by hand while a sweep (--force) starts:
    the sweep refuses before it empties any directory."""
    d = case_dir("box", SHORT)
    run = d / "sweep" / "seed=2"
    (run / "VTK").mkdir(parents=True)
    (run / "VTK" / "particles_000000.vtu").write_text("a live run's")
    holder = _hold_lock(run, f"fvdem run {run} --resume")
    try:
        capsys.readouterr()
        assert main(["sweep", str(d), "--vary", "case.seed=1,2", "--force",
                     "--no-progress"]) == 5
        err = capsys.readouterr().err
        assert "seed=2" in err and f"pid {holder.pid}" in err
        assert not (d / "sweep" / "seed=1").exists()  # refused before any run was prepared
        assert (run / "VTK" / "particles_000000.vtu").is_file()
        assert main(["clean", str(d)]) == 5 and (run / "VTK").is_dir()
    finally:
        holder.kill()
        holder.wait()


def test_runs_given_one_by_one(case_dir, cluster):
    """``runs=``: named runs whose keys change together (a study's samples), after the
    cross product; the summary has the union of their keys, blank where a run has none."""
    d = case_dir("box", SHORT)
    runs = {"soft": {"contact.stiffness": 3000, "case.seed": 4},
            "dense": {"particles.region": [{"fill": "random", "box": [0.0, 0.0, 0.05, 0.05],
                                            "count": 80}]}}
    plan = plan_sweep(d, {"contact.restitution": [0.5]}, runs=runs)
    assert [r.name for r in plan] == ["restitution=0.5", "soft", "dense"]
    assert plan[1].overrides == {"contact.stiffness": 3000, "case.seed": 4}
    table = run_sweep(d, runs=runs, scheduler=cluster, progress=False)
    assert list(table["run"]) == ["soft", "dense"] and (table["status"] == "done").all()
    assert list(table.columns[4:7]) == ["contact.stiffness", "case.seed", "particles.region"]
    assert table["contact.stiffness"].iloc[0] == 3000 and pd.isna(table["case.seed"].iloc[1])
    assert fvdem.load_case(d / "sweep" / "soft").contact.stiffness == 3000
    assert len(fvdem.read(d / "sweep" / "dense").particles(0)["radius"]) == 80
    for bad, match in (({"a b": {}}, "run name"), ({"x": 3}, "dict of dotted overrides"),
                       ({"restitution=0.5": {"case.seed": 2}}, "named twice")):
        with pytest.raises(fvdem.CaseError, match=match):
            plan_sweep(d, {"contact.restitution": [0.5]}, runs=bad)
    with pytest.raises(fvdem.CaseError, match="also given with --set"):
        plan_sweep(d, None, overrides={"case.seed": 1}, runs={"s": {"case.seed": 2}})
