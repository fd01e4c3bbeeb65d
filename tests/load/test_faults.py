"""Fault tests: gunicorn killed with SIGKILL mid-run, PostgreSQL crashed and restarted mid-run.

What must hold: every page the server answered as stored is in the database with the scores
sent, no page is half stored, nothing is stored twice, and the participants finish once the
server (or the database) is back, seeing errors and retries on the way.
"""

import asyncio
import json
import re

import pytest

from bench.load.__main__ import load_run

PARTICIPANTS = 8
CLOCK_SCALE = 20
PAGES = 3
BLAMED_ON_THE_BROWSER = re.compile(r"(participant page|clip report|media|start) answered 4")


def _pages_acknowledged(run) -> int:
    return sum(len(pages) for pages in run.ledger.stored.values())


async def _until_pages(run, count: int) -> None:
    while _pages_acknowledged(run) < count:
        await asyncio.sleep(0.02)


def _assert_nothing_lost(check: dict) -> None:
    assert check["lost"] == [], check["lost"]
    assert check["half_pages"] == [], check["half_pages"]
    assert check["duplicated"] == 0


@pytest.mark.slow
def test_a_sigkilled_server_loses_no_stored_page_and_the_participants_finish(
    small_manifest, database_url
):
    seen = {}

    async def kill_and_restart(server, run):
        await _until_pages(run, PARTICIPANTS)  # about a third of the way
        server.kill()  # the master and both workers, mid-request
        ledger = json.loads(json.dumps(run.ledger.to_json()))  # what the clients were told
        seen["acknowledged"] = _pages_acknowledged(run)
        seen["while_down"] = await asyncio.to_thread(server.verify, ledger)
        await asyncio.sleep(1.0)  # the participants' requests fail and are retried meanwhile
        await asyncio.to_thread(server.start)

    outcome = load_run(
        small_manifest,
        PARTICIPANTS,
        database_url,
        clock_scale=CLOCK_SCALE,
        ramp_s=1.0,
        during=kill_and_restart,
    )

    while_down = seen["while_down"]
    assert 0 < seen["acknowledged"] < PARTICIPANTS * PAGES  # killed mid-run
    _assert_nothing_lost(while_down)
    assert while_down["pages_stored"] >= while_down["pages_acknowledged"] > 0
    print("client errors (retried):", dict(outcome.run.errors))
    assert sum(outcome.run.errors.values()) > 0  # the clients met the crash
    _assert_nothing_lost(outcome.check)
    assert outcome.failed == []
    assert outcome.check["complete"] == PARTICIPANTS
    assert outcome.check["ratings_stored"] == PARTICIPANTS * PAGES * 4
    assert outcome.ok


@pytest.mark.slow
def test_a_database_restart_under_load_costs_retries_not_data(small_manifest, throwaway_postgres):
    seen = {}

    async def crash_database(server, run):
        await _until_pages(run, PARTICIPANTS)
        errors_before = sum(run.errors.values())
        await asyncio.to_thread(throwaway_postgres.crash)
        await asyncio.sleep(2.0)  # requests meanwhile answer 500 and are retried
        await asyncio.to_thread(throwaway_postgres.start)
        seen["errors_while_down"] = sum(run.errors.values()) - errors_before

    outcome = load_run(
        small_manifest,
        PARTICIPANTS,
        throwaway_postgres.url,
        clock_scale=CLOCK_SCALE,
        ramp_s=1.0,
        during=crash_database,
        # Kept connections, the harder case: each dies with the database and must be replaced.
        extra_env={"DATABASE_CONN_MAX_AGE": "60"},
    )

    print("client errors (retried):", dict(outcome.run.errors))
    assert seen["errors_while_down"] > 0  # the clients saw the database go
    # The outage answers 500 (retried), never 400 as if the browser had erred (it did, through
    # Django's session store, before evaluation/lib/sessions.py). A page refused by the viewing rule
    # (400) after a retried play report is the server deciding, and allowed.
    blamed = [what for what in outcome.run.errors if BLAMED_ON_THE_BROWSER.search(what)]
    assert blamed == []
    _assert_nothing_lost(outcome.check)
    assert outcome.failed == []
    assert outcome.check["complete"] == PARTICIPANTS
    assert outcome.check["ratings_stored"] == PARTICIPANTS * PAGES * 4
    assert outcome.ok
