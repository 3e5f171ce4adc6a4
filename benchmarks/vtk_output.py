"""VTK output formats (docs/design-notes.md, "Output"): what each piece costs.

Gas: the fields a run writes (``cell_data()`` of the model after one gas step, with
the model's units and the time) on the mesh of ``cases/tsuji-fluidized-bed`` (SIMPLE,
15 x 45 cells) and ``cases/darcy-falling-layer`` (Darcy, 30 x 30), written

* as fvdem writes them: VTK ImageData (``.vti``, :func:`fvdem.io.vtk.write_fluid_vti`:
  no coordinates, no connectivity, raw appended zlib data);
* through meshio as an UnstructuredGrid of quads (``.vtu``: the nodes, four indices, an
  offset and a type per cell, base64 inline zlib data), annotated and renamed as the
  grains' pieces are (:func:`fvdem.io.vtu.write_vtu`).

Grains: the pieces of the same cases (meshio ``.vtu``, :func:`write_particles_vtu`).

Times are CPU times of the process (``time.process_time``), so that other work on a
shared machine does not inflate them. Per piece and precision: bytes, write time (median
of ``--repeat`` atomic writes, with
fsync, as a run writes them, into ``--dir``: by default /dev/shm, where fsync costs
nothing, so the figure is the format's cost), read time by ``fvdem.read``'s reader, and,
where ParaView's ``pvpython`` is installed, ParaView's load time: ``OpenDataFile`` +
``UpdatePipeline`` (the reader proxy, as the GUI opens a file) and the bare VTK XML
reader's ``Update`` of ParaView's VTK, each the median of ``--repeat`` after one warm-up
load, in one pvpython process. Prints Markdown; ``--docs`` also writes it to
``benchmarks/results/vtk_output.md``, which docs/design-notes.md includes
(``python docs/generate.py`` rewrites the page from it).

``--tree DIR`` measures the fvdem of another checkout (``git archive 4ae8375 | tar -x -C
DIR``: the grains as fvdem wrote them before meshio); a tree without meshio's writer
skips meshio's quads.

Run: ``python benchmarks/vtk_output.py [--repeat 30] [--docs] [--tree DIR]``. Timings
depend on the machine; nothing here is asserted.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as a script: one thread each (an import leaves the env)
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_tree = sys.argv[sys.argv.index("--tree") + 1] if "--tree" in sys.argv[:-1] else ROOT
sys.path.insert(0, str(_tree))

import meshio  # noqa: E402

import fvdem  # noqa: E402
import fvdem.io.vtk as vtk  # noqa: E402
from fvdem.io.run_output import particle_arrays  # noqa: E402
from fvdem.tools.sweep.cli import positive_int  # noqa: E402

try:
    from fvdem.io.vtu import write_vtu
except ImportError:  # fvdem before meshio
    write_vtu = None
read_piece = getattr(vtk, "read_piece", None) or __import__(
    "fvdem.io.vtkxml", fromlist=["read_vtk_xml"]).read_vtk_xml

GRAINS = "fvdem" if write_vtu is None else "meshio"  # who writes the grains' pieces
CASES = {"tsuji-fluidized-bed": "Tsuji bed (SIMPLE)", "darcy-falling-layer": "Darcy layer",
         "settling-box": "settling box (grains only)"}
STEPS = {"tsuji-fluidized-bed": 280, "darcy-falling-layer": 200, "settling-box": 2000}
RESULTS = ROOT / "benchmarks" / "results" / "vtk_output.md"  # docs/design-notes.md includes it

PV_SCRIPT = """
import json, sys, time
from paraview.simple import OpenDataFile, Delete
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLUnstructuredGridReader


def proxy(f):
    r = OpenDataFile(f)
    r.UpdatePipeline()
    Delete(r)


def bare(f):
    r = (vtkXMLImageDataReader if f.endswith(".vti") else vtkXMLUnstructuredGridReader)()
    r.SetFileName(f)
    r.Update()


