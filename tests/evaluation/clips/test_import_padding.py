"""import_experiment stores the clips of a phrase at one byte size per kind, so size names nothing."""

from collections import defaultdict
from io import StringIO
from pathlib import Path

import imageio_ffmpeg
import pytest
from PIL import Image

from django.core.management import CommandError, call_command

from evaluation.models import Stimulus
from tests.evaluation.factories import uneven_manifest_data, write_manifest

pytestmark = [pytest.mark.django_db, pytest.mark.engine_independent]  # file padding


def run_import(path):
    call_command("import_experiment", str(path), stdout=StringIO())


def test_the_stored_files_of_a_phrase_are_one_size_per_kind(tmp_path, clips, uneven):
    for kind, count in (("mp4", 2), ("webm", 2), ("poster", 4)):
        assert len({Path(files[kind]).stat().st_size for files in uneven.values()}) == count
    run_import(write_manifest(tmp_path, uneven_manifest_data(clips, uneven)))

    sizes = defaultdict(set)
    for stimulus in Stimulus.objects.select_related("phrase"):
        for kind in ("mp4", "webm", "poster"):
            sizes[(stimulus.phrase.key, kind)].add(getattr(stimulus, kind).size)
    assert len(sizes) == 6 and all(len(found) == 1 for found in sizes.values())


def test_the_stored_clips_still_decode_to_their_frames(tmp_path, clips, uneven):
    run_import(write_manifest(tmp_path, uneven_manifest_data(clips, uneven)))
    for stimulus in Stimulus.objects.select_related("condition"):
        expected = 25 if stimulus.condition.name == "encoder_decoder" else 26
        assert stimulus.frame_count == expected
        for kind in ("mp4", "webm"):
            path = getattr(stimulus, kind).path
            assert imageio_ffmpeg.count_frames_and_secs(path)[0] == expected
        with Image.open(stimulus.poster.path) as poster:
            poster.verify()


def test_the_manifests_own_files_are_left_as_they_are(tmp_path, clips, uneven):
    before = {path: open(path, "rb").read() for files in uneven.values() for path in files.values()}
    run_import(write_manifest(tmp_path, uneven_manifest_data(clips, uneven)))
    assert {path: open(path, "rb").read() for path in before} == before


def test_a_poster_that_cannot_be_padded_is_reported_and_nothing_is_stored(
    tmp_path, clips, uneven, media_root
):
    broken = tmp_path / "broken.png"
    broken.write_bytes(open(uneven["rnn"]["poster"], "rb").read()[:-20])
    data = uneven_manifest_data(clips, uneven)
    data["phrases"][1]["stimuli"]["rnn"]["poster"] = str(broken)
    with pytest.raises(CommandError, match=r"phrases\[1\]\.stimuli\.rnn\.poster: .*truncated"):
        run_import(write_manifest(tmp_path, data))
    assert Stimulus.objects.count() == 0
    assert not media_root.exists() or not any(p.is_file() for p in media_root.rglob("*"))
