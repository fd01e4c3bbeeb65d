"""Run N simulated participants through the survey on a scratch gunicorn; check the database.

    python -m bench.load --participants 100                       # honest pacing, SQLite
    python -m bench.load --participants 100 --database postgres://postgres@127.0.0.1:5432/test
    python -m bench.load --participants 100 --mode closed         # capacity, no waiting

Honest pacing waits each clip's real length (a 100 x 9-page run of the study's 5 to 9 s clips
takes about five minutes); ``--clock-scale S`` runs the server's viewing clock S times faster
and the clients wait 1/S as long, which keeps the pattern of requests but shortens the run.
Closed loop waits for nothing (clock scale 10^6) and turns the participant rate limit off.
The exit status is 0 only when every participant finished and nothing was lost, duplicated or
half stored.
"""

import argparse
import asyncio
import concurrent.futures
import json
import os
import resource
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from bench.load import stats
from bench.load.client import Run, run_participants
from bench.load.server import RATE_LIMIT_VARIABLE, ScratchDatabase, Server

CLOSED_LOOP_CLOCK_SCALE = 1e6


@dataclass
class Outcome:
    """A finished run: the requests, the database check and what the processes used."""

    run: Run
    check: dict
    wall_s: float
    server_cpu_s: float
    client_cpu_s: float
    failed: list  # participants that did not finish, with why
    load_before: float = 0.0  # the machine's 1-minute load average as the run began

    @property
    def ok(self) -> bool:
        c = self.check
        return not (
            self.failed
            or c["lost"]
            or c["half_pages"]
            or c["duplicated"]
            or c["missing_participants"]
            or c["complete"] != c["participants"]
        )


def _client_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


async def drive(server: Server, info: dict, participants: int, ramp_s: float, during=None):
    """Run the participants against a started ``server``; ``during(server, run)``, a coroutine,
    runs beside them (the fault tests kill or restart things from it)."""
    run = Run(server.base_url, info["experiment"], info["durations_s"], server.clock_scale)
    cpu_before, client_before = server.cpu_seconds(), _client_cpu_s()
    began = time.monotonic()
    jobs = [run_participants(run, participants, ramp_s)]
    if during is not None:
        jobs.append(during(server, run))
    results = (await asyncio.gather(*jobs))[0]
    wall_s = time.monotonic() - began
    server_cpu_s = server.cpu_seconds() - cpu_before  # of the gunicorn now running
    failed = [f"participant {i}: {r!r}" for i, r in enumerate(results) if r is not None]
    return run, wall_s, server_cpu_s, _client_cpu_s() - client_before, failed


def run_loop(coroutine):
    """``asyncio.run(coroutine)`` in a thread of its own: the caller's thread may already run an
    event loop (in the test suite, Playwright's sync API leaves one running in the main thread),
    and asyncio.run refuses to start inside one."""
    with concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="load-run") as pool:
        return pool.submit(asyncio.run, coroutine).result()


def load_run(
    manifest: Path,
    participants: int,
    database_url: str | None = None,
    clock_scale: float = 1.0,
    rate_limit_off: bool = False,
    ramp_s: float = 10.0,
    during=None,
    extra_env: dict | None = None,
) -> Outcome:
    """Set up a scratch server, run the participants, check the database, tear it all down."""
    server = Server(ScratchDatabase(database_url), clock_scale, rate_limit_off, extra_env or {})
    try:
        info = server.prepare(manifest)
        server.start()
        load_before = os.getloadavg()[0]
        run, wall_s, server_cpu_s, client_cpu_s, failed = run_loop(
            drive(server, info, participants, ramp_s, during)
        )
        check = server.verify(run.ledger.to_json())
        return Outcome(run, check, wall_s, server_cpu_s, client_cpu_s, failed, load_before)
    finally:
        server.close()


def study_manifest() -> Path:
    """The study's stimuli (9 phrases x 4 conditions), made once by the project's own tools."""
    from stimuli.study import build, default_out_dir
    from synthesis import paths

    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    root = Path(__file__).resolve().parents[2]
    manifest, _ = build(
        root / paths.corpus_dir(), root / paths.models_dir(), root / default_out_dir()
    )
    return manifest


def cpu_note(outcome: Outcome) -> str:
    """Where the CPU time went, per request, and how busy the machine was besides."""
    cores = os.cpu_count() or 1
    requests = max(len(outcome.run.samples), 1)
    return (
        f"CPU: gunicorn {outcome.server_cpu_s:.0f} s ({outcome.server_cpu_s / outcome.wall_s:.2f}"
        f" cores, {1000 * outcome.server_cpu_s / requests:.1f} ms a request), the load generator "
        f"{outcome.client_cpu_s:.0f} s ({outcome.client_cpu_s / outcome.wall_s:.2f} cores), of "
        f"the machine's {cores}; load average {outcome.load_before:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end (other jobs count in it)."
    )


