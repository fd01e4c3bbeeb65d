"""The one storing path (evaluation.clips.store): a phrase's clips and its attention check's clip
are padded to one byte size per kind, and a refused change stores nothing."""

from collections import defaultdict
from io import StringIO
from pathlib import Path

import pytest

from django.core.management import call_command
from django.utils import timezone

from evaluation import actions
from evaluation.clips import store
from evaluation.clips.attention_checks import add_check
from evaluation.models import AttentionClip, Experiment, Stimulus
from renderer import padding
from stimuli.manifest import PhraseSpec, StimulusSpec
from tests.evaluation.factories import uneven_manifest_data, write_manifest

pytestmark = pytest.mark.django_db


@pytest.fixture
def uneven_experiment(tmp_path, clips, uneven, media_root) -> Experiment:
    """Two phrases whose four conditions' files differ in size before padding (as after an
    import of the study's clips: the encoder-decoder's are the smallest)."""
    manifest = write_manifest(tmp_path, uneven_manifest_data(clips, uneven))
    call_command("import_experiment", str(manifest), "--open", stdout=StringIO())
    return Experiment.objects.get()


def check_files(clips) -> dict[str, Path]:
    return {kind: clips[kind] for kind in ("mp4", "webm", "poster")}


def sizes_by_phrase(experiment) -> dict:
    """``{(phrase key, kind): {sizes of the page's files}}``, stimuli and attention clips."""
    sizes = defaultdict(set)
    rows = list(Stimulus.objects.filter(phrase__experiment=experiment).select_related("phrase"))
    rows += AttentionClip.objects.filter(phrase__experiment=experiment).select_related("phrase")
    for row in rows:
        for kind in ("mp4", "webm", "poster"):
            if field := getattr(row, kind):
                sizes[(row.phrase.key, kind)].add(field.size)
    return sizes


def stored_names(media_root) -> set[str]:
    return {p.name for p in Path(media_root).rglob("*") if p.is_file()}


def test_an_attention_checks_files_are_the_byte_size_of_its_pages_clips(uneven_experiment, clips):
    before = {(k, kind): s for (k, kind), s in sizes_by_phrase(uneven_experiment).items()}
    check = add_check(uneven_experiment, 20, check_files(clips))

    assert check.clips.count() == uneven_experiment.phrases.count() == 2
    after = sizes_by_phrase(uneven_experiment)
    assert set(after) == set(before)
    assert all(len(found) == 1 for found in after.values()), after
    # The check's own file and its padded copies differ: each phrase has its own copy.
    assert all(clip.token != check.token for clip in check.clips.all())


def test_the_check_a_participant_meets_is_served_at_its_pages_size(
    client, uneven_experiment, clips
):
    add_check(uneven_experiment, 20, check_files(clips))
    person = actions.enrol(uneven_experiment, {}, "pytest")
    person.instructions_read_at = timezone.now()
    person.save()
    (position,) = [int(p) for p in person.attention_pages]
    shown = person.clips_at(position)
    (check,) = [clip for _, clip in shown if isinstance(clip, AttentionClip)]
    assert check.phrase_id == person.phrase_order[position - 1]
    for kind in ("mp4", "webm", "png"):
        lengths = {
            client.get(f"/m/{clip.token}.{kind}", HTTP_X_FORWARDED_FOR="203.0.113.9")[
                "Content-Length"
            ]
            for _, clip in shown
        }
        assert len(lengths) == 1, (kind, lengths)


def test_a_phrase_added_after_a_check_gets_the_checks_clip_padded_with_its_own(
    uneven_experiment, clips, uneven
):
    check = add_check(uneven_experiment, 20, check_files(clips))
    spec = PhraseSpec(
        "utt-new",
        "a new phrase",
        [],
        None,
        [
            StimulusSpec(name, **{k: Path(v) for k, v in files.items()})
            for name, files in uneven.items()
        ],
    )
    store.store_phrases(uneven_experiment, [spec])

    assert check.clips.filter(phrase__key="utt-new").exists()
    sizes = sizes_by_phrase(uneven_experiment)
    assert {key for key, _ in sizes} == {"utt-0000", "utt-0001", "utt-new"}
    assert all(len(found) == 1 for found in sizes.values()), sizes


def test_a_replaced_clip_that_grows_the_page_grows_the_check_and_retires_the_old_file(
    tmp_path, uneven_experiment, clips, uneven, django_capture_on_commit_callbacks
):
    check = add_check(uneven_experiment, 20, check_files(clips))
    old = check.clips.get(phrase__key="utt-0000")
    old_path, old_size = Path(old.mp4.path), old.mp4.size
    # The same clip, padded far beyond its page's files (as a clip with more detail would be).
    grown = tmp_path / "grown.mp4"
    grown.write_bytes(Path(uneven["ground_truth"]["mp4"]).read_bytes())
    padding.pad_to(grown, old_size + 50_000)
    spec = PhraseSpec("utt-0000", "", [], None, [StimulusSpec("rnn", grown)])
    with django_capture_on_commit_callbacks(execute=True):
        store.store_phrases(uneven_experiment, [spec])

    clip = check.clips.get(phrase__key="utt-0000")
    assert clip.token == old.token  # the name a browser knows stays
    assert clip.mp4.size >= old_size + 50_000
    assert not old_path.exists()  # the outgrown copy goes once the change has committed
    sizes = sizes_by_phrase(uneven_experiment)
    assert all(len(found) == 1 for found in sizes.values()), sizes


def test_a_clip_too_long_for_the_phrases_stored_clips_is_refused_and_nothing_is_stored(
    uneven_experiment, clips, media_root
):
    before_files = stored_names(media_root)
    before_rows = sorted(Stimulus.objects.values_list("pk", "mp4", "frame_count"))
    spec = PhraseSpec("utt-0000", "", [], None, [StimulusSpec("rnn", Path(clips["long_mp4"]))])
    with pytest.raises(store.ClipsRefused, match=r"phrase 'utt-0000': its clips differ in length"):
        store.store_phrases(uneven_experiment, [spec])
    assert stored_names(media_root) == before_files
    assert sorted(Stimulus.objects.values_list("pk", "mp4", "frame_count")) == before_rows


def test_an_unreadable_clip_is_named_as_a_manifest_names_it(tmp_path, uneven_experiment):
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"not a video")
    spec = PhraseSpec("utt-0000", "", [], None, [StimulusSpec("rnn", broken)])
    with pytest.raises(store.ClipsRefused, match=r"phrases\[0\]\.stimuli\.rnn\.mp4: ffmpeg cannot"):
        store.store_phrases(uneven_experiment, [spec])


def test_an_attention_check_that_cannot_be_read_stores_nothing(
    tmp_path, uneven_experiment, media_root
):
    before = stored_names(media_root)
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"not a video")
    with pytest.raises(ValueError, match="mp4: ffmpeg cannot read"):
        add_check(uneven_experiment, 20, {"mp4": broken})
    assert not uneven_experiment.attention_checks.exists()
    assert stored_names(media_root) == before
