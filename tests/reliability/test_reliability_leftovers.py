"""Issue 21's leftovers: probe 12 refused by the run itself (sliver gas cells), and the
adversarial pass's F5 (an edited inflow table resumed silently), F9 (an absurd finite
inflow failed inside the solver), M1 (a typo in a patch taken for a second value), M3
(SIMPLE's periodic refusal listed half the allowed values), M4 (a pour's "nan in the
bulk") and M5 (a pour's box refused as a "random fill's"); docs/reliability.md rows 12,
9f-9h."""

from __future__ import annotations

import shlex

import pytest
from test_reliability_resume import run

import fvdem
from fvdem.case.checks import MAX_CELL_ASPECT, MAX_GAS_SPEED
from fvdem.case.fingerprint import fingerprint_changes, physics_fingerprint
from fvdem.tools.cli import main

GAS = {"time.end": 0.004, "output.interval": 0.002, "output.checkpoint_interval": 0.002}


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


# ------------------------------------------------------------ probe 12: sliver gas cells
@pytest.mark.parametrize("cmd", ["run", "check"])
def test_sliver_gas_cells_are_refused_by_the_run_in_one_line(case_dir, capsys, cmd):
    """`fluid.cells = [1000000, 2]` on the 88 x 176 mm bed: cells 8.8e-8 m x 0.088 m (the
    probe ran 323 s, then failed its first AMG solve); refused before anything is built."""
    d = case_dir("bed", GAS)
    argv = [cmd, str(d), "--set", "fluid.cells=[1000000, 2]"]
    assert main(argv + (["--no-progress"] if cmd == "run" else [])) == 2
    err = one_line(capsys)
    assert "(--set fluid.cells): 'fluid.cells' = [1000000, 2] makes gas cells of aspect " \
           "ratio 1e+06 (dx = 8.8e-08 m, dy = 0.088 m" in err
    assert f"at most {MAX_CELL_ASPECT:g}" in err and "benchmarks/sliver_cells.py" in err
    assert "e.g. fluid.cells = [1000, 2000] (square)" in err  # as many cells, square
    assert not (d / "VTK").exists() and not (d / "log.fvdem").exists()


def test_cells_at_the_limit_run_and_just_above_are_refused(case_dir, capsys):
    d = case_dir("bed", GAS)
    n = int(MAX_CELL_ASPECT)  # [n, 2] on the bed: dy / dx = n exactly
    assert run(d, "--set", f"fluid.cells=[{n}, 2]") == 0
    assert fvdem.read(d).times[-1] == pytest.approx(0.004)
    assert main(["check", str(d), "--set", f"fluid.cells=[{n + 1}, 2]"]) == 2
    assert f"aspect ratio {n + 1:.3g}" in one_line(capsys)


def test_check_gives_no_modelled_figure_for_long_cells_too_large_to_measure(case_dir,
                                                                            capsys):
    """[25, 12000] (3e5 cells, aspect 240: accepted, above the 2e5 measured): the costs
    modelled on near-square cells do not hold, so no figure is given."""
    d = case_dir("bed", {"time.end": 0.001})
    assert main(["check", str(d), "--set", "fluid.cells=[25, 12000]"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("estimate"))
    assert line.startswith("estimate  none: warning: 'fluid.cells' = [25, 12000] makes cells "
                           "of aspect ratio 240 ")
    assert main(["check", str(d)]) == 0  # 10 x 20 square cells: measured as before
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("estimate"))
    assert "measured on" in line


# ------------------------------------------------------------ F9: absurd finite inflows
@pytest.mark.parametrize("value, key, shown", [
    ("{velocity=[0.0, 1e300]}", "fluid.boundaries.bottom.velocity", "[0.0, 1e+300] m/s"),
    ("{velocity=[0.0, 1e5]}", "fluid.boundaries.bottom.velocity", "gas speed of 1e+05 m/s"),
    ("{flux=1e300}", "fluid.boundaries.bottom.flux", "1e+300 m^2/s"),
    ("{velocity={mean=[0.0, 1.0], amplitude=[0.0, 1e300], frequency=1.0}}",
     "fluid.boundaries.bottom.velocity", "gas speed of 1e+300 m/s"),
    ("[{span=[0.0, 0.044], kind='closed'}, {span=[0.044, 0.088], velocity=[0.0, 1e300]}]",
     "fluid.boundaries.bottom[1].velocity", "gas speed of 1e+300 m/s"),
    ("{pressure=1e300}", "fluid.boundaries.bottom.pressure", "at most 1e+12 Pa"),
])
def test_an_absurd_finite_gas_value_is_refused_at_load_naming_its_key(case_dir, capsys,
                                                                       value, key, shown):
    d = case_dir("bed", GAS)
    assert main(["check", str(d), "--set", f"fluid.boundaries.bottom={value}"]) == 2
    err = one_line(capsys)
    assert f"'{key}' = " in err and shown in err
    assert "SIMPLE failed" not in err and "linear solve" not in err


