"""Padding to one byte size: exact sizes, files that still decode, and clear refusals."""

import functools
import shutil
import struct
import subprocess

import imageio_ffmpeg
import pytest
from PIL import Image

from renderer import padding
from tests.evaluation.media import make_clip


def ffmpeg(*args: str) -> subprocess.CompletedProcess:
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-v", "error", "-y", *args]
    return subprocess.run(command, capture_output=True, text=True)


def poster(path, size_px: int, seed: int):
    """A PNG of noise, so different sizes or seeds give different file sizes."""
    image = Image.effect_noise((size_px, size_px), 40 + seed).convert("RGB")
    image.save(path)
    return path


@pytest.fixture(scope="module")
def media(tmp_path_factory):
    """Source files, never changed by a test: take a ``copy`` of one."""
    folder = tmp_path_factory.mktemp("padding-media")
    files = {
        "mp4": make_clip(folder / "moov-last.mp4", 1.0),  # ffmpeg's default: moov after mdat
        "long_mp4": make_clip(folder / "long.mp4", 1.4),
        "webm": make_clip(folder / "clip.webm", 1.0),
        "long_webm": make_clip(folder / "long.webm", 1.4),
        "png": poster(folder / "poster.png", 48, 0),
        "big_png": poster(folder / "big.png", 64, 1),
    }
    # As the renderer writes it: moov first (faststart), then mdat.
    files["faststart_mp4"] = folder / "faststart.mp4"
    ffmpeg(
        "-i",
        str(files["mp4"]),
        "-c",
        "copy",
        "-movflags",
        "+faststart",
        str(files["faststart_mp4"]),
    )
    # As a live recorder writes it: Segment and Clusters of unknown size.
    files["live_webm"] = folder / "live.webm"
    with open(files["live_webm"], "wb") as out:
        command = ["-i", str(files["webm"]), "-c", "copy", "-f", "webm", "pipe:1"]
        subprocess.run(
            [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", *command], stdout=out, check=True
        )
    assert files["live_webm"].read_bytes()[40:48] == bytes.fromhex("01ffffffffffffff")
    return files


@pytest.fixture
def copy(media, tmp_path):
    def copy(key: str, name: str | None = None):
        source = media[key]
        return shutil.copy(source, tmp_path / (name or source.name))

    return copy


def top_level_boxes(path) -> list[tuple[bytes, int]]:
    data, boxes, offset = path.read_bytes(), [], 0
    while offset < len(data):
        size, kind = struct.unpack(">I4s", data[offset : offset + 8])
        if size == 1:
            size = struct.unpack(">Q", data[offset + 8 : offset + 16])[0]
        boxes.append((kind, size))
        offset += size
    return boxes


def assert_decodes_like(path, source):
    """ffmpeg reads ``path`` with no error and finds as many frames as in ``source``."""
    result = ffmpeg("-i", str(path), "-f", "null", "-")
    assert result.returncode == 0 and result.stderr == ""
    assert imageio_ffmpeg.count_frames_and_secs(str(path)) == (
        imageio_ffmpeg.count_frames_and_secs(str(source))
    )


def assert_same_picture(path, source):
    with Image.open(path) as padded:
        padded.verify()  # checks every chunk's CRC
    with Image.open(path) as padded, Image.open(source) as original:
        assert padded.tobytes() == original.tobytes()


# Containers: each padded file has exactly the target size and still decodes.


@pytest.mark.parametrize("key", ["faststart_mp4", "mp4", "webm", "live_webm"])
@pytest.mark.parametrize("gap", ["minimum", 129, 70_000])
def test_a_padded_clip_has_the_target_size_and_decodes_to_the_same_frames(key, gap, media, copy):
    path = copy(key)
    gap = padding.MINIMUM_GAP[path.suffix] if gap == "minimum" else gap
    target = path.stat().st_size + gap
    padding.pad_to(path, target)
    assert path.stat().st_size == target
    assert_decodes_like(path, media[key])


@pytest.mark.parametrize("gap", [12, 13, 5000])
def test_a_padded_poster_has_the_target_size_and_the_same_pixels(gap, media, copy):
    path = copy("png")
    target = path.stat().st_size + gap
    padding.pad_to(path, target)
    assert path.stat().st_size == target
    assert_same_picture(path, media["png"])
    data = path.read_bytes()
    assert data[-12:] == media["png"].read_bytes()[-12:]  # IEND stays last
    assert data[-12 - gap + 4 : -12 - gap + 8] == b"paDd"


def test_mp4_padding_is_a_free_box_after_the_last_box_and_keeps_faststart(media, copy):
    path = copy("faststart_mp4")
    original = top_level_boxes(path)
    assert [kind for kind, _ in original].index(b"moov") < [k for k, _ in original].index(b"mdat")
    padding.pad_to(path, path.stat().st_size + 100)
    assert top_level_boxes(path) == [*original, (b"free", 100)]


def test_webm_padding_is_a_void_at_the_end_of_a_grown_segment(media, copy):
    path = copy("webm")
    before = path.read_bytes()
    segment_at = before.index(bytes.fromhex("18538067"))
    padding.pad_to(path, len(before) + 130)
    after = path.read_bytes()
    size_field = after[segment_at + 4 : segment_at + 12]  # ffmpeg writes an 8-byte size
    assert size_field[0] == 0x01
    assert int.from_bytes(size_field[1:], "big") == len(after) - segment_at - 12
    assert after[-130:-127] == bytes([0xEC, 0x40, 127])  # Void, 2-byte size 127, 127 bytes
    assert after[:-130] == before[: segment_at + 4] + size_field + before[segment_at + 12 :]
    assert after[-1] != 0 or after[-2] != 0  # random filler: no run of zeros to strip


def test_mp4_and_webm_filler_is_random_so_stripping_zeros_finds_no_encoded_size(media, copy):
    for name in ("faststart_mp4", "webm"):
        path = copy(name)
        padding.pad_to(path, path.stat().st_size + 4096)
        data = path.read_bytes()
        assert len(data.rstrip(bytes(1))) > len(data) - 8  # a zero run of 8 has odds 2**-64
        assert len(set(data[-4000:])) > 200  # not one repeated byte either


def test_a_segment_size_too_short_to_grow_leaves_the_void_at_root_level(media, tmp_path):
    # A WebM whose Segment size field is 3 bytes wide (21 bits); it stays valid, as Segment
    # positions count from the start of the Segment's data.
    data = media["webm"].read_bytes()
    at = data.index(bytes.fromhex("18538067")) + 4
    data = data[:at] + padding._ebml_size(len(data) - at - 8, 3) + data[at + 8 :]
    path = tmp_path / "narrow.webm"
    path.write_bytes(data)
    assert_decodes_like(path, media["webm"])

    padding.pad_to(path, len(data) + 50)  # still fits in 21 bits: the Void joins the Segment
    assert path.read_bytes()[at : at + 3] == padding._ebml_size(len(data) + 50 - at - 3, 3)
    assert_decodes_like(path, media["webm"])

    before = path.read_bytes()
    padding.pad_to(path, 2**21 + 1000)  # past 21 bits: the Void stays after the Segment
    assert path.stat().st_size == 2**21 + 1000 and path.read_bytes().startswith(before)
    assert_decodes_like(path, media["webm"])


def test_an_mp4_box_too_big_for_32_bits_takes_the_largesize_form(media, copy, monkeypatch):
    monkeypatch.setattr(padding, "_MP4_COMPACT_MAX", 1000)
    path = copy("faststart_mp4")
    padding.pad_to(path, path.stat().st_size + 5000)
    data = path.read_bytes()
    assert data[-5000:-4984] == struct.pack(">I4sQ", 1, b"free", 5000)
    assert top_level_boxes(path)[-1] == (b"free", 5000)
    assert_decodes_like(path, media["faststart_mp4"])


def test_a_png_gap_beyond_one_chunk_is_split_into_several(media, copy, monkeypatch):
    monkeypatch.setattr(padding, "_png_chunks", functools.partial(padding._png_chunks, largest=100))
    path = copy("png")
    target = path.stat().st_size + 1000
    padding.pad_to(path, target)
    assert path.stat().st_size == target and path.read_bytes().count(b"paDd") == 9
    assert_same_picture(path, media["png"])


# The padding itself, at the edges of each size encoding.


@pytest.mark.parametrize(
    "gap, header",
    [
        (8, struct.pack(">I4s", 8, b"free")),
        (2**32 - 1, struct.pack(">I4s", 2**32 - 1, b"free")),
        (2**32, struct.pack(">I4sQ", 1, b"free", 2**32)),
        (2**40, struct.pack(">I4sQ", 1, b"free", 2**40)),
    ],
)
def test_a_free_box_is_exactly_the_gap_in_the_compact_or_largesize_form(gap, header):
    pieces = padding._free_box(gap)
    assert pieces == [header, padding._Noise(gap - len(header))]


@pytest.mark.parametrize(
    "gap, size_width", [(2, 1), (3, 1), (128, 1), (129, 2), (130, 2), (2**14 + 1, 2),
                        (2**14 + 2, 3), (2**56 + 7, 8)]
)  # fmt: skip
def test_a_void_is_exactly_the_gap_with_the_narrowest_size_that_fits(gap, size_width):
    header, filler = padding._void(gap)
    zeros = filler.count
    assert header[0] == 0xEC and len(header) == 1 + size_width
    assert header[1] >> (8 - size_width) == 1  # the VINT marker says how wide the size is
    size = int.from_bytes(header[1:], "big") & ~(1 << (7 * size_width))
    assert size == zeros and size != 2 ** (7 * size_width) - 1  # all ones would mean unknown
    assert len(header) + zeros == gap


@pytest.mark.parametrize("gap", [0, 1, 2**56 + 8])
def test_a_void_cannot_be_shorter_than_two_bytes_or_wider_than_eight_size_bytes(gap):
    with pytest.raises(ValueError, match="cannot be"):
        padding._void(gap)


@pytest.mark.parametrize(
    "sizes, minimum_gap, expected",
    [
        ([100, 100, 100], 8, 100),  # equal files stay as they are
        ([100, 92, 60], 8, 100),  # every gap is 0 or at least 8
        ([100, 95], 8, 108),  # a gap of 5 cannot be filled: go 8 past the largest
        ([100, 99], 2, 102),
        ([100, 100, 89], 12, 112),
        ([500], 12, 500),
        ([], 8, 0),
    ],
)
def test_the_common_size_leaves_no_gap_too_small_to_fill(sizes, minimum_gap, expected):
    target = padding.common_size(sizes, minimum_gap)
    assert target == expected
    assert all(target - size == 0 or target - size >= minimum_gap for size in sizes)


# Groups.


@pytest.mark.parametrize(
    "keys",
    [("faststart_mp4", "long_mp4", "mp4"), ("webm", "long_webm", "live_webm"), ("png", "big_png")],
)
def test_a_group_is_padded_to_one_size(keys, media, copy):
    paths = [copy(key, f"{i}-{media[key].name}") for i, key in enumerate(keys)]
    sizes = [path.stat().st_size for path in paths]
    assert len(set(sizes)) > 1
    target = padding.equalise_sizes(paths)
    assert target >= max(sizes) and [path.stat().st_size for path in paths] == [target] * len(keys)
    for path, key in zip(paths, keys, strict=True):
        if path.suffix == ".png":
            assert_same_picture(path, media[key])
        else:
            assert_decodes_like(path, media[key])


def test_a_group_of_equal_files_is_left_alone(media, copy):
    paths = [copy("png", "a.png"), copy("png", "b.png")]
    assert padding.equalise_sizes(paths) == media["png"].stat().st_size
    assert all(path.read_bytes() == media["png"].read_bytes() for path in paths)


def test_an_empty_group_is_size_zero():
    assert padding.equalise_sizes([]) == 0


def test_a_group_of_mixed_formats_is_refused(copy):
    paths = [copy("png"), copy("mp4")]
    before = [path.read_bytes() for path in paths]
    with pytest.raises(ValueError, match="files of one format only, got .mp4, .png"):
        padding.equalise_sizes(paths)
    assert [path.read_bytes() for path in paths] == before


def test_one_bad_file_leaves_the_whole_group_untouched(copy):
    good, bad = copy("mp4", "good.mp4"), copy("long_mp4", "bad.mp4")
    bad.write_bytes(bad.read_bytes()[:-100])
    before = good.read_bytes(), bad.read_bytes()
    with pytest.raises(ValueError, match="bad.mp4: truncated"):
        padding.equalise_sizes([good, bad])
    assert (good.read_bytes(), bad.read_bytes()) == before


# Refusals: a clear ValueError, the file untouched, nothing left beside it.


def truncate(path, count=100):
    path.write_bytes(path.read_bytes()[:-count])


@pytest.mark.parametrize(
    "key, name, spoil, gap, message",
    [
        ("mp4", "clip.avi", None, 100, r"cannot pad a \.avi file"),
        ("mp4", "clip", None, 100, "cannot pad a suffix-less file"),
        ("mp4", None, None, -1, "larger than the target"),
        ("mp4", None, None, 7, "a gap of 7 bytes cannot be filled; .mp4 padding takes at least 8"),
        ("webm", None, None, 1, "a gap of 1 bytes cannot be filled; .webm padding takes at least 2"),
        ("png", None, None, 11, "a gap of 11 bytes cannot be filled; .png padding takes at least 12"),
        ("mp4", None, truncate, 100, r"truncated: the b'moov' box at byte \d+ needs"),
        ("faststart_mp4", None, truncate, 100, r"truncated: the b'mdat' box"),
        ("webm", None, truncate, 100, "truncated: the Segment needs"),
        ("live_webm", None, lambda p: truncate(p, 3), 100, "truncated"),
        ("png", None, truncate, 100, "truncated"),
        ("png", "poster.mp4", None, 100, "not an MP4 file"),
        ("mp4", "clip.webm", None, 100, "not a WebM file"),
        ("webm", "clip.png", None, 100, "not a PNG file: no PNG signature"),
        ("mp4", None, lambda p: p.write_bytes(p.read_bytes() + b"junk"), 100, "truncated"),
        ("png", None, lambda p: p.write_bytes(p.read_bytes() + b"junk"), 100, "4 bytes follow the IEND"),
    ],
)  # fmt: skip
def test_a_file_that_cannot_be_padded_is_refused_and_left_untouched(
    key, name, spoil, gap, message, copy, tmp_path
):
    path = copy(key, name)
    if spoil:
        spoil(path)
    before = path.read_bytes()
    with pytest.raises(ValueError, match=message) as caught:
        padding.pad_to(path, len(before) + gap)
    assert str(path) in str(caught.value)
    assert path.read_bytes() == before and list(tmp_path.iterdir()) == [path]


def test_check_walks_a_file_without_changing_it(media, copy):
    path = copy("webm")
    assert padding.check(path) == media["webm"].stat().st_size
    truncate(path)
    with pytest.raises(ValueError, match="truncated"):
        padding.check(path)


def test_a_file_of_the_target_size_is_left_as_it_is(media, copy):
    path = copy("faststart_mp4")
    padding.pad_to(path, path.stat().st_size)
    assert path.read_bytes() == media["faststart_mp4"].read_bytes()


def test_an_interrupted_pad_leaves_the_original_and_no_partial_file(copy, tmp_path, monkeypatch):
    path = copy("webm")
    before = path.read_bytes()

    def interrupt(out, count):
        out.write(bytes(10))
        raise KeyboardInterrupt

    monkeypatch.setattr(padding, "_write_noise", interrupt)
    with pytest.raises(KeyboardInterrupt):
        padding.pad_to(path, len(before) + 5000)
    assert path.read_bytes() == before and list(tmp_path.iterdir()) == [path]
