"""Fixtures of the load and fault tests: a small experiment of real rendered stimuli, the
database the run goes to, and a throwaway PostgreSQL cluster of the test's own."""

import fcntl
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from bench.load.server import free_port
from bench.load.small import small_study
from synthesis import paths

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def small_manifest():
    """3 phrases x 4 conditions, rendered at 64 px (built once, kept under var/bench/). The
    folder is shared by make test's processes (pytest-xdist): one builds it, the others wait."""
    out = ROOT / paths.var_dir() / "bench" / "load-small"
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        return small_study(out)


@pytest.fixture
def database_url():
    """None for a SQLite file; with DATABASE_URL set (CI's second run), its PostgreSQL server,
    on which the run creates and drops a scratch database of its own."""
    return os.environ.get("DATABASE_URL") or None


def _postgres_bin() -> Path | None:
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/initdb"))
    return found[-1].parent if found else None


class Cluster:
    """A PostgreSQL cluster in a temporary folder, on a port of its own, run by ``postgres``
    (initdb and pg_ctl refuse root). Never the machine's own server on 5432."""

    def __init__(self, bin_dir: Path):
        self.bin_dir = bin_dir
        self.folder = Path(tempfile.mkdtemp(prefix="headmotion-pg-"))
        self.data = self.folder / "data"
        self.port = free_port()
        if os.geteuid() == 0:
            shutil.chown(self.folder, "postgres", "postgres")
            self.prefix = ["runuser", "-u", "postgres", "--"]
        else:
            self.prefix = []

    @property
    def url(self) -> str:
        return f"postgres://postgres@127.0.0.1:{self.port}/postgres"

    def _run(self, program: str, *args: str) -> None:
        command = [*self.prefix, str(self.bin_dir / program), *args]
        try:
            subprocess.run(command, check=True, capture_output=True, text=True, timeout=120)
        except subprocess.CalledProcessError as error:
            raise RuntimeError(f"{program} failed: {error.stderr}") from None

    def init(self) -> None:
        self._run("initdb", "-D", str(self.data), "-U", "postgres", "-A", "trust")

    def start(self) -> None:
        options = f"-p {self.port} -k {self.folder} -c listen_addresses=127.0.0.1"
        log = str(self.folder / "server.log")
        self._run("pg_ctl", "-D", str(self.data), "-o", options, "-l", log, "-w", "start")

    def crash(self) -> None:
        """Stop at once, as a crash would: no checkpoint, recovery from the WAL at the start."""
        self._run("pg_ctl", "-D", str(self.data), "-m", "immediate", "-w", "stop")

    def stop(self) -> None:
        if (self.data / "postmaster.pid").exists():
            self._run("pg_ctl", "-D", str(self.data), "-m", "fast", "-w", "stop")


@pytest.fixture
def throwaway_postgres():
    bin_dir = _postgres_bin()
    if bin_dir is None:
        pytest.skip("PostgreSQL's initdb is not installed (/usr/lib/postgresql/*/bin/initdb)")
    cluster = Cluster(bin_dir)
    try:
        cluster.init()
        cluster.start()
        yield cluster
    finally:
        try:
            cluster.stop()
        finally:
            shutil.rmtree(cluster.folder, ignore_errors=True)
