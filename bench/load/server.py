"""The system under test: a scratch database and gunicorn (2 workers x 4 threads) on loopback.

Nothing here imports Django: the server and the Django-side steps (migrate, import, the final
check in :mod:`bench.load.database`) run as subprocesses with the scratch environment, so the
bench never touches the project's own database, media or static folders.
"""

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit, urlunsplit

ROOT = Path(__file__).resolve().parents[2]
# As scripts/demo.py serves the survey (docs/deployment.md): two workers for two cores, threads
# so that streaming clips does not hold a worker. No access log: it would cost CPU per request.
WORKERS, THREADS = 2, 4
RATE_LIMIT_VARIABLE = "HEADMOTION_PARTICIPANT_RATE_LIMIT"
CLOCK_VARIABLE = "HEADMOTION_VIEWING_CLOCK_SCALE"


class ServerError(RuntimeError):
    """A step of the set-up failed; the message holds its output."""


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _with_database(url: str, name: str) -> str:
    parts = urlsplit(url)
    return urlunsplit(parts._replace(path=f"/{name}"))


@dataclass
class ScratchDatabase:
    """A database of its own for one run: a SQLite file in the scratch folder (``url`` None), or
    a new database on the PostgreSQL server that ``url`` names, created here and dropped after."""

    url: str | None
    name: str = field(default_factory=lambda: f"headmotion_load_{secrets.token_hex(4)}")
    created: bool = False

    @property
    def server_url(self) -> str:
        """DATABASE_URL for the server ("" means the default SQLite file under the var folder)."""
        return _with_database(self.url, self.name) if self.url else ""

    @property
    def kind(self) -> str:
        return "postgresql" if self.url else "sqlite"

    def _admin(self):
        import psycopg

        return psycopg.connect(self.url, autocommit=True, connect_timeout=10)

    def create(self) -> None:
        if self.url:
            with self._admin() as connection:
                connection.execute(f'CREATE DATABASE "{self.name}"')
            self.created = True

    def drop(self) -> None:
        if self.url and self.created:
            with self._admin() as connection:
                connection.execute(f'DROP DATABASE IF EXISTS "{self.name}" WITH (FORCE)')
            self.created = False


@dataclass
class Server:
    """gunicorn on 127.0.0.1:<port> over a scratch folder (``var``: media, static, SQLite file).

    ``clock_scale`` sets the viewing clock (HEADMOTION_VIEWING_CLOCK_SCALE; 1 is real time);
    ``rate_limit_off`` turns the participant rate limit off (closed-loop runs only);
    ``extra_env`` adds settings (e.g. DATABASE_CONN_MAX_AGE).
    """

    database: ScratchDatabase
    clock_scale: float = 1.0
    rate_limit_off: bool = False
    extra_env: dict = field(default_factory=dict)  # more settings for the server, by variable
    scratch: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="headmotion-load-")))
    port: int = field(default_factory=free_port)
    process: subprocess.Popen | None = None
    log_path: Path | None = None

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def env(self) -> dict:
        env = {k: v for k, v in os.environ.items() if not k.startswith("DJANGO_")}
        env.update(
            DJANGO_SETTINGS_MODULE="config.settings",
            DJANGO_DEBUG="0",
            HEADMOTION_VAR_DIR=str(self.scratch / "var"),
            HEADMOTION_MEDIA_ROOT=str(self.scratch / "var" / "media"),
            DATABASE_URL=self.database.server_url,
            PYTHONPATH=str(ROOT),
        )
        env[CLOCK_VARIABLE] = repr(float(self.clock_scale))
        if self.rate_limit_off:
            env[RATE_LIMIT_VARIABLE] = "off"
        else:
            env.pop(RATE_LIMIT_VARIABLE, None)  # the setting's default, as a deployment has it
        env.update(self.extra_env)
        return env

    def _run(self, *args: str) -> str:
        done = subprocess.run(
            [sys.executable, *args], cwd=ROOT, env=self.env(), capture_output=True, text=True
        )
        if done.returncode != 0:
            raise ServerError(f"{' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")
        return done.stdout

    def prepare(self, manifest: Path) -> dict:
        """Create and migrate the database, import and open the experiment, collect the static
        files; returns :func:`bench.load.database.describe`'s answer (code, clip lengths)."""
        self.database.create()
        return json.loads(self._run("-m", "bench.load.database", "prepare", str(manifest)))

    def verify(self, ledger: dict) -> dict:
        """:func:`bench.load.database.verify` of ``ledger`` against the scratch database."""
        path = self.scratch / "ledger.json"
        path.write_text(json.dumps(ledger))
        return json.loads(self._run("-m", "bench.load.database", "verify", str(path)))

    def start(self, timeout_s: float = 60.0) -> None:
        """Start gunicorn (in a process group of its own) and wait until it answers."""
        self.log_path = self.scratch / f"gunicorn-{int(time.time() * 1000)}.log"
        command = [
            sys.executable, "-m", "gunicorn", "-c", "config/gunicorn.py", "config.wsgi:application",
            "--bind", f"127.0.0.1:{self.port}",
            "--workers", str(WORKERS), "--threads", str(THREADS),
            "--graceful-timeout", "5",
        ]  # fmt: skip
        with open(self.log_path, "w") as log:
            self.process = subprocess.Popen(
                command, cwd=ROOT, env=self.env(), stdout=log, stderr=log, start_new_session=True
            )
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise ServerError(f"gunicorn exited at start:\n{self.log_path.read_text()}")
            try:
                with urllib.request.urlopen(self.base_url + "/", timeout=2):
                    return
            except (OSError, urllib.error.URLError):
                time.sleep(0.2)
        raise ServerError(f"gunicorn did not answer within {timeout_s:.0f} s")

    def pids(self) -> list[int]:
        """The gunicorn master and its workers."""
        if self.process is None or self.process.poll() is not None:
            return []
        pgid = self.process.pid
        found = []
        for entry in Path("/proc").iterdir():
            if entry.name.isdigit():
                try:
                    if os.getpgid(int(entry.name)) == pgid:
                        found.append(int(entry.name))
                except ProcessLookupError:
                    pass
        return found

    def cpu_seconds(self) -> float:
        """User + system CPU seconds of the master and its workers so far."""
        ticks = os.sysconf("SC_CLK_TCK")
        total = 0.0
        for pid in self.pids():
            try:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            except FileNotFoundError:
                continue
            total += (int(fields[11]) + int(fields[12])) / ticks  # utime, stime
        return total

    def kill(self) -> None:
        """SIGKILL to the master and every worker at once: a crash, mid-request."""
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()

    def errors_logged(self) -> list[str]:
        """The server's log lines at ERROR or above, over every start."""
        lines = []
        for path in sorted(self.scratch.glob("gunicorn-*.log")):
            lines += [line for line in path.read_text().splitlines() if " ERROR " in line]
        return lines

    def close(self) -> None:
        self.stop()
        try:
            self.database.drop()
        finally:
            shutil.rmtree(self.scratch, ignore_errors=True)
