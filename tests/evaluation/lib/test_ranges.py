import pytest

from evaluation.lib.ranges import UnsatisfiableRange, parse_range, read_chunks


@pytest.mark.parametrize(
    "header, expected",
    [
        (None, None),
        ("", None),
        ("bytes=0-", (0, 999)),
        ("bytes=100-199", (100, 199)),
        ("bytes=900-5000", (900, 999)),
        ("bytes=-100", (900, 999)),
        ("bytes=-5000", (0, 999)),
        ("items=0-5", None),
        ("bytes=0-1,5-9", None),
    ],
)
def test_it_parses_single_byte_ranges(header, expected):
    assert parse_range(header, 1000) == expected


@pytest.mark.parametrize("header", ["bytes=1000-", "bytes=500-100", "bytes=-0"])
def test_it_refuses_ranges_outside_the_file(header):
    with pytest.raises(UnsatisfiableRange):
        parse_range(header, 1000)


def test_read_chunks_yields_exactly_the_range(tmp_path):
    path = tmp_path / "data.bin"
    path.write_bytes(bytes(range(256)) * 4)
    assert b"".join(read_chunks(path, 10, 700, chunk_size=64)) == (bytes(range(256)) * 4)[10:701]
