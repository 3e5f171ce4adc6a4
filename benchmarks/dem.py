"""DEM engine benchmark: a compressed lattice of discs in a box, fvdem vs LAMMPS.

Workload (issue spec): N discs of diameter d = 2 mm and density 2700 kg/m^3
(sphere mass 4/3 pi r^3 rho) on a square lattice of pitch 1.99 mm, so that every
neighbour pair overlaps by 0.01 mm at the start; four spring walls touching the
outer discs (plus two diameters of head-room at the top); linear spring-dashpot
contacts k = 6400 N/m, frictionless, normal damping for a restitution of 0.5;
gravity 9.81 m/s^2; dt = 1e-5 s; 2000 steps.

The frictional workload (issue 11) is the same grains with Coulomb friction
mu = 0.5 on grains and walls: tangential springs k_t = 2/7 k with dashpots
eta_t = 2/7 eta (fvdem's defaults), rotation, no rolling resistance; in LAMMPS
pair gran/hooke/history and fix wall/gran hooke/history with kt = 2/7 kn,
gammat = 2/7 gamman, xmu = 0.5 (``benchmarks/lammps/in.discs-friction``).

fvdem is driven directly (ParticleSet + ContactLaw + DEMEngine, velocity Verlet,
default edge correction): ``engine.start(dt)`` and one untimed step, then the
timed ``engine.step(dt)`` loop. Each (size, threads) point runs in its own
subprocess with ``numba.set_num_threads``. The JIT warm start is the time from the
first line of a fresh interpreter to the end of the first step (imports, numba
cache load, engine set-up, start, first step) for 100 discs, after a previous
run has populated the numba cache.

When a LAMMPS binary (``lmp``, ``lmp_serial`` or ``lmp_stable``; Debian package
``lammps``) is on PATH the same case runs in it on one core: pair gran/hooke
(kt = gammat = xmu = 0, gamman = c_zeta sqrt(k / m*)), fix wall/gran hooke walls
(spring walls like fvdem's), fix nve/sphere, fix enforce2d; its own "Loop time"
divided by N * steps is reported. Without LAMMPS that column is skipped.

Usage::

    python benchmarks/dem.py                       # 10k and 100k, 2000 steps, 1 and 2 threads
    python benchmarks/dem.py --quick               # smoke run: small sizes, few steps
    python benchmarks/dem.py --sizes 10000 --steps 500 --threads 1 2 --no-lammps
    python benchmarks/dem.py --friction on         # only the frictional workload (off, on, both)
    python benchmarks/dem.py --json benchmarks/results/dem.json   # the figures docs/ shows
    python benchmarks/dem.py --table benchmarks/results/dem.json  # no runs: its Markdown table

docs/performance.md includes the ``--table`` rendering of the committed results
(docs/generate.py): a new measurement is a ``--json`` run and ``python docs/generate.py``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the fvdem of this tree, not an installed one
D = 2.0e-3            # disc diameter, m
RHO = 2700.0          # density, kg/m^3
PITCH = 1.99e-3       # lattice pitch, m
K_N = 6400.0          # normal (and wall) stiffness, N/m
E_REST = 0.5          # restitution of the normal damping
G = 9.81              # gravity, m/s^2
DT = 1.0e-5           # time step, s
SKIN = 0.05 * D       # LAMMPS neighbour skin = fvdem's cell-list skin, m
WARM_N = 100          # discs in the warm-start run
MU = 0.5              # friction coefficient of the frictional workload
E_HZ, NU_HZ = 1.0e8, 0.3  # Hertz workload: Young's modulus (Pa; k_t ~ 7800 N/m at the
#                           lattice's 0.01 mm overlap, near K_N) and Poisson ratio
HERTZ = -1.0          # the "mu" of the Hertz workload in the worker's arguments


def lattice(n):
    """Positions (n, 2) m of the lattice and the walls (xmin, xmax, ymin, ymax) m."""
    import numpy as np
    nx = math.ceil(math.sqrt(n))
    ny = math.ceil(n / nx)
    k = np.arange(n)
    r = 0.5 * D
    pos = np.column_stack((r + PITCH * (k % nx), r + PITCH * (k // nx))).astype(np.float64)
    bounds = (0.0, (nx - 1) * PITCH + D, 0.0, (ny - 1) * PITCH + D + 2.0 * D)
    return pos, bounds


def build(n, mu=0.0):
    """ParticleSet + DEMEngine of the workload with n discs (friction ``mu``, 0: none;
    :data:`HERTZ`: frictionless Hertz contacts, E_HZ and NU_HZ, restitution E_REST)."""
    import numpy as np

    from fvdem.particles.contact import ContactLaw
    from fvdem.particles.engine import DEMEngine
    from fvdem.particles.set import ParticleSet
    pos, bounds = lattice(n)
    p = ParticleSet(pos, np.zeros_like(pos), 0.5 * D, RHO)
    if mu == HERTZ:
        law = ContactLaw(None, restitution=E_REST, model="hertz", youngs_modulus=E_HZ,
                         poisson_ratio=NU_HZ)
    else:
        law = ContactLaw(K_N, restitution=E_REST, mode="normal", friction=mu)
    sides = dict.fromkeys(("left", "right", "bottom", "top"), "wall")
    return p, DEMEngine(p, bounds, sides, law, (0.0, -G))


def worker(n, steps, threads, mu=0.0):
    """Time ``steps`` DEM steps of n discs on ``threads`` threads; returns a dict."""
    import numba
    numba.set_num_threads(threads)
    p, eng = build(n, mu)
    eng.start(DT)
    eng.step(DT)                     # every kernel loaded once before timing
    chunks = [steps // 10 + (1 if c < steps % 10 else 0) for c in range(10)]
    times = []
    c0 = time.process_time()
    t0 = time.perf_counter()
    for m in chunks:
        tc = time.perf_counter()
        for _ in range(m):
            eng.step(DT)
        if m:
            times.append((time.perf_counter() - tc) / m)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return {"n": n, "steps": steps, "threads": threads, "seconds": wall,
            "ns": wall / (n * steps) * 1e9, "ns_best_chunk": min(times) / n * 1e9,
            "cpu_ns": cpu / (n * steps) * 1e9,
            "load": os.getloadavg()[0], "ke": p.kinetic_energy(),
            "ycm": float(p.position[:, 1].mean()), "layer": numba.threading_layer()}


def warm_worker(t_start):
    """Seconds from interpreter start to the end of the first step (cache warm)."""
    _, eng = build(WARM_N)
    eng.start(DT)
    eng.step(DT)
    return {"seconds": time.perf_counter() - t_start}


def run_sub(args):
    """Run this script as a worker subprocess; returns its JSON result."""
    env = dict(os.environ)
    env.setdefault("PYTHONPATH", str(HERE.parent))
    if args[0] == "--worker":  # numba's pool as large as the worker's thread count
        env["NUMBA_NUM_THREADS"] = str(int(float(args[3])))
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), *args],
                         capture_output=True, text=True, env=env, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"worker {args} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


# -- LAMMPS ---------------------------------------------------------------------
def find_lammps():
    """Path of a LAMMPS binary on PATH, or None."""
    for name in ("lmp", "lmp_serial", "lmp_stable", "lmp_mpi"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def gammas():
    """LAMMPS gamma_n (1/s) of a disc pair and of a disc on a wall for restitution E_REST.

    fvdem's damping is eta = c_zeta sqrt(k m*) with c_zeta = 2 zeta(e); LAMMPS' is
    m* gamma_n, so gamma_n = c_zeta sqrt(k / m*), with m* = m/2 (pair), m (wall).
    """
    from fvdem.particles.contact import zeta_from_restitution
    m = 4.0 / 3.0 * math.pi * (0.5 * D) ** 3 * RHO
    cz = 2.0 * zeta_from_restitution(E_REST)
    return cz * math.sqrt(K_N / (0.5 * m)), cz * math.sqrt(K_N / m)


def run_lammps(exe, n, steps, mu=0.0):
    """Run the workload in LAMMPS on one core; returns ns per particle-step etc."""
    pos, (x0, x1, y0, y1) = lattice(n)
    gn, gw = gammas()
    kt = 2.0 / 7.0 * K_N
    pad = 2.0 * D
    with tempfile.TemporaryDirectory(prefix="fvdem_lmp_") as tmp:
        tmp = Path(tmp)
        lines = ["fvdem benchmark discs", "", f"{n} atoms", "1 atom types", "",
                 f"{x0 - pad:.9e} {x1 + pad:.9e} xlo xhi",
                 f"{y0 - pad:.9e} {y1 + pad:.9e} ylo yhi",
                 f"{-0.5 * D:.9e} {0.5 * D:.9e} zlo zhi", "", "Atoms # sphere", ""]
        lines += [f"{i + 1} 1 {D:.9e} {RHO:.9e} {x:.12e} {y:.12e} 0.0"
                  for i, (x, y) in enumerate(pos)]
        (tmp / "discs.data").write_text("\n".join(lines) + "\n")
        var = {"datafile": "discs.data", "kn": K_N, "gamman": gn, "gammaw": gw, "skin": SKIN,
               "g": G, "xlo": x0, "xhi": x1, "ylo": y0, "yhi": y1, "steps": steps, "dt": DT}
        if mu > 0.0:
            var.update(kt=kt, gammat=2.0 / 7.0 * gn, gammatw=2.0 / 7.0 * gw, xmu=mu)
        if mu == HERTZ:
            var.update(E=E_HZ, Ew=E_HZ / (1.0 + NU_HZ), nu=NU_HZ, eL=lammps_tsuji_e(E_REST))
        script = {HERTZ: "in.discs-hertz"}.get(mu, "in.discs-friction" if mu > 0.0
                                                  else "in.discs")
        cmd = [exe, "-in", str(HERE / "lammps" / script), "-log", "log.lammps",
               "-screen", "none", "-nocite"]
        for k, v in var.items():
            cmd += ["-var", k, repr(v) if isinstance(v, float) else str(v)]
        env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1",
                   OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        out = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, env=env, check=False)
        log = (tmp / "log.lammps").read_text() if (tmp / "log.lammps").exists() else ""
        if out.returncode != 0:
            raise RuntimeError(f"LAMMPS failed ({out.returncode}):\n{out.stdout[-2000:]}"
                               f"\n{out.stderr[-2000:]}\n{log[-2000:]}")
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", log)
    if not m:
        raise RuntimeError(f"no 'Loop time' in the LAMMPS log:\n{log[-2000:]}")
    loop = float(m.group(1))
    thermo = re.findall(rf"^\s*{steps}\s+(\S+)\s+(\S+)\s*$", log, re.MULTILINE)
    mass = re.search(r"^total mass ([0-9.eE+-]+)\s*$", log, re.MULTILINE)
    res = {"seconds": loop, "ns": loop / (n * steps) * 1e9, "procs": int(m.group(2))}
    cpu = re.search(r"([0-9.]+)% CPU use", log)
    if cpu:   # LAMMPS' own CPU share of the loop: cpu_ns is robust to a busy machine
        res["cpu_ns"] = res["ns"] * float(cpu.group(1)) / 100.0
    num = r"([0-9.eE+-]+)"
    sections = re.findall(rf"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|\s*{num}\s*\|\s*{num}",
                          log, re.MULTILINE)
    res["breakdown_ns"] = {k: float(avg) / (n * steps) * 1e9 for k, _, avg in sections}
    if thermo:
        res["ke"], res["ycm"] = float(thermo[-1][0]), float(thermo[-1][1])
    if mass:
        res["mass"] = float(mass.group(1))
    return res


def lammps_tsuji_e(e):
    """The restitution parameter for which LAMMPS 20220106's ``damping tsuji`` gives
    fvdem's damping of restitution ``e``: its alpha is Tsuji's polynomial fit of the
    parameter, fvdem's sqrt(2) times that fit (its exact alpha(e), docs/dem.md section 13);
    a head-on LAMMPS impact with the returned value rebounds with e = 0.49997 for 0.5."""
    from scipy.optimize import brentq

    from fvdem.particles.hertz import alpha_from_restitution
    a = alpha_from_restitution(e)
    return brentq(lambda q: _tsuji_poly(q) - a, 1e-3, 1.0 - 1e-9)


def _tsuji_poly(q):
    return (1.2728 - 4.2783 * q + 11.087 * q**2 - 22.348 * q**3 + 27.467 * q**4
            - 18.022 * q**5 + 4.8218 * q**6)


# -- memory-bandwidth floor and the million-grain case ------------------------------
def copy_bandwidth(mb=256, repeat=7):
    """STREAM-like copy bandwidth of one core, bytes/s: numpy copies an array of ``mb``
    MiB into another (read + write counted), best of ``repeat`` (far beyond the caches)."""
    import numpy as np
    a = np.random.default_rng(0).random(mb * 2**20 // 8)
    b = np.empty_like(a)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        np.copyto(b, a)
        best = min(best, time.perf_counter() - t)
    return 2.0 * a.nbytes / best


PASSES = {2: "two", 3: "three"}  # the frictionless step's passes: step_bytes of the floor's run


def step_bytes(eng):
    """Bytes one frictionless step moves between memory and the core, counted from the
    arrays its three passes touch: each array read once per pass (neighbours' rows are
    reused from cache), a written array once more (write-back), list build amortised
    out. Pass 1 (verlet_first): position, velocity (read + write), force, fluid force,
    mass, radius, fixed, list positions, packed rows [x, y, v~, r] (write), flags (write);
    pass 2 (hooke_pairs): each pair's grains, dashpot and force (write), the rows;
    pass 3 (hooke_sums): slots, entry offsets, entries, pair forces, rows, mass, fixed,
    force (write), velocity (read + write), fluid force."""
    p, half = eng.p, eng.half
    m = half.npair
    first = (2 * p.position.nbytes + 2 * p.velocity.nbytes + p.force.nbytes
             + p.fluid_force.nbytes + p.mass.nbytes + p.radius.nbytes + p.fixed.nbytes
             + eng.pos0.nbytes + 2 * eng.rows.nbytes + eng.flags.nbytes)
    pairs = (m * (eng.ga.itemsize + eng.gb.itemsize + half.etp.itemsize)
             + 2 * half.pf.nbytes + eng.rows.nbytes)
    sums = (eng.order.nbytes + half.gstart.nbytes + half.gent.nbytes + half.pf.nbytes
            + eng.rows.nbytes + p.mass.nbytes + p.fixed.nbytes + 2 * p.force.nbytes
            + 2 * p.velocity.nbytes + p.fluid_force.nbytes)
    return first + pairs + sums


def floor_worker(n, steps):
    """The memory-bandwidth floor of the frictionless workload of n discs beside its
    measured time (one thread)."""
    import numba
    numba.set_num_threads(1)
    p, eng = build(n)
    eng.start(DT)
    eng.step(DT)
    c0 = time.process_time()
    for _ in range(steps):
        eng.step(DT)
    cpu = time.process_time() - c0
    bw = copy_bandwidth()
    nbytes = step_bytes(eng)
    return {"n": n, "steps": steps, "bytes_per_grain": nbytes / n, "bandwidth": bw,
            "floor_ns": nbytes / bw / n * 1e9, "cpu_ns": cpu / (n * steps) * 1e9,
            "load": os.getloadavg()[0], "passes": 3}


def million_worker(n, steps):
    """A settling case of n grains (the lattice workload as a case: ``fvdem.load_case``,
    ``fvdem check``'s memory line, ``Simulation``): ``steps`` steps on one thread; memory
    per grain from ``fvdem check`` and from the growth of the peak resident set
    (resource.getrusage) over that of a 400-grain run of the same case in the same
    process (which loads every kernel first)."""
    import resource

    import numba
    numba.set_num_threads(1)
    _settling_case(400, 2)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
    out = _settling_case(n, steps)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
    return {**out, "rss_bytes": rss, "rss_before": rss0, "rss_per_grain": (rss - rss0) / n,
            "load": os.getloadavg()[0]}


def _settling_case(n, steps):
    import numpy as np
    import tomli_w

    import fvdem
    from fvdem.case import sizing
    from fvdem.tools.check import check_report
    pos, (x0, x1, y0, y1) = lattice(n)
    with tempfile.TemporaryDirectory(prefix="fvdem_million_") as tmp:
        d = Path(tmp)
        np.savetxt(d / "p.csv", np.column_stack((pos, np.full(n, 0.5 * D))), delimiter=",",
                   header="x,y,radius", comments="", fmt="%.9e")
        case = {"case": {"title": f"{n} grains settling"},
                "domain": {"origin": [x0, y0], "size": [x1 - x0, y1 - y0],
                           "gravity": [0.0, -G]},
                "particles": {"density": RHO, "diameter": D, "file": "p.csv"},
                "contact": {"stiffness": K_N, "restitution": E_REST, "damping_mode": "normal"},
                "time": {"end": 1.0, "dt": "auto"},  # stepped by hand: steps + 1 steps
                "output": {"interval": 1.0, "vtk": False}}
        (d / "case.toml").write_text(tomli_w.dumps(case))
        t0 = time.perf_counter()
        c = fvdem.load_case(d)
        mem_line = next(s for s in check_report(c) if s.startswith("memory"))
        sim = fvdem.Simulation(c, write=False)
        t_setup = time.perf_counter() - t0
        sim.step(1)
        c0 = time.process_time()
        sim.step(steps)
        cpu = time.process_time() - c0
    return {"n": n, "steps": steps, "setup_s": t_setup, "cpu_ns": cpu / (n * steps) * 1e9,
            "check_bytes_per_grain": float(sizing.GRAIN_BYTES), "check_line": mem_line,
            "dt": sim.dt, "ke": sim.particles.kinetic_energy()}


# -- driver -----------------------------------------------------------------------
def main(argv=None):  # noqa: C901
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", help="numbers of discs (10000 100000)")
    ap.add_argument("--steps", type=int, nargs="+",
                    help="timed steps, one value or one per size (2000)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of each workload, fvdem and LAMMPS interleaved; the best "
                         "CPU time of each is kept (1)")
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: default sizes 400 and 2500 discs, 50 steps")
    ap.add_argument("--no-lammps", action="store_true", help="skip LAMMPS even if installed")
    ap.add_argument("--friction", choices=("off", "on", "both", "none"), default="both",
                    help=f"workloads: frictionless, with friction mu = {MU:g}, both (both), "
                         "or none (only --hertz, --floor, --million)")
    ap.add_argument("--hertz", action="store_true",
                    help="also the frictionless Hertz workload (LAMMPS pair granular "
                         "hertz/material)")
    ap.add_argument("--floor", type=int, metavar="N",
                    help="also the memory-bandwidth floor of the frictionless workload of N")
    ap.add_argument("--million", type=int, metavar="N",
                    help="also a settling case of N grains (a few steps, memory per grain)")
    ap.add_argument("--million-steps", type=int, default=5)
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    ap.add_argument("--table", type=Path, metavar="JSON",
                    help="no runs: print the Markdown table of a --json file (docs/generate.py)")
    ap.add_argument("--worker", nargs=4, type=float, help=argparse.SUPPRESS)
    ap.add_argument("--floor-worker", nargs=2, type=int, help=argparse.SUPPRESS)
    ap.add_argument("--million-worker", nargs=2, type=int, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.table:
        print(markdown(json.loads(a.table.read_text())), end="")
        return
    if a.worker:
        n, steps, threads, mu = a.worker
        print(json.dumps(worker(int(n), int(steps), int(threads), mu)))
        return
    if a.floor_worker:
        print(json.dumps(floor_worker(*a.floor_worker)))
        return
    if a.million_worker:
        print(json.dumps(million_worker(*a.million_worker)))
        return
    if a.sizes is None:
        a.sizes = [400, 2500] if a.quick else [10000, 100000]
    if a.steps is None:
        a.steps = [50 if a.quick else 2000]
    if len(a.steps) not in (1, len(a.sizes) or 1):
        ap.error("--steps takes one value or one per size")
    steps_of = dict(zip(a.sizes, a.steps * len(a.sizes) if len(a.steps) == 1 else a.steps))
    if min(a.steps) < 10 or min(a.sizes, default=1) < 1 or min(a.threads) < 1:
        ap.error("need --steps >= 10 and positive --sizes and --threads")
    exe = None if a.no_lammps else find_lammps()

    mus = {"off": [0.0], "on": [MU], "both": [0.0, MU], "none": []}[a.friction]
    mus += [HERTZ] if a.hertz else []
    for mu in mus:                                                  # populate the numba cache
        run_sub(["--worker", str(WARM_N), "2", str(a.threads[0]), str(mu)])
    warms = [_warm_once() for _ in range(3)]
    warm_in, warm_proc = min(w[0] for w in warms), min(w[1] for w in warms)

    rows = []
    for mu in mus:
        for n in a.sizes:
            steps = steps_of[n]
            row = {"n": n, "mu": mu, "steps": steps, "fvdem": {}, "loads": []}
            for _ in range(a.repeat):  # fvdem then LAMMPS: both see the same machine load
                row["loads"].append(round(os.getloadavg()[0], 2))
                for t in a.threads:
                    r = run_sub(["--worker", str(n), str(steps), str(t), str(mu)])
                    old = row["fvdem"].get(t)
                    row["fvdem"][t] = r if old is None or r["cpu_ns"] < old["cpu_ns"] else old
                if exe:
                    try:
                        r = run_lammps(exe, n, steps, mu)
                    except RuntimeError as err:
                        print(f"LAMMPS run for N = {n} failed, skipped: {err}", file=sys.stderr)
                    else:
                        old = row.get("lammps")
                        key = "cpu_ns" if "cpu_ns" in r else "ns"
                        if old is None or r[key] < old[key]:
                            row["lammps"] = r
            rows.append(row)
            print(f"  done N = {n}, mu = {mu:g}", file=sys.stderr, flush=True)
    extras = {}
    if a.floor:
        extras["floor"] = run_sub(["--floor-worker", str(a.floor), "300"])
        print(f"  done floor N = {a.floor}", file=sys.stderr, flush=True)
    if a.million:
        extras["million"] = run_sub(["--million-worker", str(a.million), str(a.million_steps)])
        print(f"  done million N = {a.million}", file=sys.stderr, flush=True)
    res = {"measured": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "steps": a.steps, "load_average_end": round(os.getloadavg()[0], 2),
           "repeat": a.repeat, "lammps": exe, "rows": rows, "warm_start": warm_in,
           "warm_process": warm_proc, **extras}
    if a.json:
        a.json.write_text(json.dumps(res, indent=1, default=str) + "\n")
    if rows:
        report(rows, a, exe, warm_in, warm_proc)
    print(markdown(json.loads(json.dumps(res, default=str))))  # as --table renders it


def _n(x):
    return f"{x:,}".replace(",", " ")


def _workload(mu):
    return {0.0: "frictionless", HERTZ: "Hertz, frictionless"}.get(mu, f"friction {mu:g}")


#: issue 19's targets for fvdem / LAMMPS (one core)
TARGETS = {0.0: 0.5, MU: 0.6}


def markdown(res) -> str:
    """The Markdown tables of a ``--json`` file: ns per particle-step (CPU time of one
    thread where measured, else wall time), the 2-thread speed-up (wall time), LAMMPS on
    one core and the ratio; the final state of both codes; the bandwidth floor and the
    million-grain case when measured."""
    head = f"Measured {res['measured']}"
    if res.get("load_average_end") is not None:
        head += f", load average {res['load_average_end']:g} at the end"
    if res.get("repeat", 1) > 1:
        head += f", best of {res['repeat']} interleaved runs"
    if res.get("source"):
        head += f" ({res['source']})"
    lines = [head + ":", ""]
    rows = res.get("rows", [])
    new = any("loads" in r for r in rows)
    if new:
        lines += ["| workload | N | steps | load | fvdem 1 thread (CPU) | 2 threads (wall) | "
                  "speed-up (wall) | LAMMPS 1 core (CPU) | fvdem / LAMMPS | target |",
                  "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
    else:
        lines += ["| N | fvdem 1 thread | fvdem 2 threads | 2-thread speed-up | LAMMPS 1 core "
                  "| fvdem 1T / LAMMPS |", "|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        f1, f2 = r["fvdem"].get("1"), r["fvdem"].get("2")
        lm = r.get("lammps")
        n = f"{r['n']:,}".replace(",", " ")
        if not new:
            n += f", friction {r['mu']:g}" if r["mu"] else ""
            cells = [n, f"{f1['ns']:.1f}", f"{f2['ns']:.1f}" if f2 else "-",
                     f"{f1['ns'] / f2['ns']:.2f}" if f2 else "-",
                     (f"{lm['ns']:.1f}" + (" (`gran/hooke/history`)" if r["mu"] else ""))
                     if lm else "-", f"{f1['ns'] / lm['ns']:.2f}" if lm else "-"]
        else:
            lcpu = lm.get("cpu_ns", lm["ns"]) if lm else None
            loads = r["loads"]
            cells = [_workload(r["mu"]), n, str(r["steps"]),
                     f"{min(loads):g}-{max(loads):g}", f"{f1['cpu_ns']:.1f}",
                     f"{f2['ns']:.1f}" if f2 else "-",
                     f"{f1['ns'] / f2['ns']:.2f}" if f2 else "-",
                     f"{lcpu:.1f}" if lm else "-",
                     f"**{f1['cpu_ns'] / lcpu:.2f}**" if lm else "-",
                     f"<= {TARGETS[r['mu']]:g}" if r["mu"] in TARGETS else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    if new and any("ke" in (r.get("lammps") or {}) for r in rows):
        lines += ["", "The final state of both codes (translational kinetic energy, mean "
                  "height; fvdem's 1-thread run):", "",
                  "| workload | N | KE fvdem (J) | KE LAMMPS (J) | mean y fvdem (mm) "
                  "| mean y LAMMPS (mm) |", "|---|---:|---:|---:|---:|---:|"]
        for r in rows:
            f1, lm = r["fvdem"]["1"], r.get("lammps") or {}
            if "ke" in lm:
                lines.append(f"| {_workload(r['mu'])} | {_n(r['n'])} | {f1['ke']:.4e} | "
                             f"{lm['ke']:.4e} | {f1['ycm'] * 1e3:.5f} | "
                             f"{lm['ycm'] * 1e3:.5f} |")
    if res.get("warm_start") is not None:
        lines += ["", f"JIT warm start {res['warm_start']:.2f} s ({res['warm_process']:.2f} s "
                  "with the interpreter)."]
    fl = res.get("floor")
    if fl:
        lines += ["", f"Memory-bandwidth floor, frictionless, {_n(fl['n'])} discs: a step moves "
                  f"{fl['bytes_per_grain']:.0f} B per grain (`step_bytes`: the arrays its "
                  f"{PASSES[fl.get('passes', 2)]} passes read and write), one core copies "
                  f"{fl['bandwidth'] / 1e9:.1f} GB/s "
                  "(numpy copy of 256 MiB, read + write), so the floor is "
                  f"{fl['floor_ns']:.1f} ns per particle-step; measured "
                  f"{fl['cpu_ns']:.1f} ns (CPU), **{fl['cpu_ns'] / fl['floor_ns']:.2f}x** the "
                  f"floor (load {fl['load']:.1f})."]
    mi = res.get("million")
    if mi:
        lines += ["", f"{_n(mi['n'])} grains settling (the lattice as a case: "
                  f"`fvdem.load_case`, `Simulation`, {mi['steps']} steps, one thread): set-up "
                  f"{mi['setup_s']:.0f} s, {mi['cpu_ns']:.0f} ns per particle-step (CPU), "
                  f"peak resident set {mi['rss_bytes'] / 2**30:.2f} GiB, "
                  f"**{mi['rss_per_grain']:.0f} B per grain** above the interpreter's "
                  f"(resource.getrusage); `fvdem check`: {mi['check_bytes_per_grain']:.0f} B "
                  f"per grain (\"{mi['check_line']}\")."]
    return "\n".join(lines) + "\n"


def report(rows, a, exe, warm_in, warm_proc):
    """Print the results table."""
    t1 = a.threads[0]
    head = f"{'N':>8}{'mu':>5} " + "".join(f"{f'fvdem {t}T':>11}" for t in a.threads)
    head += "".join(f"{f'x {t}T/{t1}T':>10}" for t in a.threads[1:])
    if exe:
        head += f"{'LAMMPS 1c':>11}{'src/fvdem/LMP':>11}"
    print(f"DEM benchmark: {' / '.join(map(str, a.steps))} steps, dt = {DT:g} s, "
          f"d = {D * 1e3:g} mm, "
          f"pitch = {PITCH * 1e3:g} mm, k = {K_N:g} N/m, e = {E_REST:g}, gravity; "
          f"mu > 0: friction, k_t = 2/7 k, eta_t = 2/7 eta")
    print("ns per particle-step (lower is better); ratio src/fvdem/LMP < 1 means fvdem is faster")
    print(head)
    print("-" * len(head))
    for r in rows:
        f = r["fvdem"]
        line = f"{r['n']:>8}{r['mu']:>5g} " + "".join(_cell(f[t]) for t in a.threads)
        line += "".join(f"{f[t1]['ns'] / f[t]['ns']:>10.2f}" for t in a.threads[1:])
        if exe:
            lm = r.get("lammps")
            line += (f"{lm['ns']:>11.1f}{f[t1]['ns'] / lm['ns']:>11.2f}" if lm
                     else f"{'failed':>11}{'':>11}")
        print(line)
    print(f"JIT warm start (import + set-up + first step, {WARM_N} discs, cache warm): "
          f"{warm_in:.2f} s ({warm_proc:.2f} s with interpreter start)")
    print("fvdem details (best of 10 chunks, ns per particle-step; 1-min load average):")
    for r in rows:
        print(f"  N = {r['n']}, mu = {r['mu']:g}: " + ", ".join(
            f"{t}T best {v['ns_best_chunk']:.1f} (cpu {v['cpu_ns']:.1f}, load {v['load']:.1f})"
            for t, v in r["fvdem"].items()))
    if any(disturbed(r["fvdem"][t]) for r in rows for t in a.threads):
        print("* its threads got less than 90 % of a core each: another process was running, "
              "so that figure is inflated (the best chunk is more representative)")
    if exe:
        print(f"LAMMPS: {exe}, one core, its 'Loop time' / (N * steps)")
        for r in rows:
            lm, f = r.get("lammps"), r["fvdem"][t1]
            tag = f"N = {r['n']}, mu = {r['mu']:g}"
            if lm and "cpu_ns" in lm:
                print(f"  {tag}: LAMMPS cpu {lm['cpu_ns']:.1f} ns, fvdem 1T cpu "
                      f"{f['cpu_ns']:.1f} ns, ratio {f['cpu_ns'] / lm['cpu_ns']:.2f} (CPU time)")
            if lm and "mass" in lm:
                print(f"  {tag}: total mass LAMMPS {lm['mass']:.6e} kg, fvdem "
                      f"{r['n'] * 4 / 3 * math.pi * (D / 2) ** 3 * RHO:.6e} kg")
            if lm and "ke" in lm:
                print(f"  {tag}: final translational KE fvdem {f['ke']:.4e} J, LAMMPS "
                      f"{lm['ke']:.4e} J; mean y fvdem {f['ycm'] * 1e3:.5f} mm, LAMMPS "
                      f"{lm['ycm'] * 1e3:.5f} mm")
    else:
        print("LAMMPS: not found on PATH (lmp, lmp_serial, lmp_stable), comparison skipped")


def _cell(res):
    """Table cell: ns per particle-step, starred when the run was disturbed."""
    mark = "*" if disturbed(res) else " "
    return f"{res['ns']:>10.1f}{mark}"


def disturbed(res):
    """True when the worker's threads had less than 90 % of a core each (a busy machine)."""
    return res["cpu_ns"] < 0.9 * res["threads"] * res["ns"]


def _warm_once():
    """One warm-start measurement in a fresh interpreter, s."""
    code = ("import time; t0 = time.perf_counter(); import sys; "
            f"sys.path.insert(0, {str(HERE)!r}); import dem; "
            "print(dem.json.dumps(dem.warm_worker(t0)))")
    env = dict(os.environ)
    env.setdefault("PYTHONPATH", str(HERE.parent))
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)
    total = time.perf_counter() - t0
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds"], total


if __name__ == "__main__":
    main()
