"""The CI-sized load run: simulated participants through the whole survey on gunicorn, every
rating stored exactly once (SQLite; PostgreSQL when DATABASE_URL is set)."""

import pytest

from bench.load.__main__ import load_run, run_loop
from bench.load.client import Run, run_participants
from bench.load.server import ScratchDatabase, Server

PARTICIPANTS = 8
CLOCK_SCALE = 20  # each 1.5 to 5.5 s clip is played for its length / 20 (the server agrees)


@pytest.mark.slow
def test_every_rating_of_a_small_run_is_stored_exactly_once(small_manifest, database_url):
    outcome = load_run(
        small_manifest, PARTICIPANTS, database_url, clock_scale=CLOCK_SCALE, ramp_s=1.0
    )

    check = outcome.check
    assert outcome.failed == []
    assert check["complete"] == check["participants"] == PARTICIPANTS
    assert check["pages_acknowledged"] == check["pages_stored"] == PARTICIPANTS * 3
    assert check["ratings_stored"] == PARTICIPANTS * 3 * 4
    assert (check["lost"], check["half_pages"], check["duplicated"]) == ([], [], 0)
    kinds = {sample.kind for sample in outcome.run.samples}
    assert kinds == {"page", "submit", "event", "media", "static"}
    # Posters answer 200; videos, asked for with Range: bytes=0-, answer 206.
    assert {s.status for s in outcome.run.samples if s.kind == "media"} == {200, 206}
    assert outcome.ok


@pytest.mark.slow
def test_the_check_reports_lost_changed_and_half_stored_pages(small_manifest, database_url):
    server = Server(ScratchDatabase(database_url), clock_scale=CLOCK_SCALE)
    try:
        info = server.prepare(small_manifest)
        server.start()
        run = Run(server.base_url, info["experiment"], info["durations_s"], CLOCK_SCALE)
        assert run_loop(run_participants(run, 2, ramp_s=0)) == [None, None]
        ledger = run.ledger.to_json()
        first, second = ledger["participants"]
        assert server.verify(ledger)["lost"] == []

        # A page the clients were told was stored, that is not; a score other than the one sent.
        ledger["participants"][first]["stored"]["4"] = {"A": 1}
        page_1 = ledger["participants"][second]["stored"]["1"]
        page_1["A"] = (page_1["A"] + 1) % 101
        server._run("manage.py", "shell", "-c", DELETE_ONE_RATING)
        check = server.verify(ledger)
    finally:
        server.close()

    assert {(x["participant"], x["position"], x["why"]) for x in check["lost"]} >= {
        (first, 4, "missing"),
        (second, 1, "other scores"),
    }
    assert len(check["half_pages"]) == 1 and check["half_pages"][0]["rows"] == 3


DELETE_ONE_RATING = (
    "from evaluation.models import Rating; Rating.objects.order_by('pk').last().delete()"
)