def test_an_absurd_value_in_an_inflow_table_and_a_moving_wall(case_dir, capsys):
    d = case_dir("bed", GAS, files={"in.csv": "t,u,v\n0,0,0.01\n1,0,1e300\n"})
    assert main(["check", str(d), "--set",
                 "fluid.boundaries.bottom={velocity={table='in.csv'}}"]) == 2
    err = one_line(capsys)
    assert "'fluid.boundaries.bottom.velocity' = from table in.csv" in err
    assert "gas speed of 1e+300 m/s" in err
    assert main(["check", str(d), "--set", "fluid.simple.viscous=true", "--set",
                 "fluid.boundaries.left={wall_velocity=[0.0, 1e300]}"]) == 2
    assert "'fluid.boundaries.left.wall_velocity' = [0.0, 1e+300] m/s" in one_line(capsys)
    # a fast but possible jet (the jet-bed case blows 15 m/s) is accepted
    assert main(["check", str(d), "--set",
                 f"fluid.boundaries.bottom={{velocity=[0.0, {MAX_GAS_SPEED / 50:g}]}}"]) == 0
    assert capsys.readouterr().err == ""


# ------------------------------------------------------------ F5: an edited inflow table
def test_an_edited_inflow_table_is_refused_on_resume_naming_the_table(case_dir, capsys):
    table = {"fluid.boundaries.bottom": {"velocity": {"table": "in.csv"}}}
    d = case_dir("bed", {**GAS, **table}, files={"in.csv": "t,u,v\n0,0,0.01\n1,0,0.02\n"})
    assert run(d) == 0
    assert run(d, "--resume", "--set", "time.end=0.006") == 0  # the same table: resumes
    (d / "in.csv").write_text("t,u,v\n0,0,0.01\n1,0,0.05\n")  # the same name, new rows
    capsys.readouterr()
    assert run(d, "--resume", "--set", "time.end=0.008") == 2
    err = capsys.readouterr().err
    assert "physics changed" in err and "fluid.boundaries.bottom.tables: 'in.csv sha256 " in err
    assert run(d, "--resume", "--changed", "--set", "time.end=0.008") == 0  # on purpose


def test_a_checkpoint_older_than_the_table_record_still_resumes(make_case, tmp_path):
    case = make_case("bed", {"fluid.boundaries.bottom": {"velocity": {"table": "in.csv"}}},
                     files={"in.csv": "t,u,v\n0,0,0.01\n1,0,0.02\n"})
    new = physics_fingerprint(case)
    assert new["fluid.boundaries.bottom.tables"].startswith("in.csv sha256 ")
    old = {k: v for k, v in new.items() if not k.endswith(".tables")}
    assert fingerprint_changes(old, new) == []
    edited = {**new, "fluid.boundaries.bottom.tables": "in.csv sha256 0000000000000000"}
    (line,) = fingerprint_changes(edited, new)
    assert line.startswith("fluid.boundaries.bottom.tables: 'in.csv sha256 0000000000000000'")


# ------------------------------------------------------------ M1, M3: patch and side values
@pytest.mark.parametrize("patch, part", [
    ("colour=1", "unknown key 'fluid.boundaries.bottom[0].colour' (allowed in a patch: span, "
               "kind, wall_velocity, velocity, flux, pressure)"),
    ("velocty=[0.0, 1.0]", "unknown key 'fluid.boundaries.bottom[0].velocty' (did you mean "
                           "'fluid.boundaries.bottom[0].velocity'?)"),
])
def test_an_unknown_key_in_a_patch_is_named_as_such(case_dir, capsys, patch, part):
    d = case_dir("bed", GAS)
    value = f"[{{span=[0.0, 0.088], kind='closed', {patch}}}]"
    assert main(["check", str(d), "--set", f"fluid.boundaries.bottom={value}"]) == 2
    err = one_line(capsys)
    assert part in err and "give one value per patch" not in err


