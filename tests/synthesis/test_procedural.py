"""The procedural corpus's grammar and motion rules (no speech synthesis needed here)."""

import numpy as np
import pytest

from synthesis.corpus import procedural
from synthesis.corpus.grammar import Grammar, Sentence, Token, lexical_tags
from synthesis.words.timing import Word


def timed(sentence: Sentence, word_s: float = 0.3, gap_s: float = 0.05) -> list[Word]:
    words, t = [], 0.2
    for token in sentence.tokens:
        words.append(Word(token.word, t, t + word_s))
        t += word_s + gap_s
    return words


def speaker(**changes):
    base = procedural.make_speakers(seed=0)[0]
    return procedural.SpeakerProfile(**{**base.to_dict(), **changes})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grammar_is_deterministic_per_seed(seed):
    a = [Grammar(np.random.default_rng(seed)).utterance().text() for _ in range(1)]
    b = [Grammar(np.random.default_rng(seed)).utterance().text() for _ in range(1)]
    assert a == b


def test_grammar_produces_varied_conversational_sentences():
    grammar = Grammar(np.random.default_rng(0))
    sentences = [grammar.utterance() for _ in range(300)]
    texts = {s.text() for s in sentences}
    assert len(texts) > 290, "the grammar should rarely repeat a sentence"
    tags = set().union(*(t.tags for s in sentences for t in s.tokens))
    assert {"affirm", "negate", "inclusive", "emphasis", "hesitation", "quote", "list"} <= tags
    assert any(s.is_question for s in sentences)
    assert any("'" in t.word for s in sentences for t in s.tokens), "contractions appear"
    assert all(5 <= len(s.tokens) <= 24 for s in sentences)


@pytest.mark.parametrize(
    ("word", "tag"),
    [
        ("yeah", "affirm"),
        ("didn't", "negate"),
        ("nobody", "negate"),
        ("everything", "inclusive"),
        ("uh", "hesitation"),
    ],
)
def test_lexical_tags_come_from_the_word(word, tag):
    assert tag in lexical_tags(word)


def test_speakers_are_thirteen_and_deterministic():
    a, b = procedural.make_speakers(7), procedural.make_speakers(7)
    assert len(a) == 13 and a == b
    assert len({s.id for s in a}) == 13
    assert procedural.make_speakers(8) != a


def test_motion_has_the_contract_shape_and_is_deterministic():
    sentence = Grammar(np.random.default_rng(3)).utterance()
    words = timed(sentence)
    duration = words[-1].end_s + 0.4
    a = procedural.generate_motion(sentence, words, duration, speaker(), np.random.default_rng(5))
    b = procedural.generate_motion(sentence, words, duration, speaker(), np.random.default_rng(5))
    # float64: the corpus quantises it when it stores it (synthesis.corpus.store.quantise_motion)
    assert a.dtype == np.float64 and a.shape == (round(duration * 100), 6)
    np.testing.assert_array_equal(a, b)


def test_same_timings_with_different_words_give_different_motion():
    """Words carry information that timing alone does not."""
    neutral = Sentence([Token(w) for w in "the film was on at the cinema".split()], False, set())
    loaded = Sentence(
        [Token(w, lexical_tags(w)) for w in "yeah nobody was there at all".split()]
        + [Token("no", {"negate"})],
        False,
        set(),
    )
    words_neutral = timed(neutral)
    words_loaded = [
        Word(t.word, w.start_s, w.end_s) for t, w in zip(loaded.tokens, words_neutral, strict=True)
    ]
    duration = words_neutral[-1].end_s + 0.5
    always = speaker(trigger_probability=1.0)
    a = procedural.generate_motion(
        neutral, words_neutral, duration, always, np.random.default_rng(1)
    )
    b = procedural.generate_motion(loaded, words_loaded, duration, always, np.random.default_rng(1))
    # Same seed and timings: only the gestures the words trigger differ.
    difference_deg = np.abs(a[:, :3] - b[:, :3]).max()
    assert difference_deg > 3.0


def test_a_negation_makes_a_shake_in_yaw_not_pitch():
    sentence = Sentence([Token("the"), Token("no", {"negate"}), Token("film")], False, set())
    words = [Word("the", 0.2, 0.4), Word("no", 0.5, 0.9), Word("film", 1.0, 1.4)]
    plain = Sentence([Token("the"), Token("big"), Token("film")], False, set())
    kwargs = dict(duration_s=2.5, speaker=speaker(trigger_probability=1.0, jitter_s=0.0))
    a = procedural.generate_motion(sentence, words, rng=np.random.default_rng(0), **kwargs)
    b = procedural.generate_motion(plain, words, rng=np.random.default_rng(0), **kwargs)
    yaw = np.abs(a[:, procedural.RY] - b[:, procedural.RY]).max()
    pitch = np.abs(a[:, procedural.RX] - b[:, procedural.RX]).max()
    assert yaw > 3.0 and pitch < 0.5


def test_a_question_tilts_the_head_at_the_end():
    tokens = [Token(w) for w in "do you like the film".split()]
    words = timed(Sentence(tokens, True, set()))
    always = speaker(trigger_probability=1.0, tilt_side=1.0)
    duration = words[-1].end_s + 0.5
    q = procedural.generate_motion(
        Sentence(tokens, True, set()), words, duration, always, np.random.default_rng(0)
    )
    s = procedural.generate_motion(
        Sentence(tokens, False, set()), words, duration, always, np.random.default_rng(0)
    )
    roll_change = q[:, procedural.RZ] - s[:, procedural.RZ]
    assert roll_change[-1] > 3.0 and abs(roll_change[0]) < 0.1


def test_motion_has_little_power_above_the_25_fps_nyquist():
    grammar = Grammar(np.random.default_rng(11))
    sentence = grammar.utterance()
    words = timed(sentence, word_s=0.25)
    data = procedural.generate_motion(
        sentence, words, words[-1].end_s + 0.3, speaker(), np.random.default_rng(2)
    )
    centred = data - data.mean(axis=0)
    power = np.abs(np.fft.rfft(centred, axis=0)) ** 2
    freqs = np.fft.rfftfreq(len(data), d=1 / 100)
    assert power[freqs > 12.5].sum() / power.sum() < 0.01


def test_translations_follow_rotations_about_the_neck():
    tokens = [Token("yeah", {"affirm"})] * 3
    words = [Word("yeah", 0.2 + 0.4 * i, 0.5 + 0.4 * i) for i in range(3)]
    data = procedural.generate_motion(
        Sentence(tokens, False, set()),
        words,
        2.0,
        speaker(trigger_probability=1.0),
        np.random.default_rng(0),
    )
    # A nod (pitch) moves the head's centre forward/down: ty and tz correlate with rx.
    assert abs(np.corrcoef(data[:, procedural.RX], data[:, 5])[0, 1]) > 0.5


def test_it_rejects_timings_that_do_not_match_the_tokens():
    sentence = Sentence([Token("a"), Token("b")], False, set())
    with pytest.raises(ValueError, match="1 timed words for 2 tokens"):
        procedural.generate_motion(
            sentence, [Word("a", 0, 1)], 2.0, speaker(), np.random.default_rng(0)
        )
