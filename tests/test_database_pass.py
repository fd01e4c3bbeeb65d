"""make test's second pass (``pytest --database-only``, on PostgreSQL in CI): it selects the tests
that touch the database and leaves out those marked ``engine_independent`` (docs/development.md,
"On both databases")."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
# Modules of each kind: the exports' queries (run again) beside a pure function, a page's script
# (every browser test is marked), the media's bytes and headers (marked module-wide).
FILES = [
    "tests/evaluation/browser/test_consent_count.py",
    "tests/evaluation/survey/test_stimulus_media.py",
    "tests/evaluation/analysis/test_exports.py",
]


def collected(*options: str) -> list[str]:
    env = {key: value for key, value in os.environ.items() if key != "DATABASE_URL"}
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-n", "0",
         "--collect-only", "-q", *options, *FILES],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    return [line for line in result.stdout.splitlines() if "::" in line]


@pytest.mark.slow  # a collection in a process of its own
def test_the_second_pass_leaves_out_the_engine_independent_and_database_free_tests():
    second = collected("--database-only")
    assert not any("browser/" in test or "test_stimulus_media" in test for test in second)
    # An export's query runs again; a function of no database does not.
    assert any("test_the_json_export_holds_the_same_ratings" in test for test in second)
    assert not any("test_numbers_are_never_quoted" in test for test in second)
