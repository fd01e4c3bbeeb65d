"""synthesis.words.align and ``python -m synthesis align``: forced alignment with PocketSphinx,
on eSpeak NG speech whose word timings are known, in the WAV shapes other tools write."""

import numpy as np
import pytest
from scipy.io import wavfile
from scipy.signal import resample_poly

from synthesis.cli import cli
from synthesis.words.align import AlignError, align
from synthesis.words.timing import read_table
from synthesis.words.tts import speak

PHRASES = [
    "I think we should go home now, before the rain starts again this evening.",
    "She said the train was late, so they waited on the platform for an hour.",
    "Could you tell me where the nearest station is, please?",
]


@pytest.fixture(scope="module")
def spoken(tmp_path_factory):
    """Each phrase spoken by eSpeak NG into a WAV, with its true word timings."""
    folder = tmp_path_factory.mktemp("align")
    out = []
    for i, text in enumerate(PHRASES):
        speech = speak(text)
        path = folder / f"p{i}.wav"
        speech.write_wav(path)
        out.append((text, path, speech.words))
    return out


def test_onsets_fall_within_30_ms_of_the_true_ones_in_the_median(spoken):
    errors = []
    for text, path, truth in spoken:
        result = align(path, text)
        assert result.unplaced == []
        assert [w.word for w in result.words] == [w.word for w in truth]
        errors += [abs(a.start_s - t.start_s) for a, t in zip(result.words, truth, strict=True)]
        assert all(w.end_s > w.start_s for w in result.words)
    assert np.median(errors) < 0.030, sorted(errors)


def test_other_wav_shapes_give_the_same_timings(spoken, tmp_path):
    text, path, _ = spoken[0]
    rate, samples = wavfile.read(path)
    reference = align(path, text).words
    as_float = tmp_path / "float.wav"
    wavfile.write(as_float, rate, samples.astype(np.float32) / 32768)
    stereo = tmp_path / "stereo48k.wav"
    resampled = resample_poly(samples.astype(np.float64), 48000, rate)
    wavfile.write(stereo, 48000, np.stack([resampled, resampled * 0.5], 1).astype(np.int16))
    for other in (as_float, stereo):
        words = align(other, text).words
        assert [w.word for w in words] == [w.word for w in reference]
        assert (
            max(abs(a.start_s - b.start_s) for a, b in zip(words, reference, strict=True)) <= 0.03
        )


def test_a_word_the_dictionary_lacks_is_reported_and_not_placed(spoken):
    text, path, _ = spoken[2]
    result = align(path, text.replace("station", "stationzzq"))
    assert result.unplaced == [(7, "stationzzq")]
    assert "stationzzq" not in [w.word for w in result.words]
    assert len(result.words) == len(text.split()) - 1


def test_speech_that_cannot_hold_the_words_is_refused(tmp_path):
    silence = tmp_path / "short.wav"
    wavfile.write(silence, 16000, np.zeros(1600, np.int16))  # 0.1 s
    with pytest.raises(AlignError, match="aligned 0 of"):
        align(silence, PHRASES[1])
    not_wav = tmp_path / "x.wav"
    not_wav.write_text("not audio")
    with pytest.raises(AlignError, match="not a WAV file"):
        align(not_wav, "hello")


def test_the_command_writes_a_table_that_import_reads(spoken, tmp_path, capsys):
    text, path, truth = spoken[1]
    transcript = tmp_path / "p.txt"
    transcript.write_text(text + " Zzqword.", encoding="utf-8")
    out = tmp_path / "p.tsv"
    assert cli(["align", str(path), str(transcript), "--out", str(out)]) == 0
    assert [w.word for w in read_table(out)] == [w.word for w in truth]
    assert "'zzqword' is not in the aligner's dictionary" in capsys.readouterr().err
    assert cli(["align", str(path), str(tmp_path / "missing.txt")]) == 2
    assert "missing.txt: no such file" in capsys.readouterr().err
    transcript.write_bytes(b"\xff\xfe\x00bad")
    assert cli(["align", str(path), str(transcript)]) == 2
    assert "not UTF-8 text" in capsys.readouterr().err
