"""`manage.py migrate` makes the database cache's table (config.apps), where the rate limits count
when no Redis is set: a deployment that only migrates cannot forget `createcachetable`."""

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_migrate_on_a_new_database_makes_the_cache_table(tmp_path):
    env = {**os.environ, "HEADMOTION_VAR_DIR": str(tmp_path), "DATABASE_URL": ""}
    env.pop("REDIS_URL", None)
    subprocess.run(
        [sys.executable, "manage.py", "migrate", "-v", "0"],
        cwd=ROOT, env=env, check=True, capture_output=True,
    )  # fmt: skip
    with sqlite3.connect(tmp_path / "db.sqlite3") as database:
        tables = {row[0] for row in database.execute("select name from sqlite_master")}
    assert "headmotion_cache" in tables
