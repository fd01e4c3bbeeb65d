"""A phrase's clips, rendered for motions from still to jittery and padded as stored, read by
every size we know: what docs/viewing.md says is equal is equal, what it says differs differs."""

import pytest

from bench.bench_blinding import decoded_byte_counts, phrase_clips, readings
from renderer import media_sizes

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    folder = tmp_path_factory.mktemp("blinding")
    return phrase_clips(folder, size_px=96, seconds=1.2)


def read(clips, kind: str) -> dict[str, dict]:
    return {name: readings(files[kind]) for name, files in clips.items()}


def test_the_mp4s_are_equal_by_size_on_the_wire_stripped_and_sample_for_sample(clips):
    rows = read(clips, "mp4")
    for reading in ("wire", "stripped", "video", "audio"):
        assert len({repr(row[reading]) for row in rows.values()}) == 1, reading
    assert rows["still"]["stripped"] == rows["still"]["wire"]  # nothing to strip


def test_the_mp4s_need_no_padding_their_encoding_makes_them_one_size(clips):
    top = {name: media_sizes.mp4_top_level_boxes(files["mp4"]) for name, files in clips.items()}
    assert len(set(map(tuple, top.values()))) == 1
    assert all(kind != "free" or size == 8 for kind, size in top["still"])  # ffmpeg's own
    # The whole moov, every sample table (stsz, stco, stts, ctts, stss) included, byte for byte
    assert len({moov(files["mp4"]) for files in clips.values()}) == 1


def moov(path) -> bytes:
    data, offset = path.read_bytes(), 0
    for kind, size in media_sizes.mp4_top_level_boxes(path):
        if kind == "moov":
            return data[offset : offset + size]
        offset += size
    raise AssertionError(f"{path} has no moov box")


def test_a_bitstream_parser_that_drops_filler_still_orders_the_motions(clips):
    payload = {name: row["payload"] for name, row in read(clips, "mp4").items()}
    assert payload["still"] < payload["nod"] < payload["walk"]  # as docs/viewing.md says


def test_the_webms_are_equal_on_the_wire_and_stripped_but_not_by_their_blocks(clips):
    rows = read(clips, "webm")
    assert len({row["wire"] for row in rows.values()}) == 1
    assert all(row["stripped"] == row["wire"] for row in rows.values())  # random filler
    assert len({repr(row["audio"]) for row in rows.values()}) == 1
    assert rows["still"]["samples"] < rows["nod"]["samples"] < rows["walk"]["samples"]


@pytest.mark.browser
def test_chromium_decodes_as_many_bytes_of_each_mp4_but_not_of_each_webm(clips, browser):
    names = list(clips)
    mp4 = decoded_byte_counts([clips[name]["mp4"] for name in names], browser)
    assert len(set(mp4)) == 1 and mp4[0] == readings(clips["still"]["mp4"])["samples"]
    webm = dict(
        zip(
            names,
            decoded_byte_counts([clips[name]["webm"] for name in names], browser),
            strict=False,
        )
    )
    assert webm["still"] < webm["walk"]
