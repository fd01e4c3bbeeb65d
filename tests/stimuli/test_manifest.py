"""stimuli.manifest: what write_manifest writes, read_manifest reads back; both refuse the same."""

import dataclasses
import json

import pytest

from stimuli.manifest import (
    ManifestError,
    ManifestSpec,
    PhraseSpec,
    StimulusSpec,
    manifest_dict,
    read_manifest,
    write_manifest,
)

CONDITIONS = [("ground_truth", "reference"), ("rnn", "system"), ("anchor", "anchor")]


@pytest.fixture
def folder(tmp_path):
    """A manifest folder with placeholder clips (the reader checks files exist, not what is in them)."""
    folder = tmp_path / "stimuli"
    for key in ("utt-0", "utt-1"):
        (folder / key).mkdir(parents=True)
        for name, _ in CONDITIONS:
            for suffix in ("mp4", "webm", "png"):
                (folder / key / f"{name}.{suffix}").write_bytes(b"placeholder")
    return folder


@pytest.fixture
def audio(tmp_path):
    """A WAV outside the manifest folder, as a corpus's audio is."""
    path = tmp_path / "corpus" / "utt.wav"
    path.parent.mkdir()
    path.write_bytes(b"placeholder")
    return path


def make_spec(folder, audio, **overrides) -> ManifestSpec:
    """A valid spec with absolute paths, as read_manifest returns them."""
    phrases = [
        PhraseSpec(
            key=key,
            text=f"phrase {i}",
            timings=[["phrase", 0.1, 0.42], [str(i), 0.5, 0.875]],
            audio=audio if i == 0 else None,
            stimuli=[
                StimulusSpec(
                    condition=name,
                    mp4=folder / key / f"{name}.mp4",
                    webm=folder / key / f"{name}.webm" if name != "anchor" else None,
                    poster=folder / key / f"{name}.png",
                )
                for name, _ in CONDITIONS
            ],
        )
        for i, key in enumerate(("utt-0", "utt-1"))
    ]
    values = dict(
        slug="head-motion-test",
        title="Head Motion Survey",
        instructions="Rate how natural the head motion looks.",
        scale="bs1534",
        slider_start=30,
        phrases_per_participant=2,
        completion_url="https://example.org/done?cc={code}",
        conditions=list(CONDITIONS),
        phrases=phrases,
        source="tests (PROCEDURAL DATA)",
    )
    return ManifestSpec(**(values | overrides))


def test_what_is_written_reads_back_as_the_same_spec(folder, audio):
    spec = make_spec(folder, audio)
    path = write_manifest(folder / "manifest.json", spec)
    assert read_manifest(path) == spec


def test_files_inside_the_folder_are_written_relative_to_it_and_others_absolute(folder, audio):
    path = write_manifest(folder / "manifest.json", make_spec(folder, audio))
    first = json.loads(path.read_text())["phrases"][0]
    assert first["audio"] == str(audio.resolve())
    assert first["stimuli"]["rnn"] == {
        "mp4": "utt-0/rnn.mp4", "webm": "utt-0/rnn.webm", "poster": "utt-0/rnn.png",
    }  # fmt: skip
    assert "webm" not in first["stimuli"]["anchor"]


def test_the_written_folder_can_be_moved_as_a_whole(folder, audio, tmp_path):
    write_manifest(folder / "manifest.json", make_spec(folder, audio))
    moved = folder.rename(tmp_path / "moved")
    spec = read_manifest(moved / "manifest.json")
    assert spec.phrases[1].stimuli[0].mp4 == moved / "utt-1" / "ground_truth.mp4"


def test_a_relative_path_in_the_spec_is_taken_from_the_manifest_folder(folder, audio):
    spec = make_spec(folder, audio)
    spec.phrases[0].stimuli[0].mp4 = "utt-0/ground_truth.mp4"
    read = read_manifest(write_manifest(folder / "manifest.json", spec))
    assert read.phrases[0].stimuli[0].mp4 == folder / "utt-0" / "ground_truth.mp4"


def test_empty_optional_fields_are_left_out(folder, audio):
    spec = make_spec(folder, audio, completion_url="", source="")
    data = manifest_dict(spec, folder)
    assert "completion_url" not in data and "source" not in data
    assert read_manifest(write_manifest(folder / "manifest.json", spec)) == spec