def test_a_periodic_side_under_simple_lists_every_value_simple_takes(case_dir, capsys):
    d = case_dir("bed", GAS)
    assert main(["check", str(d), "--set", "fluid.boundaries.left='periodic'", "--set",
                 "fluid.boundaries.right='periodic'", "--set",
                 "domain.boundaries.left='periodic'", "--set",
                 "domain.boundaries.right='periodic'"]) == 2
    err = capsys.readouterr().err
    assert '"no-slip", "outflow", {wall_velocity}, {velocity}, {flux}, {pressure}' in err
    assert "the Darcy model has periodic sides" in err


# ------------------------------------------------------------ M4, M5: the pour's lines
def test_a_shallow_pour_has_no_nan_and_a_narrow_pour_box_is_a_pours(case_dir, capsys):
    d = case_dir("box", {"time.end": 0.001})
    shallow = "particles.region=[{fill='pour', box=[0.0, 0.0, 0.05, 0.05], count=10}]"
    assert main(["check", str(d), "--set", shallow]) == 0
    out = capsys.readouterr().out
    assert " nan " not in out and "no bulk fraction (the bed is less than 5 largest" in out
    narrow = "particles.region=[{fill='pour', box=[0.0, 0.0, 0.003, 0.05], count=5}]"
    assert main(["check", str(d), "--set", narrow]) == 2
    err = one_line(capsys)
    assert "the pour fill's box [0.0, 0.0, 0.003, 0.05] m is narrower" in err


# ------------------------------------------------------------ the loader and CLI, once more
def test_an_empty_region_table_and_a_negative_index_are_blamed_once(case_dir, capsys):
    d = case_dir("box", {"time.end": 0.001})
    assert main(["check", str(d), "--set", "particles.region={}"]) == 2
    err = capsys.readouterr().err
    assert "missing required key 'particles.region[0].fill'" in err
    assert "no grains" not in err  # the region was given (and refused): not a second line
    assert main(["check", str(d), "--set", "particles.region[-1].count=3"]) == 2
    err = one_line(capsys)
    assert err.startswith("error: --set: 'particles.region[-1].count': [-1] is not an index")


def test_a_new_stopped_before_its_copy_is_in_place_leaves_nothing(case_dir, capsys,
                                                                  monkeypatch):
    from test_reliability_deletes import Interrupt
    src = case_dir("box", {"time.end": 0.001}, name="src")
    dst = src.parent / "copy"
    with monkeypatch.context() as m:
        stop = Interrupt(m, 0)  # the copy's rename into place
        assert main(["new", str(dst), "--from", str(src)]) == 130
    assert stop.fired and not dst.exists()
    assert sorted(p.name for p in src.parent.iterdir()) == ["src"]  # no partial copy
    assert main(["new", str(dst), "--from", str(src)]) == 0  # not "already exists"
    assert (dst / "case.toml").read_bytes() == (src / "case.toml").read_bytes()


@pytest.mark.parametrize("name, is_dir, words", [
    ("VTK", False, "is a file where fvdem needs a folder: move it aside"),
    ("checkpoints", False, "is a file where fvdem needs a folder: move it aside"),
    ("log.fvdem", True, "is a folder where fvdem writes a file: move it aside")])
def test_a_file_where_a_folder_belongs_says_so_and_the_command_runs(case_dir, capsys, name,
                                                                    is_dir, words):
    """Was: "check the disk and the file's permissions" for EEXIST / EISDIR."""
    d = case_dir("box", {"time.end": 0.002, "output.interval": 0.001})
    (d / name).mkdir() if is_dir else (d / name).write_text("mine")
    assert run(d) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{d / name}" in err and words in err
    argv = shlex.split(err.split("then continue with `")[1].split("`")[0])
    assert argv[:3] == ["fvdem", "run", str(d)]  # the verified continuation (row 6a)
    (d / name).rename(d.parent / "aside")
    assert main([*argv[1:], "--no-progress"]) == 0  # once moved aside, it runs
