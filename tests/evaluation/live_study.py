"""A phrase added to a running study as the clip tasks add one: the phrase row first (as
``intake.add_text_phrases`` makes it, before any clip exists), then a clip job per condition
rendered and staged by a worker, then ``publish_phrase`` storing them all in one transaction."""

from pathlib import Path

from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction
from django.utils import timezone

from evaluation.models import ClipJob, Experiment, Phrase, Response, ordering


def new_phrase(experiment: Experiment, clips: dict[str, Path], key: str) -> Phrase:
    """A phrase row with its audio and no clip, as the text form's submission leaves it."""
    phrase = Phrase.objects.create(
        experiment=experiment, key=key, text=f"the new phrase {key}", timings=[["new", 0.1, 0.5]]
    )
    with open(clips["wav"], "rb") as handle:
        phrase.audio.name = default_storage.save(f"audio/{ordering.new_token()}.wav", File(handle))
    phrase.save(update_fields=["audio"])
    return phrase


def render_jobs(phrase: Phrase, clips: dict[str, Path]) -> list[ClipJob]:
    """A clip job per condition of the phrase's experiment, rendered: its files staged under
    ``jobs/clips/`` as :func:`evaluation.clips.worker.run_job` leaves them (the generated clips
    stand in for the renderer's)."""
    jobs = []
    for condition in phrase.experiment.conditions.all():
        staged = {}
        for kind in ("mp4", "webm", "poster"):
            with open(clips[kind], "rb") as handle:
                suffix = Path(clips[kind]).suffix
                staged[kind] = default_storage.save(
                    f"jobs/clips/{ordering.new_token()}{suffix}", File(handle)
                )
        jobs.append(
            ClipJob.objects.create(
                experiment=phrase.experiment,
                phrase=phrase,
                condition=condition,
                source=ClipJob.Source.TEXT,
                status=ClipJob.Status.RENDERED,
                attempt=1,
                staged=staged,
                frame_total=25,
                frames_done=25,
                finished_at=timezone.now(),
            )  # fmt: skip
        )
    return jobs


def answer_first_page(participant) -> Response:
    """A stored response to ``participant``'s first page (what makes an experiment answered)."""
    with transaction.atomic():
        response = Response.objects.create(
            participant=participant, phrase_id=participant.phrase_order[0], position=1
        )
        participant.record_page()
    return response