def test_a_design_and_its_mismatched_twins_read_back(folder, audio):
    spec = make_spec(folder, audio, design="appropriateness", mismatched_of={"anchor": "rnn"})
    data = manifest_dict(spec, folder)
    assert data["design"] == "appropriateness"
    assert data["conditions"][2] == {"name": "anchor", "role": "anchor", "mismatched_of": "rnn"}
    assert read_manifest(write_manifest(folder / "manifest.json", spec)) == spec
    assert "design" not in manifest_dict(make_spec(folder, audio), folder)  # MUSHRA: the default


def bad_slug(spec):
    spec.slug = "head motion"
    return "slug: use letters, digits, '-' and '_' only (1-80), got 'head motion'"


def bad_role(spec):
    spec.conditions[1] = ("rnn", "baseline")
    return "conditions[1].role: must be one of reference, system, anchor, got 'baseline'"


def bad_scale(spec):
    spec.scale = "likert"
    return "score_bands: must be one of study, bs1534, got 'likert'"


def bad_slider(spec):
    spec.slider_start = 101
    return "slider_start: must be between 0 and 100, got 101"


def too_many_per_participant(spec):
    spec.phrases_per_participant = 3
    return "phrases_per_participant: must be between 1 and the 2 phrases given, got 3"


def missing_file(spec):
    spec.phrases[1].stimuli[0].mp4.unlink()
    return "phrases[1].stimuli.ground_truth.mp4: file not found"


def missing_condition(spec):
    del spec.phrases[0].stimuli[2]
    return "phrases[0].stimuli: missing condition 'anchor'"


def duplicate_key(spec):
    spec.phrases[1].key = spec.phrases[0].key
    return "phrases[1].key: duplicate phrase key 'utt-0'"


def overlapping_timings(spec):
    spec.phrases[0].timings[1][1] = 0.3
    return "phrases[0].timings[1]: times must be in order and non-overlapping"


# The design keys a caller allows (the app passes evaluation.designs.DESIGNS'; the library knows
# none of its own).
DESIGN_KEYS = ("mushra", "pairwise", "appropriateness", "acr")


def bad_design(spec):
    spec.design = "likert"
    return "design: must be one of mushra, pairwise, appropriateness, acr, got 'likert'"


def twin_of_nobody(spec):
    spec.mismatched_of = {"anchor": "nobody"}
    return "conditions[2].mismatched_of: no condition named 'nobody'"


def twin_of_itself(spec):
    spec.mismatched_of = {"anchor": "anchor"}
    return "conditions[2].mismatched_of: a condition cannot be its own mismatched version"


def twin_of_a_twin(spec):
    spec.mismatched_of = {"rnn": "ground_truth", "anchor": "rnn"}
    return "conditions: anchor: 'rnn' is itself a mismatched version"


@pytest.mark.parametrize(
    "spoil",
    [
        bad_slug, bad_role, bad_scale, bad_slider, too_many_per_participant, missing_file,
        missing_condition, duplicate_key, overlapping_timings, bad_design, twin_of_nobody,
        twin_of_itself, twin_of_a_twin,
    ],
)  # fmt: skip
def test_the_writer_refuses_what_the_reader_refuses_and_writes_nothing(folder, audio, spoil):
    spec = make_spec(folder, audio)
    expected = spoil(spec)
    path = folder / "manifest.json"
    with pytest.raises(ManifestError) as written:
        write_manifest(path, spec, DESIGN_KEYS)
    assert any(problem.startswith(expected) for problem in written.value.problems)
    assert not path.exists() and not list(folder.glob(".*"))

    path.write_text(json.dumps(manifest_dict(spec, folder)))
    with pytest.raises(ManifestError) as read:
        read_manifest(path, DESIGN_KEYS)
    assert read.value.problems == written.value.problems


def test_a_refused_write_leaves_the_previous_manifest_as_it_was(folder, audio):
    path = write_manifest(folder / "manifest.json", make_spec(folder, audio))
    before = path.read_text()
    with pytest.raises(ManifestError):
        write_manifest(path, dataclasses.replace(make_spec(folder, audio), scale="likert"))
    assert path.read_text() == before


def test_a_source_that_is_not_text_is_a_problem(folder, audio):
    data = manifest_dict(make_spec(folder, audio), folder) | {"source": 7}
    path = folder / "manifest.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ManifestError, match="source: must be str, got int"):
        read_manifest(path)
