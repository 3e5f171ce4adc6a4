"""fvdem plot and fvdem snapshot: PNGs from a case's outputs, drawn where the data are.

The monitor plots are checked for existence and content (the curves are the series'
columns); the bed weight per area against the simulation's own masses; the snapshot's
discs and field image against the grains' positions and radii and the mesh extent.
"""

from __future__ import annotations

import numpy as np
import pytest

import fvdem
from conftest import written_bed_run
from fvdem.tools.cli import main
from fvdem.tools.plot import bed_weight_per_area, monitor_plots
from fvdem.tools.snapshot import default_field, draw, snapshot



@pytest.fixture(scope="module")
def bed(tmp_path_factory):
    """A short SIMPLE run: a fixed bed, 20 free grains above it, outputs written."""
    return written_bed_run(tmp_path_factory, "plot")


def test_monitor_plots_written(bed, tmp_path):
    import matplotlib.image as mpimg
    paths = monitor_plots(bed.case.path, tmp_path)
    names = {p.name for p in paths}
    assert {"energy.png", "overlaps.png", "gas_solver.png", "pressure_drop.png"} <= names
    for p in paths:
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
        assert img[..., :3].std() > 0.01  # not a blank canvas


def test_bed_weight_per_area_is_the_free_grains_weight(bed):
    p = bed.particles
    free = ~p.fixed
    lx, depth = bed.case.domain.size[0], bed.case.domain.depth
    want = p.mass[free].sum() * 9.81 / (lx * depth)
    assert bed_weight_per_area(fvdem.read(bed.case.path)) == pytest.approx(want, rel=1e-12)


def test_snapshot_draws_grains_and_field_where_they_are(bed):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    r = fvdem.read(bed.case.path)
    part, gas, g = r.particles(-1), r.fluid(-1), r.grid
    bounds = (g.origin[0], g.origin[1], g.origin[0] + g.lx, g.origin[1] + g.ly)
    fig, ax = plt.subplots()
    coll, image, label = draw(ax, part, gas, bounds, "pressure", r.units("fluid"))
    np.testing.assert_array_equal(coll.get_offsets(), bed.particles.position)
    np.testing.assert_array_equal(coll.get_widths(), 2 * bed.particles.radius)  # data units
    np.testing.assert_array_equal(image.get_array(), bed.fluid.pressure.T)  # row j = y
    assert image.get_extent() == [bounds[0], bounds[2], bounds[1], bounds[3]]
    assert label == "pressure [Pa]"
    fixed = coll.get_facecolor()[bed.particles.fixed]
    np.testing.assert_allclose(fixed[:, :3], 0.55)
    _, image, label = draw(ax, part, gas, bounds, "gas_velocity" if "gas_velocity" in gas
                           else default_field(gas))
    plt.close(fig)
    assert default_field(gas) == "pressure"
    out = snapshot(bed.case.path, time=0.004)
    assert out.name == "snapshot_t0.005.png" and out.stat().st_size > 10_000
    with pytest.warns(fvdem.errors.FvdemWarning, match="no output near t = 7 s"):  # not silent
        snapshot(bed.case.path, time=7.0)


def test_cli_plot_and_snapshot(bed, tmp_path, capsys):
    assert main(["plot", str(bed.case.path), "--output", str(tmp_path / "p")]) == 0
    assert "energy.png" in capsys.readouterr().out
    out = tmp_path / "s.png"
    assert main(["snapshot", str(bed.case.path), "--field", "none", "--output", str(out)]) == 0
    assert out.exists()
    # what the user asked for is not there: exit 2 (bad input), not 1 ("a bug in fvdem")
    assert main(["snapshot", str(bed.case.path), "--field", "bogus"]) == 2
    err = capsys.readouterr().err
    assert "no gas field 'bogus'" in err and "pressure" in err
    assert main(["snapshot", str(bed.case.path), "--time", "nan"]) == 2
    assert "--time nan" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["snapshot", str(empty)]) == 2
    assert "not a case directory (no case.toml)" in capsys.readouterr().err
    (empty / "case.toml").write_text((bed.case.path / "case.toml").read_text())
    assert main(["snapshot", str(empty)]) == 2  # a case that never ran
    assert "no VTK output" in capsys.readouterr().err


def test_plot_of_a_case_that_never_ran_is_one_line_and_writes_nothing(case_dir, capsys):
    d = case_dir("box")
    capsys.readouterr()
    assert main(["plot", str(d)]) == 2  # was: exit 0, nothing printed, an empty plots/
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no postProcessing" in err and "fvdem run" in err
    assert sorted(p.name for p in d.iterdir()) == ["case.toml"]
    assert main(["plot", str(d / "missing")]) == 2
    assert "no such case directory" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["plot", "snapshot"])