def median(load, f, n):
    load(f)  # warm-up
    ts = []
    for _ in range(n):
        t0 = time.process_time()
        load(f)
        ts.append(time.process_time() - t0)
    return sorted(ts)[len(ts) // 2]


out = {f: (median(proxy, f, int(sys.argv[1])), median(bare, f, int(sys.argv[1])))
       for f in sys.argv[2:]}
print("PV" + json.dumps(out))
sys.stdout.flush()
import os
os._exit(0)
"""


def write_fluid_quads(path, grid, cell_data, precision, time_, units):
    """The gas fields as meshio writes them: an UnstructuredGrid of quads (cell i + nx j)."""
    nx, ny = grid.nx, grid.ny
    xn, yn = grid.nodes()
    pts = np.column_stack([xn.T.ravel(), yn.T.ravel(), np.zeros(xn.size)]).astype(precision)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    n0 = (i + (nx + 1) * j).ravel()
    quads = np.column_stack([n0, n0 + 1, n0 + nx + 2, n0 + nx + 1]).astype(np.int64)
    cd = {k: [vtk._image_array(k, v, grid.shape, "cell data", precision)]
          for k, v in cell_data.items()}
    write_vtu(path, meshio.Mesh(pts, [("quad", quads)], cell_data=cd), time_,
              vtk._units(cd, units))


def _pyvista():
    try:
        import pyvista
    except ImportError:
        return None
    return pyvista


def write_fluid_pyvista(pv, path, grid, cell_data, precision):
    """The same image written by VTK's own writer through pyvista (zlib, appended raw;
    no units, no TimeValue, not atomic)."""
    img = pv.ImageData(dimensions=(grid.nx + 1, grid.ny + 1, 1), origin=(*grid.origin, 0.0),
                       spacing=(grid.dx, grid.dy, grid.dx))
    for k, v in cell_data.items():
        img.cell_data[k] = vtk._image_array(k, v, grid.shape, "cell data", precision)
    img.save(path, binary=True, compression="zlib")


def dependencies() -> str:
    """Installed size (the wheels' RECORD) and import time of meshio and pyvista + VTK."""
    from importlib.metadata import PackageNotFoundError, distribution
    lines = ["| package | version | installed MB | `import` s |", "|---|---|---:|---:|"]
    for mod, dists in (("meshio", ("meshio", "rich")), ("pyvista", ("pyvista", "vtk"))):
        try:
            ds = [distribution(d) for d in dists]
        except PackageNotFoundError:
            continue
        size = sum(f.size or 0 for d in ds for f in d.files) / 1e6
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", f"import {mod}"], check=True)
        t1 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        t = (t1 - t0) - (time.perf_counter() - t1)
        names = " + ".join(f"{d.metadata['Name']} {d.version}" for d in ds)
        lines.append(f"| {mod} | {names} | {size:.1f} | {t:.2f} |")
    return "\n".join(lines)


def state(name):
    """A case's grains and gas after :data:`STEPS` DEM steps (20 gas steps; the settling
    box's grains falling): every array varies, as in a run's frames."""
    sim = fvdem.Simulation(fvdem.load_case(ROOT / "cases" / name))
    sim.step(STEPS[name])
    return sim


def median_time(f, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.process_time()
        f()
        ts.append(time.process_time() - t0)
    return sorted(ts)[len(ts) // 2]


def writers(sim, prec):
    """What each piece is written by: name -> (extension, write(path))."""
    grid, units, p = sim.fluid.grid, sim.fluid.UNITS, sim.particles
    gas = sim.fluid.cell_data() if grid is not None else None
    out = {} if grid is None else {"gas .vti (fvdem)": (".vti", lambda f: vtk.write_fluid_vti(
        f, grid, gas, precision=prec, time=0.5, units=units))}
    if write_vtu is not None and grid is not None:
        out["gas .vtu quads (meshio)"] = (".vtu", lambda f: write_fluid_quads(
            f, grid, gas, prec, 0.5, units))
    pv = _pyvista()
    if pv is not None and grid is not None:
        out["gas .vti (pyvista)"] = (".vti", lambda f: write_fluid_pyvista(pv, f, grid, gas,
                                                                          prec))
    out[f"grains .vtu ({GRAINS})"] = (".vtu", lambda f: vtk.write_particles_vtu(
        f, p.position, particle_arrays(p), precision=prec, time=0.5))
    return out


def measure(repeat, tmp):
    rows = []
    for name, label in CASES.items():
        sim = state(name)
        grid = sim.fluid.grid
        for prec in ("float64", "float32"):
            for what, (ext, write) in writers(sim, prec).items():
                f = tmp / f"{name}_{prec}_{len(rows)}{ext}"
                w = median_time(lambda f=f, write=write: write(f), repeat)
                r = median_time(lambda f=f: read_piece(f), repeat)
                n = sim.particles.n if what.startswith("grains") else grid.nx * grid.ny
                mesh = "no gas" if grid is None else f"{grid.nx} x {grid.ny}"
                rows.append({"case": label, "mesh": mesh, "what": what,
                             "n": n, "precision": prec, "bytes": f.stat().st_size,
                             "write_ms": 1e3 * w, "read_ms": 1e3 * r, "file": str(f)})
    pv = shutil.which("pvpython")
    if pv:
        script = tmp / "pvload.py"
        script.write_text(PV_SCRIPT)
        out = subprocess.run([pv, str(script), str(repeat), *(r["file"] for r in rows)],
                             capture_output=True, text=True, timeout=1200)
        line = [ln for ln in out.stdout.splitlines() if ln.startswith("PV")]
        loads = json.loads(line[0][2:]) if line else {}
        for r in rows:
            r["paraview_ms"], r["vtk_ms"] = (1e3 * t for t in loads.get(r["file"], (0, 0)))
    return rows


def table(rows) -> str:
    pv = any(r.get("paraview_ms") for r in rows)
    head = ("| case, mesh | piece | precision | bytes | bytes per cell or grain | write ms | "
            "read ms" + (" | ParaView load ms | VTK reader ms" if pv else "") + " |")
    lines = [head, "|" + "---|" * 3 + "---:|" * (4 + 2 * pv)]
    for r in rows:
        cells = [f"{r['case']}, {r['mesh']}", r["what"], r["precision"], f"{r['bytes']:,}",
                 f"{r['bytes'] / r['n']:.1f} ({r['n']})", f"{r['write_ms']:.2f}",
                 f"{r['read_ms']:.2f}"]
        if pv:
            cells += [f"{r['paraview_ms']:.2f}", f"{r['vtk_ms']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ratios(rows) -> str:
    """meshio's quads against the image, per case and precision."""
    out = []
    for label in CASES.values():
        for prec in ("float64", "float32"):
            a = {r["what"]: r for r in rows if r["case"] == label and r["precision"] == prec}
            if "gas .vtu quads (meshio)" not in a:
                continue
            vti, vtu = a["gas .vti (fvdem)"], a["gas .vtu quads (meshio)"]
            s = (f"* {label}, {prec}: meshio's quads are {vtu['bytes'] / vti['bytes']:.2f}x "
                 f"the bytes and {vtu['write_ms'] / vti['write_ms']:.2f}x the write time of "
                 f"the image")
            if vti.get("paraview_ms") and vtu.get("paraview_ms"):
                s += (f", {vtu['paraview_ms'] / vti['paraview_ms']:.2f}x ParaView's load time "
                      f"and {vtu['vtk_ms'] / vti['vtk_ms']:.2f}x its VTK reader's")
            out.append(s + ".")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=positive_int, default=30, help="timings of each (median)")
    ap.add_argument("--docs", action="store_true",
                    help=f"write the tables to {RESULTS.relative_to(ROOT)} (docs/design-notes.md "
                    "includes them: then run python docs/generate.py)")
    ap.add_argument("--dir", default="/dev/shm" if Path("/dev/shm").is_dir() else None,
                    help="where the pieces are written (default /dev/shm: no disk in the "
                    "write time)")
    ap.add_argument("--tree", help="measure the fvdem of this checkout")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(dir=args.dir) as t:
        rows = measure(args.repeat, Path(t))
    tree = f" --tree {args.tree}" if args.tree else ""
    text = (f"{table(rows)}\n\n{ratios(rows)}\n\n{dependencies()}\n\n"
            f"(`python benchmarks/vtk_output.py --repeat {args.repeat}{tree}` in {args.dir}; "
            f"meshio {meshio.__version__}; CPU times of one process; write = encode + atomic "
            "rename with fsync; import: wall time of a fresh interpreter less a bare one, "
            "dependencies included.)")
    print(text)
    if args.docs:  # docs/design-notes.md includes it: `python docs/generate.py` after this
        RESULTS.write_text(text + "\n")


if __name__ == "__main__":
    main()
