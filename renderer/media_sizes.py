"""What a clip's bytes tell of its encoded size, read the ways a participant's tools could.

The blinding (``renderer.padding``) makes a phrase's files of one kind one byte size. A reader
that looks past the byte count can still measure the media inside; each function here is one
such reading, so that a test and ``python -m bench.bench_blinding`` can compare a page's clips
by every reading at once:

- :func:`mp4_top_level_boxes`: the boxes a file holds and their sizes (padding is a ``free``).
- :func:`stripped_size`: the file less its trailing run of zero bytes (what zero padding hides).
- :func:`mp4_sample_sizes`: each track's sample sizes from the ``stsz`` box (ISO/IEC 14496-12
  8.7.3), which a browser hands its decoder one by one (Chromium counts them in
  ``webkitVideoDecodedByteCount``).
- :func:`mp4_payload_sizes`: each H.264 sample less its filler-data NAL units (type 12, ITU-T
  H.264 7.3.2.7), which a bitstream parser drops.
- :func:`webm_block_sizes`: each track's frame sizes from its SimpleBlock and Block elements
  (Matroska, RFC 9559 10), headers excluded.

Every function raises ValueError for a file whose structure it cannot walk.
"""

import struct
from pathlib import Path

_MP4_CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl"}
_FILLER_NAL = 12
_SEGMENT, _CLUSTER, _TRACKS, _TRACK_ENTRY = 0x18538067, 0x1F43B675, 0x1654AE6B, 0xAE
_TRACK_NUMBER, _TRACK_TYPE, _SIMPLE_BLOCK, _BLOCK_GROUP, _BLOCK = 0xD7, 0x83, 0xA3, 0xA0, 0xA1
_WEBM_TRACK_TYPES = {1: "video", 2: "audio"}  # RFC 9559 5.1.4.1.3
_MP4_HANDLERS = {b"vide": "video", b"soun": "audio"}


def stripped_size(path: Path) -> int:
    """The size in bytes of the file at ``path`` less its trailing run of zero bytes."""
    data = Path(path).read_bytes()
    return len(data.rstrip(b"\0"))


def mp4_top_level_boxes(path: Path) -> list[tuple[str, int]]:
    """``(type, size in bytes)`` of each top-level box of the MP4 at ``path``, in file order."""
    data = Path(path).read_bytes()
    offset, boxes = 0, []
    while offset < len(data):
        size, kind = struct.unpack(">I4s", data[offset : offset + 8])
        if size == 1:
            size = struct.unpack(">Q", data[offset + 8 : offset + 16])[0]
        if size < 8 or offset + size > len(data):
            raise ValueError(f"{path}: not an MP4 box structure at byte {offset}")
        boxes.append((kind.decode("latin-1"), size))
        offset += size
    return boxes


def mp4_sample_sizes(path: Path) -> dict[str, list[int]]:
    """``{"video": [bytes of each sample], "audio": [...]}`` from the MP4's ``stsz`` boxes."""
    return {kind: table.sizes for kind, table in _mp4_tracks(Path(path)).items()}


def mp4_payload_sizes(path: Path) -> list[int]:
    """The bytes of each H.264 video sample of the MP4 at ``path``, filler NAL units excluded
    (their length prefixes too): what a parser that drops filler data counts."""
    path = Path(path)
    table = _mp4_tracks(path)["video"]
    if table.nal_length_size is None:
        raise ValueError(f"{path}: the video track is not H.264 (no avcC box)")
    data = path.read_bytes()
    width, sizes = table.nal_length_size, []
    for offset, size in zip(table.offsets(), table.sizes, strict=True):
        sample, at, kept = data[offset : offset + size], 0, 0
        while at < size:
            length = int.from_bytes(sample[at : at + width], "big")
            if at + width + length > size or length == 0:
                raise ValueError(f"{path}: a NAL unit at byte {offset + at} runs past its sample")
            if sample[at + width] & 0x1F != _FILLER_NAL:
                kept += width + length
            at += width + length
        sizes.append(kept)
    return sizes


def webm_block_sizes(path: Path) -> dict[str, list[int]]:
    """``{"video": [bytes of each frame], "audio": [...]}``: each SimpleBlock's or Block's data
    less its header (track number, timestamp, flags), by the track's type."""
    data = Path(path).read_bytes()
    kinds: dict[int, str] = {}
    sizes: dict[int, list[int]] = {}
    for element_id, start, end in _ebml_walk(data, 0, len(data)):
        if element_id == _TRACK_ENTRY:
            fields = {i: data[s:e] for i, s, e in _ebml_walk(data, start, end)}
            number = int.from_bytes(fields[_TRACK_NUMBER], "big")
            kinds[number] = _WEBM_TRACK_TYPES.get(int.from_bytes(fields[_TRACK_TYPE], "big"), "")
        elif element_id in (_SIMPLE_BLOCK, _BLOCK):
            number, width = _vint(data, start)
            sizes.setdefault(number, []).append(end - start - width - 3)  # timestamp, flags
    return {kinds.get(number, str(number)): frames for number, frames in sizes.items()}