def test_plot_of_a_sweep_folder_names_its_runs(case_dir, capsys, command):
    """`fvdem plot CASE/sweep` (a folder of runs, no case.toml) said "run the case first:
    fvdem run CASE/sweep", a command that cannot work; it now names the runs inside."""
    d = case_dir("box", name="sweep/a=1")
    capsys.readouterr()
    assert main([command, str(d.parent)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a case directory (no case.toml)" in err
    assert f"the case directories in it: a=1 (e.g. `fvdem {command} {d}`)" in err
    assert not (d.parent / "plots").exists()


@pytest.mark.parametrize("content", [b"", b"time [s],kinetic_energy [J]\n"])
def test_plot_of_series_without_rows_is_one_line_and_writes_nothing(case_dir, capsys,
                                                                    content):
    d = case_dir("box")
    (d / "postProcessing").mkdir()
    (d / "postProcessing" / "dem.csv").write_bytes(content)  # a 0-byte file, a header only
    capsys.readouterr()
    assert main(["plot", str(d)]) == 2  # was: exit 0, nothing printed, an empty plots/
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no rows to plot in postProcessing/dem.csv" in err
    assert "fvdem run" in err and not (d / "plots").exists()


def test_snapshot_of_a_time_past_the_last_output_draws_the_last(bed):
    r = fvdem.read(bed.case.path)
    last = len(r.times) - 1
    assert last > 0
    assert r.index(1e300) == last and r.index(-1e300) == 0  # was 0: 1e300 - t all equal
    assert r.index(float(r.times[-1]) + 1.0) == last
    with pytest.warns(fvdem.errors.FvdemWarning, match="no output near"):
        out = snapshot(bed.case.path, time=1e300)
    assert out.name == f"snapshot_t{float(r.times[-1]):g}.png"


def test_gallery_page_lists_every_committed_figure():
    """docs/gallery.md is what fvdem_studies.gallery generates, and it links every PNG of
    cases/*/figures (no stale figure left out, none linked that does not exist)."""
    from fvdem_studies.gallery import CASES, ENTRIES, PAGE, page
    assert PAGE.read_text() == page(), "regenerate: python -m fvdem_studies.gallery --page"
    linked = {CASES / e.name / "figures" / f for e in ENTRIES for f in e.figures}
    committed = set(CASES.glob("*/figures/*.png"))
    assert linked == committed, (linked ^ committed)
    assert {e.name for e in ENTRIES} == {p.parent.name for p in CASES.glob("*/case.toml")}


def test_gallery_entries_cite_the_figures_the_readme_cites():
    """The gallery's one-liners and the README's case table name the same seed figures
    (they disagreed on the channels: 5.1-5.3 / 5.4-5.7 against the seed's 5.1-5.4 even,
    5.5-5.7 uneven)."""
    import re

    from fvdem_studies.gallery import ENTRIES, ROOT
    readme = (ROOT / "README.md").read_text()
    figs = r"seed Figs (\d+\.\d+)[-–](\d+\.\d+)"
    in_readme = {m[1]: (m[2], m[3]) for m in
                 re.finditer(r"\| `cases/([\w-]+)` \| " + figs, readme)}
    in_gallery = {e.name: m.groups() for e in ENTRIES if (m := re.search(figs, e.about))}
    assert in_gallery and set(in_gallery) <= set(in_readme)
    assert {n: in_readme[n] for n in in_gallery} == in_gallery


def test_gallery_outside_a_source_checkout_says_so(monkeypatch, tmp_path, capsys):
    import fvdem_studies.gallery as gallery
    monkeypatch.setattr(gallery, "CASES", tmp_path / "cases")
    monkeypatch.setattr(gallery, "PAGE", tmp_path / "docs" / "gallery.md")
    assert gallery.main(["--page"]) == 2
    assert "source checkout" in capsys.readouterr().err
    assert not (tmp_path / "docs").exists()


@pytest.mark.parametrize("raised", ["OutputError", "OSError"])
def test_a_read_only_case_tells_plot_to_run_again_not_to_resume(bed, monkeypatch, capsys,
                                                                raised):
    # the hint "then continue with `fvdem run CASE --resume`" is a run's; for plot,
    # snapshot, new, clean it printed CASE literally and proposed the wrong command
    import errno

    from fvdem.errors import output_error

    def read_only(*args, **kwargs):
        exc = PermissionError(errno.EROFS, "Read-only file system", str(bed.case.path))
        raise output_error(exc) if raised == "OutputError" else exc
    monkeypatch.setattr("fvdem.tools.plot.monitor_plots", read_only)
    assert main(["plot", str(bed.case.path)]) == 3
    err = capsys.readouterr().err
    assert "then run the command again" in err and "--resume" not in err, err


def test_snapshot_of_a_darcy_units_case_says_the_outputs_in_tau(make_case):
    """``--time`` is in seconds; in a darcy-units case (times in tau everywhere else) the
    warning for a time outside the outputs says so and gives them in tau."""
    case = make_case("darcy-layer", {"time.end": 0.5, "output.interval": 0.25})
    fvdem.Simulation(case).run()
    with pytest.warns(fvdem.errors.FvdemWarning,
                      match=r"darcy units: its outputs run from 0 to 0\.5 tau, and --time "
                            r"is in seconds \(1 tau = "):
        snapshot(case.path, time=10.0)
