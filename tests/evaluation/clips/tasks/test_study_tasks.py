"""The study's experiment (stimuli.study.definition) made by the render tasks in a real worker
process, as ``make demo`` makes it."""

import pytest

from evaluation.clips import intake, tasks
from evaluation.clips.study import create_from_definition
from evaluation.models import ClipJob, Experiment, Stimulus
from stimuli.study import CONDITIONS, STUDY_SLUG, definition
from tests.evaluation.clips.tasks.helpers import start_worker, stop, wait_for
from tests.stimuli.test_study import TINY_PHRASES, tiny_corpus, tiny_models  # noqa: F401

pytestmark = [pytest.mark.slow, pytest.mark.django_db(transaction=True)]


def test_the_studys_definition_is_made_by_the_tasks(tiny_corpus, tiny_models, tmp_path):  # noqa: F811
    from renderer.render import RenderSettings

    study = definition(
        tiny_corpus.root, tiny_models, tmp_path / "study", render=RenderSettings(size_px=64),
        **TINY_PHRASES,
    )  # fmt: skip
    assert [c[:3] for c in study.conditions] == list(CONDITIONS)
    assert study.stamp["render"] == {"size_px": 64} and "PROCEDURAL" in study.source
    jobs = create_from_definition(study)
    for job in jobs:
        tasks.enqueue(job)
    worker = start_worker("--batch", HEADMOTION_MODELS=str(tiny_models))
    try:
        wait_for(lambda: worker.poll() is not None, timeout_s=300)
    finally:
        output = stop(worker)
    assert set(ClipJob.objects.values_list("status", flat=True)) == {"done"}, output
    experiment = Experiment.objects.get(slug=STUDY_SLUG)
    assert experiment.phrases.count() == len(study.phrases)
    for phrase in experiment.phrases.all():
        stimuli = list(Stimulus.objects.filter(phrase=phrase))
        assert len(stimuli) == len(CONDITIONS)
        assert len({s.frame_count for s in stimuli}) == 1
        assert len({s.mp4.size for s in stimuli}) == 1
    with pytest.raises(intake.JobError, match="exists"):
        create_from_definition(study)
