"""config/gunicorn.py, as make demo, the load bench and a deployment start gunicorn with it."""

import http.client
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]

pytestmark = pytest.mark.slow


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server(tmp_path):
    port = free_port()
    log = open(tmp_path / "gunicorn.log", "w")
    process = subprocess.Popen(
        [sys.executable, "-m", "gunicorn", "-c", "config/gunicorn.py",
         "config.wsgi:application", "--bind", f"127.0.0.1:{port}", "--workers", "1"],
        cwd=ROOT, stdout=log, stderr=log,
    )  # fmt: skip
    for _ in range(150):
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            break
        except OSError:
            time.sleep(0.1)
    yield port
    process.terminate()
    process.wait(timeout=10)
    log.close()


def test_an_idle_connection_outlasts_a_clips_quiet_gap(server):
    """A page reuses its connection after a clip's length; gunicorn's default (2 s) closed it."""
    connection = http.client.HTTPConnection("127.0.0.1", server, timeout=5)
    connection.request("GET", "/")
    first = connection.getresponse()
    first.read()
    assert first.status == 200
    local = connection.sock.getsockname()
    time.sleep(3.0)  # longer than gunicorn's default keep-alive
    connection.request("GET", "/")  # on the same socket: a closed one raises here
    again = connection.getresponse()
    again.read()
    assert again.status == 200 and connection.sock.getsockname() == local
    connection.close()
