"""The Django side of a load run, run as a subprocess in the scratch environment.

    python -m bench.load.database prepare MANIFEST  # migrate, import and open, collect static;
                                                    # then describe
    python -m bench.load.database describe        # the open experiment: code, clip lengths
    python -m bench.load.database verify LEDGER   # the database against what the clients saw

Each prints one JSON object. ``verify`` takes the clients' ledger (:class:`bench.load.client.
Ledger`): for every participant, the pages the server answered as stored, with the score sent
for each clip letter. It reports:

- ``lost``: a page answered as stored that is not in the database, or not with the scores sent;
- ``half_pages``: a stored page without a rating for every clip it showed (or with extra ones);
- ``duplicated``: a clip rated twice by one participant, or a page stored twice;
- ``unacknowledged``: pages stored whose answer never reached the client (a crash between the
  commit and the reply); not an error: the participant's next load shows the page after it.
"""

import json
import os
import sys
from collections import Counter

import django


def describe() -> dict:
    from evaluation.models import AttentionCheck, Experiment, Stimulus

    experiment = Experiment.objects.get(status=Experiment.Status.OPEN)
    clips = list(Stimulus.objects.filter(phrase__experiment=experiment))
    clips += list(AttentionCheck.objects.filter(experiment=experiment))
    return {
        "experiment": experiment.code,
        "pages": experiment.pages_per_participant(),
        # The browser learns a clip's length from the file; the bench reads it here instead.
        "durations_s": {clip.token: clip.duration_s for clip in clips},
    }


def _stored_answers(response) -> dict:
    """``{(stimulus id, check id): score}`` of one stored page, and the number of rows."""
    rows = [((r.stimulus_id, None), r.score) for r in response.ratings.all()]
    rows += [((None, a.attention_check_id), a.score) for a in response.attention_answers.all()]
    return dict(rows), len(rows)


def verify(ledger: dict) -> dict:
    from django.db.models import Count

    from evaluation.models import Participant, Rating, Response

    lost, half_pages, unacknowledged = [], [], []
    acknowledged = 0
    participants = Participant.objects.filter(code__in=list(ledger["participants"]))
    by_code = {p.code: p for p in participants}
    missing_participants = sorted(set(ledger["participants"]) - set(by_code))
    for code, seen in ledger["participants"].items():
        participant = by_code.get(code)
        if participant is None:
            continue
        responses = {
            r.position: r
            for r in participant.responses.prefetch_related("ratings", "attention_answers")
        }
        for position, response in responses.items():
            clips = participant.clips_at(position)
            answers, rows = _stored_answers(response)
            if rows != len(clips) or len(answers) != len(clips):
                half_pages.append({"participant": code, "position": position, "rows": rows})
            sent = seen["stored"].get(str(position))
            if sent is None:
                unacknowledged.append({"participant": code, "position": position})
                continue
            expected = {clip.record_key: sent.get(letter) for letter, clip in clips}
            if answers != expected:
                lost.append({"participant": code, "position": position, "why": "other scores"})
        for position in seen["stored"]:
            acknowledged += 1
            if int(position) not in responses:
                lost.append({"participant": code, "position": int(position), "why": "missing"})
    duplicated_ratings = (
        Rating.objects.filter(response__participant__in=participants)
        .values("response__participant", "stimulus")
        .annotate(n=Count("id"))
        .filter(n__gt=1)
        .count()
    )
    duplicated_pages = sum(
        n - 1
        for n in Counter(
            Response.objects.filter(participant__in=participants).values_list(
                "participant", "position"
            )
        ).values()
        if n > 1
    )
    return {
        "participants": len(ledger["participants"]),
        "missing_participants": missing_participants,
        "complete": sum(p.is_complete for p in participants),
        "pages_acknowledged": acknowledged,
        "pages_stored": Response.objects.filter(participant__in=participants).count(),
        "ratings_stored": Rating.objects.filter(response__participant__in=participants).count(),
        "lost": lost,
        "half_pages": half_pages,
        "duplicated": duplicated_ratings + duplicated_pages,
        "unacknowledged": unacknowledged,
    }


def main(argv: list[str]) -> int:
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
    django.setup()
    if argv[:1] == ["prepare"] and len(argv) == 2:
        # One process for the three commands: each manage.py start costs 1 to 3 s (Django, the
        # app's imports), and every load test prepares a database of its own.
        from django.core.management import call_command

        call_command("migrate", interactive=False, verbosity=0)
        call_command("import_experiment", argv[1], open=True, stdout=sys.stderr)
        call_command("collectstatic", interactive=False, verbosity=0)
        result = describe()
    elif argv[:1] == ["describe"]:
        result = describe()
    elif argv[:1] == ["verify"] and len(argv) == 2:
        with open(argv[1]) as ledger:
            result = verify(json.load(ledger))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
