"""Clips padded by the importer play to their end in Chromium, in both formats, at one size."""

from io import StringIO

import pytest

from django.core.management import call_command
from django.urls import reverse

from evaluation.models import Experiment, Stimulus
from tests.evaluation.factories import uneven_manifest_data, write_manifest

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]

# Plays the clip at ``url`` muted in a fresh <video>; resolves once it has ended.
PLAY = """async url => {
    const video = document.createElement("video");
    video.muted = true;
    video.src = url;
    document.body.append(video);
    await new Promise((resolve, reject) => {
        video.onended = resolve;
        video.onerror = () => reject(new Error(`${url}: media error ${video.error.code}`));
        video.play().catch(reject);
    });
    return {duration: video.duration, ended: video.ended};
}"""
CONTENT_LENGTH = "async url => Number((await fetch(url)).headers.get('content-length'))"


@pytest.fixture
def imported(transactional_db, clips, uneven, tmp_path):
    """An open one-phrase experiment imported from clips whose sizes differ by condition."""
    manifest = write_manifest(tmp_path, uneven_manifest_data(clips, uneven, phrase_count=1))
    call_command("import_experiment", str(manifest), "--open", stdout=StringIO())
    return Experiment.objects.get()


@pytest.mark.parametrize("kind", ["mp4", "webm"])
def test_padded_clips_play_to_their_end_and_show_one_content_length(
    kind, page, live_server, imported
):
    page.goto(live_server.url + imported.get_absolute_url())
    lengths = set()
    for stimulus in Stimulus.objects.filter(phrase__experiment=imported):
        url = live_server.url + reverse("evaluation:media", args=[stimulus.token, kind])
        played = page.evaluate(PLAY, url)
        assert played["ended"] and played["duration"] == pytest.approx(
            stimulus.duration_s, abs=0.05
        )
        lengths.add(page.evaluate(CONTENT_LENGTH, url))
    assert len(lengths) == 1
