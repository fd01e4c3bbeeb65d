"""evaluation.clips.readiness: what keeps an experiment from opening, as plain facts (no database)."""

import pytest

from evaluation.clips.readiness import NO_PHRASES, ClipFacts, ExperimentFacts, problems

STUDY = [("ground_truth", "reference"), ("rnn", "system"), ("encoder_decoder", "system")]


def clip(frames=25, webm=True, poster=True) -> ClipFacts:
    return ClipFacts(frame_count=frames, has_webm=webm, has_poster=poster)


def facts(conditions=STUDY, phrases=None, **fields) -> ExperimentFacts:
    if phrases is None:
        phrases = {"p1": {name: clip() for name, _ in conditions}}
    return ExperimentFacts(scale=fields.pop("scale", "study"), conditions=conditions,
                           phrases=phrases, **fields)  # fmt: skip


def test_a_complete_experiment_is_ready():
    assert problems(facts()) == []


def test_it_names_a_phrase_without_a_clip_for_every_condition():
    found = problems(facts(phrases={"p1": {"ground_truth": clip()}, "p2": {}}))
    assert found == [
        "Phrase 'p1' has no clip for 'rnn' and 'encoder_decoder'.",
        "Phrase 'p2' has no clip for 'ground_truth', 'rnn' and 'encoder_decoder'.",
    ]


def test_it_names_clips_of_a_phrase_that_differ_by_more_than_a_frame():
    lengths = {"ground_truth": clip(25), "rnn": clip(26), "encoder_decoder": clip(27)}
    assert problems(facts(phrases={"p1": lengths})) == [
        "Phrase 'p1': its clips differ in length by more than one frame "
        "(ground_truth: 25 frames; rnn: 26 frames; encoder_decoder: 27 frames)."
    ]


def test_one_frame_apart_is_within_the_tolerance():
    lengths = {"ground_truth": clip(25), "rnn": clip(26), "encoder_decoder": clip(26)}
    assert problems(facts(phrases={"p1": lengths})) == []


def test_an_experiment_with_no_phrases_or_no_conditions_is_not_ready():
    assert problems(facts(phrases={})) == [NO_PHRASES]
    assert problems(facts(conditions=[], phrases={})) == [
        "It has no conditions: add at least one (name and role) below.",
        NO_PHRASES,
    ]


@pytest.mark.parametrize(
    "fields",
    [{"scale": "bs1534"}, {"reference_rule_on": True}],
)
def test_a_scale_or_rule_that_reads_the_reference_needs_one(fields):
    conditions = [("rnn", "system"), ("encoder_decoder", "anchor")]
    found = problems(facts(conditions=conditions, **fields))
    assert len(found) == 1 and found[0].startswith("No condition has the role reference")


def test_the_study_scale_without_screening_needs_no_reference():
    conditions = [("rnn", "system"), ("encoder_decoder", "system")]
    assert problems(facts(conditions=conditions)) == []


def test_two_references_are_one_too_many():
    conditions = [("a", "reference"), ("b", "reference")]
    assert problems(facts(conditions=conditions)) == [
        "2 conditions have the role reference; the report and the screening rules need exactly one."
    ]


def test_the_anchor_rule_needs_exactly_one_anchor():
    assert problems(facts(anchor_rule_on=True)) == [
        "0 conditions have the role anchor; BS.1534-3's anchor rule needs exactly one."
    ]


def test_a_webm_or_poster_for_some_clips_only_is_named():
    clips = {"ground_truth": clip(), "rnn": clip(webm=False), "encoder_decoder": clip(poster=False)}
    assert problems(facts(phrases={"p1": clips})) == [
        "In phrase 'p1' 'ground_truth' and 'encoder_decoder' have a WebM, 'rnn' not.",
        "In phrase 'p1' 'ground_truth' and 'rnn' have a poster, 'encoder_decoder' not.",
    ]


def test_conditions_and_an_attention_check_must_fit_the_letters():
    conditions = [(f"c{i}", "reference" if i == 0 else "system") for i in range(26)]
    assert problems(facts(conditions=conditions)) == []
    found = problems(facts(conditions=conditions, attention_checks=1))
    assert found == [
        "A page would show 27 clips (conditions and an attention check); the letters A-Z allow 26."
    ]


TWINS = {"ground_truth_mismatched": "ground_truth", "rnn_mismatched": "rnn"}
WITH_TWINS = [*STUDY[:2], ("ground_truth_mismatched", "reference"), ("rnn_mismatched", "system")]


def appropriateness(phrases=None, **fields) -> ExperimentFacts:
    if phrases is None:
        phrases = {key: {name: clip() for name, _ in WITH_TWINS} for key in ("p1", "p2")}
    return facts(WITH_TWINS, phrases, design="appropriateness", twins=TWINS, **fields)


def test_speech_appropriateness_is_ready_with_every_twins_clip_of_every_phrase():
    # The reference's twin has its role too, and is no second reference.
    assert problems(appropriateness()) == []


def test_it_names_the_twin_clips_a_phrase_lacks():
    phrases = {"p1": {name: clip() for name, _ in WITH_TWINS}, "p2": {"ground_truth": clip()}}
    assert problems(appropriateness(phrases)) == [
        "Phrase 'p2' has no clip for 'rnn', 'ground_truth_mismatched' and 'rnn_mismatched'."
    ]


def test_it_names_conditions_without_a_twin_and_phrases_without_a_draw():
    phrases = {key: {name: clip() for name, _ in STUDY[:2]} for key in ("p1", "p2")}
    found = problems(facts(STUDY[:2], phrases, design="appropriateness", undrawn=["p2"]))
    how = (
        'add them with the action "Add mismatched clips" of the experiment list, or '
        "manage.py add_mismatches SLUG."
    )
    assert found == [
        f"Condition(s) 'ground_truth' and 'rnn' have no mismatched twin yet: {how}",
        f"Phrase(s) 'p2' have no mismatch source drawn: {how}",
    ]


def test_speech_appropriateness_needs_two_phrases():
    phrases = {"p1": {name: clip() for name, _ in WITH_TWINS}}
    assert problems(appropriateness(phrases)) == [
        "It has one phrase; a mismatched clip takes another phrase's motion: add one."
    ]
