"""Publishing a phrase's rendered clips: when every job of the phrase is rendered, its clips go
through the one storing path (:func:`evaluation.clips.store.store_phrases`), padded with the
clips the phrase keeps, and its jobs are marked done. Until then nothing of them is served."""

import tempfile
from pathlib import Path

from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.clips import store
from evaluation.clips.intake import JobError, local_copy
from evaluation.clips.rules import SUFFIXES
from evaluation.models import ClipJob, Phrase
from stimuli.manifest import PhraseSpec, StimulusSpec


def publish_phrase(phrase_id: int) -> bool:
    """Publish the phrase's rendered clips when all its jobs are rendered; True if this call did.

    The new clips and those the phrase already has are padded together to one byte size per
    kind, and the Stimulus rows are created or updated in one transaction, with the jobs marked
    done. Raises JobError when a clip cannot be read or padded, when the phrase's clips differ
    in length by more than a frame, or when the phrase's clips are fixed because participants
    have it in their pages and someone has answered (:mod:`evaluation.models.live`).
    """
    phrase = Phrase.objects.select_related("experiment").get(pk=phrase_id)
    jobs = list(phrase.clip_jobs.select_related("condition"))
    pending = [j for j in jobs if j.status == ClipJob.Status.RENDERED]
    if not pending or any(
        j.status not in (ClipJob.Status.RENDERED, ClipJob.Status.DONE) for j in jobs
    ):
        return False
    with tempfile.TemporaryDirectory(prefix="publish-") as folder:
        specs = [
            _stimulus_spec(j.condition.name, j.staged, Path(folder, str(i)))
            for i, j in enumerate(pending)
        ]
        # No text, timings or audio: the phrase keeps its own.
        phrase_spec = PhraseSpec(phrase.key, "", [], None, specs)
        try:
            probes = store.check_phrases([phrase_spec])
        except store.ClipsRefused as error:
            raise JobError(f"phrase {phrase.key}: " + "; ".join(error.problems)) from None
        with transaction.atomic():
            Phrase.objects.select_for_update().filter(pk=phrase.pk).first()
            current = dict(
                ClipJob.objects.filter(phrase=phrase, status=ClipJob.Status.RENDERED).values_list(
                    "pk", "attempt"
                )
            )
            if any(current.get(j.pk) != j.attempt for j in pending):
                return False  # another worker published it, or a job was retried meanwhile
            try:
                store.store_phrases(phrase.experiment, [phrase_spec], probes)
            except store.ImportRefused as error:
                raise JobError(f"phrase {phrase.key}: {error}") from None
            except store.ClipsRefused as error:  # each problem names the phrase
                raise JobError("; ".join(error.problems)) from None
            ClipJob.objects.filter(pk__in=[j.pk for j in pending]).update(
                status=ClipJob.Status.DONE, staged={}
            )
            staged = [name for j in pending for name in j.staged.values()]
            transaction.on_commit(lambda: [default_storage.delete(n) for n in staged])
    return True


def _stimulus_spec(condition: str, names: dict, folder: Path) -> StimulusSpec:
    local = {kind: local_copy(names[kind], folder) for kind in SUFFIXES if names.get(kind)}
    return StimulusSpec(condition, local["mp4"], local.get("webm"), local.get("poster"))