def limit_note(outcome: Outcome, database: str) -> str:
    """What bounded the run, from where the CPU time went."""
    cores = os.cpu_count() or 1
    busy = (outcome.server_cpu_s + outcome.client_cpu_s) / outcome.wall_s
    if outcome.load_before > 1.5 * cores:
        return (
            "The machine was busy with other jobs (load average above its cores): this run "
            "measures the share of CPU the server got, not the server; rerun on a quiet machine."
        )
    if busy >= 0.8 * cores:
        return "Limited by CPU: the server's Python work per request (and the load generator's)."
    if database == "sqlite":
        return (
            "The CPU was not saturated: requests wait, most likely on SQLite's single writer "
            "lock (every clip report and submit writes)."
        )
    return "The CPU was not saturated: requests wait on the database or the network."


def report(outcome: Outcome, args, command: str) -> str:
    rows = stats.by_kind(outcome.run.samples, outcome.wall_s)
    c = outcome.check
    rate_limit = "off (closed loop)" if args.mode == "closed" else "as configured (its default: on)"
    lines = [
        f"command: {command}",
        f"database: {'PostgreSQL' if args.database else 'SQLite (WAL)'}; gunicorn 2 workers x "
        f"4 threads on 127.0.0.1; mode {args.mode}; viewing clock x{args.clock_scale:g}; "
        f"participant rate limit ({RATE_LIMIT_VARIABLE}) {rate_limit}",
        f"{args.participants} participants in {outcome.wall_s:.1f} s",
        "",
        stats.table(rows, outcome.wall_s),
        "",
        f"database: {c['complete']}/{c['participants']} participants complete, "
        f"{c['pages_stored']} pages and {c['ratings_stored']} ratings stored; "
        f"{c['pages_acknowledged']} pages answered as stored",
        f"lost {len(c['lost'])}, duplicated {c['duplicated']}, half-stored pages "
        f"{len(c['half_pages'])}, stored but unacknowledged {len(c['unacknowledged'])}",
    ]
    if outcome.run.errors:
        lines.append("errors seen by the clients (each retried): " + ", ".join(
            f"{what} x{n}" for what, n in sorted(outcome.run.errors.items())
        ))  # fmt: skip
    if outcome.failed:
        lines += ["participants that did not finish:", *outcome.failed[:10]]
    lines.append(cpu_note(outcome))
    if args.mode == "closed":
        total = sum(r.count for r in rows)
        lines.append(f"capacity: {total / outcome.wall_s:.0f} requests/s. " + limit_note(
            outcome, "postgresql" if args.database else "sqlite"
        ))  # fmt: skip
    lines.append("RESULT: " + ("OK" if outcome.ok else "FAILED"))
    return "\n".join(lines)


def parse_args(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.load", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--participants", type=int, default=100, help="default %(default)s")
    parser.add_argument(
        "--mode",
        choices=("honest", "closed"),
        default="honest",
        help="honest: wait each clip's length; closed: no waiting (default %(default)s)",
    )
    parser.add_argument(
        "--database",
        metavar="URL",
        help="a PostgreSQL server to create a scratch database on (postgres://...); "
        "default: a SQLite file in a scratch folder",
    )
    parser.add_argument(
        "--clock-scale",
        type=float,
        help="run the server's viewing clock this many times faster (honest default 1, "
        "closed loop 1e6)",
    )
    parser.add_argument(
        "--ramp-s", type=float, default=10.0, help="spread the starts over this (default 10)"
    )
    parser.add_argument(
        "--manifest",
        type=Path,
        help="an experiment's manifest.json (default: the study's stimuli, built once)",
    )
    parser.add_argument("--json", type=Path, help="also write the figures here as JSON")
    args = parser.parse_args(argv)
    if args.participants < 1:
        parser.error("--participants must be at least 1")
    if args.clock_scale is None:
        args.clock_scale = CLOSED_LOOP_CLOCK_SCALE if args.mode == "closed" else 1.0
    if args.clock_scale < 1:
        parser.error("--clock-scale must be at least 1")
    if args.database and not args.database.startswith(("postgres://", "postgresql://")):
        parser.error("--database must be a postgres:// URL")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    command = "python -m bench.load " + shlex.join(sys.argv[1:] if argv is None else argv)
    manifest = args.manifest or study_manifest()
    outcome = load_run(
        manifest,
        args.participants,
        args.database,
        args.clock_scale,
        rate_limit_off=args.mode == "closed",
        ramp_s=args.ramp_s,
    )
    print(report(outcome, args, command), flush=True)
    if args.json:
        figures = {
            "command": command,
            "wall_s": outcome.wall_s,
            "server_cpu_s": outcome.server_cpu_s,
            "client_cpu_s": outcome.client_cpu_s,
            "kinds": [asdict(r) for r in stats.by_kind(outcome.run.samples, outcome.wall_s)],
            "check": outcome.check,
            "errors": dict(outcome.run.errors),
            "ok": outcome.ok,
        }
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0 if outcome.ok else 1


if __name__ == "__main__":
    sys.exit(main())
