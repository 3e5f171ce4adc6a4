"""tests/reliability/probes.py names tests that exist: the table of issue 21's rerun cannot
point at a test that was renamed or removed, and it holds 48 distinct probe groups."""

from __future__ import annotations

import ast
from pathlib import Path

import probes


def _functions(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}


def test_every_probe_names_tests_that_exist():
    missing = []
    for gid, _cat, _what, tests in [*probes.GROUPS, *probes.EXTRA]:
        assert tests, gid
        for f, name, *_ in tests:
            path = probes.ROOT / f
            if not path.is_file() or name not in _functions(path):
                missing.append(f"{gid}: {f}::{name}")
    assert missing == []


def test_there_are_48_distinct_groups_and_the_table_counts_them():
    ids = [g[0] for g in probes.GROUPS]
    assert len(ids) == 48 and len(set(ids)) == 48
    outcomes = {f"{f}::{name}" + (f"[{part[0]}]" if part else ""): "passed"
                for *_, tests in probes.GROUPS for f, name, *part in tests}
    text = probes.table(outcomes, extra=[])
    assert "48 of 48 probe groups held" in text
    first = probes.GROUPS[0][3][0]
    outcomes[f"{first[0]}::{first[1]}"] = "failed"
    assert "47 of 48 probe groups held, 1 failed" in probes.table(outcomes, extra=[])


def test_a_skip_beside_a_pass_holds_and_a_skip_alone_is_not_run():
    tests = [("a.py", "test_x"), ("a.py", "test_y")]
    assert probes.verdict({"a.py::test_x": "passed", "a.py::test_y": "skipped"}, tests) == \
        ("held", "1 (+1 skipped)")
    assert probes.verdict({"a.py::test_x": "skipped", "a.py::test_y": "skipped"}, tests)[0] \
        == "not run"
    assert probes.verdict({"a.py::test_x[1]": "passed", "a.py::test_x[2]": "failed",
                           "a.py::test_y": "passed"}, tests) == ("failed", "2")
