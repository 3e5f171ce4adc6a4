"""``python -m fvdem_studies.regimes [--table] [--out docs/studies/figures]``.

Without ``--table``: measure the Darcy rows (``benchmarks/darcy_dilute.py``, a few
seconds), write ``regimes_darcy.csv``, ``regimes.png`` and print the tables. With
``--table``: print the map's table from the committed CSVs only (what
``docs/generate.py`` runs for docs/studies/regimes.md); ``--suite``: the table of the
uniform-bed tests.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from fvdem_studies.regimes import classify, data  # noqa: E402
from fvdem_studies.runs import read_table, write_table  # noqa: E402


def inputs(out, measure_darcy):
    """(lone, beds, darcy rows) from the files; the Darcy rows measured or read back."""
    lone = {name: data.lone_grain(name) for _, name, _ in classify.ROWS}
    beds = data.bed_permeability(figures=out)
    path = Path(out) / "regimes_darcy.csv"
    if measure_darcy:
        rows = data.darcy_rows()
        if rows:
            write_table(path, rows)
    else:
        rows = read_table(path) if path.exists() else None
    return lone, beds, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description="the regime map of docs/studies/regimes.md")
    ap.add_argument("--out", type=Path, default=data.FIGURES)
    ap.add_argument("--table", action="store_true", help="the map's table from the CSVs")
    ap.add_argument("--suite", action="store_true", help="the uniform-bed tests' table")
    a = ap.parse_args(argv)
    if a.suite:
        print(classify.suite_table())
        return
    t0 = time.time()
    lone, beds, rows = inputs(a.out, measure_darcy=not a.table)
    print(classify.table(lone, beds, rows))
    if a.table:
        return
    from fvdem_studies.regimes.figure import figure
    print(figure(lone, beds, rows, a.out / "regimes.png"))
    print(f"wall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
