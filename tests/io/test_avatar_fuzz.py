"""The avatar reader fuzz in CI: a fixed seed and a short run (tests/io/avatar_fuzz.py has
the harness; AVATAR_FUZZ_CASES runs more, docs/reliability.md gives a long run's figures)."""

from __future__ import annotations

import os
import sys

import pytest

from tests.io.avatar_fuzz import KINDS, make_cases, run_cases

CASES = int(os.environ.get("AVATAR_FUZZ_CASES", "120"))
SEED = 15


@pytest.mark.skipif(sys.platform == "win32", reason="resource.setrlimit is POSIX")
def test_mutated_avatars_exit_0_or_2_with_one_line_under_1_gb_and_10_s(tmp_path):
    results = run_cases(make_cases(tmp_path, CASES, SEED))
    assert results["failures"] == []
    assert results["ran"] == CASES
    assert all(results["by_kind"][kind] >= CASES // len(KINDS) for kind in KINDS)
    # the mutations reach both outcomes: some files still load, some are refused
    assert results["exit_0"] > 0 and results["exit_2"] > 0
