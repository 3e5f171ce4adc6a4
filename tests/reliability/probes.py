"""Issue 21's rerun: the 48 probe groups of the adversarial pass, each held by tests.

The issue names twelve failed probes and the categories of all 48 groups (disk full at
seven moments; kills during resume, overwrite, clean, compare and sweep; two sweeps at
once; odd paths; numeric extremes); the other 36 are reconstructed from those categories
here, each with the tests that reproduce it. :data:`EXTRA` adds the practitioner's list
of the issue and the adversarial report's F1-F10 and M1-M5 (/work/notes/adversarial.md).
Every test named is an ordinary test of the suite (CI runs it); this script reruns them
all and prints the table probe -> held / failed::

    NUMBA_NUM_THREADS=1 python tests/reliability/probes.py              # the table
    NUMBA_NUM_THREADS=1 python tests/reliability/probes.py --write      # and into
                                        # benchmarks/results/probes.md (docs/reliability.md)

A group holds when every test named for it passed (a parametrized test: every case, or
those whose id holds the given text). ``tests/reliability/test_probes_registry.py``
checks that every name here is a test that exists.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
R = "tests/reliability/"
DEL, HINT, OUT = R + "test_reliability_deletes.py", R + "test_reliability_hints.py", \
    R + "test_reliability_outputs.py"
RES, SIG, SER = R + "test_reliability_resume.py", R + "test_reliability_signals.py", \
    R + "test_reliability_series.py"
LEFT, RERUN = R + "test_reliability_leftovers.py", R + "test_reliability_rerun.py"
SWEEP, ERR = "tests/tools/test_sweep.py", "tests/tools/test_case_errors.py"

#: (group, category, what was done, [(test file, function[, text the param id holds])])
GROUPS = [
    # ---- the twelve that failed (the numbered list)
    ("1", "kill during clean / sweep --force", "a deletion stopped at any file leaves the "
     "whole run or a run not marked done",
     [(DEL, "test_an_interrupted_clean_leaves_the_whole_run_or_none_marked_done"),
      (DEL, "test_an_interrupted_emptying_by_sweep_force_never_leaves_a_marker"),
      (DEL, "test_clean_of_a_sweep_run_takes_its_marker_first")]),
    ("2", "two commands at once", "`fvdem run CASE` while CASE's sweep runs: only its own "
     "temporaries removed", [(DEL, "test_a_run_removes_only_its_own_temporaries")]),
    ("3", "odd paths", "a lock that is a symlink, dangling link or hard link; created "
     "O_EXCL, O_NOFOLLOW",
     [(DEL, "test_a_lock_that_is_a_link_is_refused_and_nothing_written_through_it"),
      (DEL, "test_the_lock_is_created_exclusive_and_never_followed")]),
    ("4", "numeric extremes", "domain.origin = [1e12, 0]: refused; 1000 m: the run of origin 0",
     [(HINT, "test_a_domain_far_from_zero_is_refused_naming_domain_origin")]),
    ("5", "odd paths", "`fvdem new X/sub --from X`: refused, nothing created",
     [(DEL, "test_new_into_its_own_source_is_refused_and_creates_nothing")]),
    ("6", "disk full (1 of 7): before the first checkpoint",
     "every file, or log.fvdem at start: the proposed command runs",
     [(HINT, "test_a_full_disk_before_the_first_checkpoint_proposes_a_command_that_runs")]),
    ("7", "kill during resume", "a checkpoint of another case: named with its own step",
     [(HINT, "test_a_checkpoint_of_another_case_is_named_with_its_own_step"),
      (HINT, "test_a_moved_case_or_a_new_seed_still_resumes")]),
    ("8", "odd paths", "a read-only case that never ran: `fvdem run PATH`, no placeholder",
     [(HINT, "test_a_read_only_case_that_never_ran_proposes_no_placeholder")]),
    ("9", "numeric extremes", "NaN in a region: one line",
     [(HINT, "test_a_nan_in_a_region_is_one_line")]),
    ("10", "numeric extremes", "velocity 1e308: the blow-up line, no numpy warning",
     [(HINT, "test_an_absurd_velocity_blows_up_without_a_numpy_warning")]),
    ("11", "kill during sweep", "SIGTERM / SIGUSR1 / Ctrl-C to `fvdem sweep`: 143 / 138 / 130 "
     "and the command", [(HINT, "test_a_signal_to_a_sweep_exits_128_plus_n_with_the_command_"
                               "to_continue")]),
    ("12", "numeric extremes", "fluid.cells = [1000000, 2]: the run refuses (aspect > 300); "
     "no modelled figure for long cells",
     [(LEFT, "test_sliver_gas_cells_are_refused_by_the_run_in_one_line"),
      (LEFT, "test_cells_at_the_limit_run_and_just_above_are_refused"),
      (LEFT, "test_check_gives_no_modelled_figure_for_long_cells_too_large_to_measure")]),
    # ---- disk full at the other six moments
    ("13", "disk full (2 of 7): a VTK piece", "one line, the run resumes to a straight run's "
     "files", [(OUT, "test_a_full_or_read_only_disk_mid_run_is_one_line_and_the_run_resumes",
                "a VTK piece")]),
    ("14", "disk full (3 of 7): a CSV append", "the same",
     [(OUT, "test_a_full_or_read_only_disk_mid_run_is_one_line_and_the_run_resumes",
       "a CSV append")]),
    ("15", "disk full (4 of 7): a checkpoint", "the same",
     [(OUT, "test_a_full_or_read_only_disk_mid_run_is_one_line_and_the_run_resumes",
       "a checkpoint")]),
    ("16", "disk full (5 of 7): log.fvdem mid-run", "the same",
     [(OUT, "test_a_full_or_read_only_disk_mid_run_is_one_line_and_the_run_resumes",
       "the log")]),
    ("17", "disk full (6 of 7): inside an atomic write", "the old file survives, no .tmp",
     [(R + "test_atomic.py", "test_disk_full_is_one_output_error_and_the_old_file_survives"),
      (R + "test_checkpoint.py", "test_disk_full_while_saving_leaves_the_old_checkpoint_"
                                 "and_no_tmp")]),
    ("18", "disk full (7 of 7): read-only mid-run", "EROFS at each moment: one line, resumes",
     [(OUT, "test_a_full_or_read_only_disk_mid_run_is_one_line_and_the_run_resumes", "30-")]),
    # ---- kills and signals
    ("19", "kill during run", "SIGKILL after a checkpoint: --resume gives the straight files",
     [(RES, "test_a_killed_run_resumes_to_the_same_files"),
      (SER, "test_an_undamaged_killed_run_still_resumes_to_the_same_files")]),
    ("20", "kill during run", "SIGTERM / SIGUSR1 / SIGINT to `fvdem run`: checkpoint, exact "
     "resume", [(SIG, "test_a_signal_writes_a_checkpoint_and_the_resumed_run_is_exact"),
                (SIG, "test_a_second_signal_while_the_process_exits_keeps_the_first_status")]),
    ("21", "kill during resume", "stopped at any of the first 32 file operations of a "
     "resume: the next resume gives the straight files",
     [(RERUN, "test_a_resume_stopped_at_any_file_operation_resumes_to_the_same_files")]),
    ("22", "kill during overwrite", "an --overwrite stopped at a file operation: the next "
     "--overwrite gives a fresh run's files",
     [(RERUN, "test_an_overwrite_stopped_at_any_file_operation_leaves_a_case_that_reruns")]),
    ("23", "kill during compare", "SIGTERM to `fvdem compare`: 143 and the command",
     [(RERUN, "test_a_signal_to_compare_exits_143_with_the_command_to_continue")]),
    ("24", "kill during sweep", "a killed worker's run is retried and resumes",
     [(SWEEP, "test_killed_worker_run_is_retried_and_resumes")]),
    ("25", "kill during clean", "a dead run's lock and temporaries taken over, logged",
     [(SIG, "test_a_killed_runs_lock_and_temporaries_are_taken_over_and_logged")]),
    # ---- two at once
    ("26", "two sweeps at once", "the second is refused before it empties a directory",
     [(SWEEP, "test_a_second_sweep_of_a_case_is_refused_and_deletes_nothing")]),
    ("27", "two commands at once", "a live run in a sweep directory is never emptied",
     [(SWEEP, "test_a_live_run_in_a_sweep_directory_is_never_emptied")]),
    ("28", "two commands at once", "a second run and `fvdem clean` beside a live run: exit 5",
     [(SIG, "test_a_live_run_refuses_a_second_run_and_clean")]),
    ("29", "two commands at once", "racing runs: exactly one holds the lock",
     [(R + "test_lock.py", "test_exactly_one_of_several_racing_runs_gets_the_lock"),
      (R + "test_lock.py", "test_refused_acquire_leaves_the_holders_lock_intact")]),
    # ---- resume corners
    ("30", "kill during resume", "a damaged newest checkpoint: the newest good one",
     [(RES, "test_a_damaged_newest_checkpoint_falls_back_to_the_newest_good_one"),
      (RES, "test_no_readable_checkpoint_is_one_line")]),
    ("31", "kill during resume", "a lost, cut or stale .pvd index: rebuilt, no piece rewritten",
     [(RES, "test_a_lost_or_cut_pvd_index_is_rebuilt_and_no_piece_is_overwritten")]),
    ("32", "kill during resume", "CSV rows damaged before the checkpoint: refused, nothing cut",
     [(SER, "test_a_damaged_series_before_the_checkpoint_is_refused"),
      (RES, "test_a_garbled_csv_row_before_the_checkpoint_is_one_line")]),
    ("33", "kill during resume", "changed physics refused naming each key; --changed on "
     "purpose", [(RES, "test_changed_physics_is_refused_naming_each_key"),
                 (RES, "test_keys_the_state_cannot_follow_are_refused_even_with_changed")]),
    ("34", "kill during resume", "a checkpoint between gas steps: identical gas outputs",
     [(RES, "test_gas_outputs_are_identical_after_a_checkpoint_between_gas_steps")]),
    ("35", "kill during overwrite", "a plain rerun refused, --overwrite replaces, stale "
     "outputs of another kind", [(OUT, "test_a_plain_rerun_is_refused_and_deletes_nothing"),
                                 (OUT, "test_overwrite_replaces_the_earlier_run"),
                                 (OUT, "test_stale_outputs_of_another_kind_are_never_mixed_in")]),
    # ---- odd paths
    ("36", "odd paths", "a path with a space and a table --set: the printed command runs in "
     "a shell", [(RES, "test_the_printed_resume_command_with_a_table_override_runs_in_a_shell")]),
    ("37", "odd paths", "particles.file a link to /dev/zero, a directory: one line",
     [(ERR, "test_a_particles_file_that_is_not_a_regular_file_is_refused")]),
    ("38", "odd paths", "no case.toml, a missing case directory for the lock",
     [(ERR, "test_missing_case_toml"),
      (R + "test_lock.py", "test_missing_case_directory_is_an_output_error")]),
    ("39", "odd paths", "an unwritable or read-only directory, a file where a folder belongs: "
     "names the file and what to do",
     [(R + "test_atomic.py", "test_unwritable_directory_names_the_file_and_what_to_do"),
      (R + "test_atomic.py", "test_read_only_directory_for_real"),
      (LEFT, "test_a_file_where_a_folder_belongs_says_so_and_the_command_runs")]),
    ("40", "odd paths", "`fvdem new` into a nested folder of its source, --at into it, "
     "stopped before its copy is in place",
     [(RERUN, "test_a_plain_new_copies_once_and_a_nested_source_folder_is_refused"),
      (RERUN, "test_new_at_a_time_into_its_own_source_is_refused"),
      (LEFT, "test_a_new_stopped_before_its_copy_is_in_place_leaves_nothing")]),
    # ---- numeric extremes
    ("41", "numeric extremes", "x = 1e300, r = 1e-300, density 1e-300, damping 1e300",
     [(ERR, "test_magnitudes_a_float_cannot_run_are_one_line"),
      (ERR, "test_grain_at_1e300_is_outside_the_domain")]),
    ("42", "numeric extremes", "NaN and inf in the particles file and gravity",
     [(ERR, "test_csv_nan_position"), (ERR, "test_csv_infinite_velocity"),
      (ERR, "test_non_finite_gravity_message_says_finite")]),
    ("43", "numeric extremes", "output intervals far below the contact step (1e-12 for 1e-2)",
     [(R + "test_extend_run.py", "test_an_interval_far_below_the_contact_step_is_refused"),
      (R + "test_extend_run.py", "test_intervals_each_allowed_but_without_a_common_step_"
                                 "are_refused")]),
    ("44", "numeric extremes", "an inflow of 1e300 (velocity, flux, sinusoid, table, wall, "
     "pressure)", [(LEFT, "test_an_absurd_finite_gas_value_is_refused_at_load_naming_its_key"),
                   (LEFT, "test_an_absurd_value_in_an_inflow_table_and_a_moving_wall")]),
    ("45", "numeric extremes", "every grain leaves through an outlet: the run ends, resumes",
     [(RERUN, "test_a_run_whose_grains_all_leave_through_an_outlet_ends_and_resumes")]),
    # ---- bad input at the command line
    ("46", "odd --set values", "malformed --set keys, an index out of range, the region hint",
     [(ERR, "test_override_with_a_malformed_key_is_one_line"),
      (ERR, "test_override_of_a_missing_region_names_the_count"),
      (HINT, "test_a_region_key_without_its_index_hints_the_index"),
      (LEFT, "test_an_empty_region_table_and_a_negative_index_are_blamed_once")]),
    ("47", "kill during resume", "an edited inflow table: refused on resume naming it",
     [(LEFT, "test_an_edited_inflow_table_is_refused_on_resume_naming_the_table"),
      (LEFT, "test_a_checkpoint_older_than_the_table_record_still_resumes")]),
    ("48", "odd --set values", "an unknown key inside a patch, SIMPLE's periodic values",
     [(LEFT, "test_an_unknown_key_in_a_patch_is_named_as_such"),
      (LEFT, "test_a_periodic_side_under_simple_lists_every_value_simple_takes")]),
]

#: the practitioner's list of the issue and the adversarial report (not among the 48)
EXTRA = [
    ("U1", "practitioner", "pip install ., run, pip install -e ., run (slow: ~7 min)",
     [(R + "test_numba_cache.py", "test_install_run_reinstall_editable_run"),
      (R + "test_numba_cache.py", "test_the_cache_goes_to_the_user_cache_folder_unless_numba_"
                                  "cache_dir_is_set")]),
    ("U2", "practitioner", "dp of the first log line after --resume",
     [(HINT, "test_the_first_log_line_after_a_resume_shows_the_pressure_drop_of_before")]),
    ("U3", "practitioner", "a plain --resume of a finished run says how to extend it",
     [(HINT, "test_a_plain_resume_of_a_finished_run_says_how_to_extend_it")]),
    ("U4", "practitioner", "particles.region.fraction hints particles.region[0].fraction",
     [(HINT, "test_a_region_key_without_its_index_hints_the_index")]),
    ("U5", "practitioner", "fvdem new leaves figures/; darcy-units end line in tau",
     [(RERUN, "test_a_plain_new_copies_once_and_a_nested_source_folder_is_refused"),
      (HINT, "test_a_darcy_units_case_ends_with_its_own_time_unit")]),
    ("U6", "practitioner", "ParaView states frame the domain; legends carry units",
     [("tests/tools/test_pvstate.py", "test_state_frames_the_domain_and_its_legends_give_"
                                      "units")]),
    ("F1", "adversarial", "plain `fvdem new` (was EEXIST), into a nested folder (RecursionError)",
     [(RERUN, "test_a_plain_new_copies_once_and_a_nested_source_folder_is_refused")]),
    ("F2", "adversarial", "`fvdem new --at` into its own source",
     [(RERUN, "test_new_at_a_time_into_its_own_source_is_refused")]),
    ("F3", "adversarial", "every grain leaves through an outlet",
     [(RERUN, "test_a_run_whose_grains_all_leave_through_an_outlet_ends_and_resumes")]),
    ("F4", "adversarial", "grain patch spans of a darcy-units case converted from l0",
     [(RERUN, "test_grain_patches_of_a_darcy_units_case_are_converted")]),
    ("F5", "adversarial", "an edited inflow table resumed silently",
     [(LEFT, "test_an_edited_inflow_table_is_refused_on_resume_naming_the_table")]),
    ("F6", "adversarial", "a missing start-state gas file (was 'cannot write', exit 3)",
     [(RERUN, "test_a_missing_start_state_gas_file_names_its_key")]),
    ("F9", "adversarial", "an absurd finite inflow (1e300) failed in the solver",
     [(LEFT, "test_an_absurd_finite_gas_value_is_refused_at_load_naming_its_key")]),
    ("M1", "adversarial", "an unknown key in a patch taken for a second value",
     [(LEFT, "test_an_unknown_key_in_a_patch_is_named_as_such")]),
    ("M3", "adversarial", "SIMPLE's periodic refusal listed half its values",
     [(LEFT, "test_a_periodic_side_under_simple_lists_every_value_simple_takes")]),
    ("M4", "adversarial", "a shallow pour's 'nan in the bulk'",
     [(LEFT, "test_a_shallow_pour_has_no_nan_and_a_narrow_pour_box_is_a_pours")]),
    ("M5", "adversarial", "a narrow pour box called a random fill's",
     [(LEFT, "test_a_shallow_pour_has_no_nan_and_a_narrow_pour_box_is_a_pours")]),
]

#: items of the lists above with no test in this tree, and why (shown as such in the table)
NOT_HERE = [
    ("U7", "practitioner", "README's figures say what they were measured on",
     "documentation, not a probe (README is the lead's)"),
    ("F7", "adversarial", "an [[output.average]] window with no sample",
     "setup3's branch (not in this tree)"),
    ("F8", "adversarial", "a folder named fvdem in the working directory hides the package",
     "not fixed: setuptools' editable finder runs after the path finder (see the notes)"),
    ("F10", "adversarial", "two pour refusals that name neither region nor key",
     "setup3's branch (not in this tree)"),
    ("M2", "adversarial", "'fluid.boundaries.botom': did you mean",
     "fixed by the lead before this rerun; tested in tests/tools/test_case_errors.py"),
]


def node_ids(groups):
    return sorted({f"{f}::{name}" for *_, tests in groups for f, name, *_ in tests})


class _Outcomes:
    """A pytest plugin: nodeid -> "passed" / "failed" / "skipped" of each test run."""

    def __init__(self):
        self.items = {}

    def pytest_runtest_logreport(self, report):
        if report.when == "call" or report.outcome != "passed":
            if report.outcome != "passed" or report.nodeid not in self.items:
                self.items[report.nodeid] = report.outcome


def verdict(outcomes, tests):
    """("held" | "failed" | "not run", "n tests") of one group from the outcomes: held when
    none failed and one passed at least (a test skipped here, e.g. the real read-only
    directory when running as root, is counted as skipped beside the others)."""
    seen = []
    for f, name, *part in tests:
        prefix = f"{f}::{name}"
        hits = [o for nid, o in outcomes.items() if (nid == prefix or nid.startswith(
            prefix + "[")) and (not part or part[0] in nid)]
        if not hits:
            return "not run", str(len(seen))
        seen += hits
    passed, skipped = seen.count("passed"), seen.count("skipped")
    n = f"{passed}" + (f" (+{skipped} skipped)" if skipped else "")
    if passed + skipped < len(seen):
        return "failed", n
    return ("held" if passed else "not run"), n


def table(outcomes, groups=GROUPS, extra=EXTRA):
    lines = ["| probe | category | what | result | tests |", "|---|---|---|---|---:|"]
    counts = {}
    for gid, cat, what, tests in [*groups, *extra]:
        result, n = verdict(outcomes, tests)
        if gid.isdigit():
            counts[result] = counts.get(result, 0) + 1
        lines.append(f"| {gid} | {cat} | {what} | {result} | {n} |")
    for gid, cat, what, why in NOT_HERE:
        lines.append(f"| {gid} | {cat} | {what} | not here: {why} | 0 |")
    held = counts.get("held", 0)
    lines.append("")
    lines.append(f"{held} of {len(groups)} probe groups held"
                 + "".join(f", {v} {k}" for k, v in sorted(counts.items()) if k != "held")
                 + " (`python tests/reliability/probes.py`).")
    return "\n".join(lines) + "\n"


def main(argv=None):
    import pytest
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write", action="store_true",
                    help="also write the table to benchmarks/results/probes.md")
    ap.add_argument("--no-slow", action="store_true", help="leave out the slow install test")
    a = ap.parse_args(argv)
    ids = node_ids([*GROUPS, *EXTRA])
    if a.no_slow:
        ids = [i for i in ids if "test_install_run_reinstall_editable_run" not in i]
    import os
    os.chdir(ROOT)
    plugin = _Outcomes()
    pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", str(ROOT), *ids],
                plugins=[plugin])
    text = table(plugin.items)
    print(text)
    if a.write:
        (ROOT / "benchmarks" / "results" / "probes.md").write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
