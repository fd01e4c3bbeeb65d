"""stimuli.captions: a phrase's words as a WebVTT track, and tracks padded to one size."""

import pytest

from stimuli import captions

TIMINGS = [
    ["I", 0.10, 0.20], ["think", 0.22, 0.50], ["that", 0.52, 0.70], ["we", 0.72, 0.80],
    ["should", 0.82, 1.10], ["go", 1.12, 1.30], ["home", 1.32, 1.60], ["now", 1.62, 1.90],
]  # fmt: skip


def test_words_go_into_cues_of_at_most_seven_words_timed_from_their_words():
    cues = captions.cues_from_timings(TIMINGS)
    assert cues == [(0.10, 1.60, "I think that we should go home"), (1.62, 1.90, "now")]


def test_a_cue_ends_before_it_lasts_longer_than_its_limit():
    slow = [["one", 0.0, 1.0], ["two", 1.5, 2.5], ["three", 3.0, 4.0]]
    assert [t for _, _, t in captions.cues_from_timings(slow, max_cue_s=3.5)] == [
        "one two",
        "three",
    ]


def test_the_track_is_webvtt_with_escaped_text():
    text = captions.webvtt([(0.1, 61.25, "fish & <chips>"), (3661.0, 3662.5, "later")])
    assert text == (
        "WEBVTT\n\n"
        "00:00:00.100 --> 00:01:01.250\nfish &amp; &lt;chips&gt;\n\n"
        "01:01:01.000 --> 01:01:02.500\nlater\n"
    )
    assert captions.webvtt([]) == "WEBVTT\n\n"


def test_tracks_pad_to_one_size_with_a_note_and_keep_their_cues():
    tracks = [captions.webvtt(captions.cues_from_timings(TIMINGS)), captions.webvtt([(0, 1, "x")])]
    size = captions.padded_size(tracks)
    padded = [captions.padded(t, size) for t in tracks]
    assert {len(p) for p in padded} == {size}
    for track, data in zip(tracks, padded, strict=True):
        assert data.startswith(track.encode()) and b"\nNOTE " in data[len(track) :]
    with pytest.raises(ValueError, match="cannot be padded"):
        captions.padded(tracks[0], 10)