class _Mp4Track:
    """One track's sample table: sizes, chunk offsets, samples per chunk, the avcC length size."""

    def __init__(self) -> None:
        self.sizes: list[int] = []
        self.chunk_offsets: list[int] = []
        self.samples_per_chunk: list[tuple[int, int]] = []  # (first chunk, 1-based; samples)
        self.nal_length_size: int | None = None

    def offsets(self) -> list[int]:
        """The byte offset in the file of each sample, from ``stsc`` and ``stco``/``co64``."""
        runs = self.samples_per_chunk + [(len(self.chunk_offsets) + 1, 0)]
        offsets, sample = [], 0
        for (first, count), (following, _) in zip(runs, runs[1:], strict=False):
            for chunk in range(first - 1, following - 1):
                at = self.chunk_offsets[chunk]
                for _ in range(count):
                    offsets.append(at)
                    at += self.sizes[sample]
                    sample += 1
        if sample != len(self.sizes):
            raise ValueError(f"the chunk tables hold {sample} samples, stsz {len(self.sizes)}")
        return offsets


def _mp4_tracks(path: Path) -> dict[str, _Mp4Track]:
    data = path.read_bytes()
    tracks: dict[str, _Mp4Track] = {}
    for kind, start, end in _mp4_boxes(data, 0, len(data)):
        if kind == b"trak":
            handler, track = None, _Mp4Track()
            _read_track(data, start, end, track)
            for box, s, _ in _mp4_boxes_deep(data, start, end):
                if box == b"hdlr":
                    handler = _MP4_HANDLERS.get(data[s + 8 : s + 12])
            if handler:
                tracks[handler] = track
    if not tracks:
        raise ValueError(f"{path}: no video or audio track in an moov box")
    return tracks


def _read_track(data: bytes, start: int, end: int, track: _Mp4Track) -> None:
    for kind, s, e in _mp4_boxes_deep(data, start, end):
        if kind == b"stsz":
            fixed, count = struct.unpack(">II", data[s + 4 : s + 12])
            track.sizes = (
                [fixed] * count if fixed else list(struct.unpack(f">{count}I", data[s + 12 : e]))
            )
        elif kind in (b"stco", b"co64"):
            (count,) = struct.unpack(">I", data[s + 4 : s + 8])
            code = "I" if kind == b"stco" else "Q"
            width = struct.calcsize(code)
            track.chunk_offsets = list(
                struct.unpack(f">{count}{code}", data[s + 8 : s + 8 + count * width])
            )
        elif kind == b"stsc":
            (count,) = struct.unpack(">I", data[s + 4 : s + 8])
            rows = struct.unpack(f">{3 * count}I", data[s + 8 : s + 8 + 12 * count])
            track.samples_per_chunk = [(rows[i], rows[i + 1]) for i in range(0, len(rows), 3)]
        elif kind == b"stsd":
            at = data.find(b"avcC", s, e)
            if at >= 0:
                track.nal_length_size = (data[at + 8] & 0x03) + 1  # 14496-15 5.2.4.1


def _mp4_boxes_deep(data: bytes, start: int, end: int):
    """Every box under ``data[start:end]``, descending into the sample-table containers."""
    for kind, s, e in _mp4_boxes(data, start, end):
        yield kind, s, e
        if kind in _MP4_CONTAINERS:
            yield from _mp4_boxes_deep(data, s, e)


def _mp4_boxes(data: bytes, start: int, end: int):
    """``(type, data start, end)`` of each box in ``data[start:end]``; moov's children too."""
    offset = start
    while offset < end:
        if offset + 8 > end:
            raise ValueError(f"truncated: a box header at byte {offset} is cut off")
        size, kind = struct.unpack(">I4s", data[offset : offset + 8])
        header = 8
        if size == 1:
            size, header = struct.unpack(">Q", data[offset + 8 : offset + 16])[0], 16
        elif size == 0:
            size = end - offset
        if size < header or offset + size > end:
            raise ValueError(f"not an MP4 box structure at byte {offset}")
        yield kind, offset + header, offset + size
        if kind == b"moov" and start == 0:
            yield from _mp4_boxes(data, offset + header, offset + size)
        offset += size


# EBML (RFC 8794): master elements whose children hold the blocks and the track entries.
_EBML_MASTERS = {_SEGMENT, _CLUSTER, _TRACKS, _BLOCK_GROUP}


def _ebml_walk(data: bytes, start: int, end: int):
    """``(id, data start, data end)`` of each element, descending into the masters above."""
    offset = start
    while offset < end:
        element_id, id_width = _vint(data, offset, keep_marker=True)
        size, size_width = _vint(data, offset + id_width)
        at = offset + id_width + size_width
        if size == 2 ** (7 * size_width) - 1:  # unknown size: to the end of the parent
            size = end - at
        if at + size > end:
            raise ValueError(f"truncated: the element at byte {offset} runs past its parent")
        yield element_id, at, at + size
        if element_id in _EBML_MASTERS:
            yield from _ebml_walk(data, at, at + size)
        offset = at + size


def _vint(data: bytes, offset: int, *, keep_marker: bool = False) -> tuple[int, int]:
    if offset >= len(data):
        raise ValueError(f"truncated: an element at byte {offset} is cut off")
    width = 9 - data[offset].bit_length()
    if width > 8 or offset + width > len(data):
        raise ValueError(f"not an EBML structure at byte {offset}")
    value = int.from_bytes(data[offset : offset + width], "big")
    return (value if keep_marker else value & ~(1 << (7 * width))), width
