"""Padding media files to one byte size with each container's own filler, so size names nothing.

Still motion compresses better, so without padding the smallest clip on a survey page names its
condition to anyone who reads ``Content-Length``. Each format gets the filler its specification
defines for unused space, which every reader skips:

- **MP4** (ISO/IEC 14496-12): a top-level ``free`` box appended after the last box. Free space
  after all the media data moves no sample offset (8.1.2), and the ``moov`` box stays where
  faststart put it. A box over 2^32 - 1 bytes takes the 64-bit ``largesize`` form (4.2).
- **WebM** (Matroska, RFC 9559, on EBML, RFC 8794): a ``Void`` element (ID 0xEC) appended at the
  end of the Segment, whose size field is rewritten in place to take it in; Segment positions
  (SeekHead, Cues) count from the start of the Segment's data, so nothing else moves. An
  unknown-sized Segment takes the Void without a rewrite (as a child of its last element if that
  is unknown-sized too: RFC 8794 11.3 allows Void at any level). Where the size field is
  too short for the new size the Void stays after the Segment, at root level, which RFC 8794
  (section 3, "Root Element") allows for Void elements alone.
- **PNG** (PNG 1.2, sections 3.2-3.3): ``paDd`` chunks just before ``IEND``. The name's letter
  cases make it ancillary (decoders ignore it), private, valid (reserved bit clear) and safe to
  copy.

The MP4 and WebM filler is random bytes, not zeros: a trailing run of zeros is stripped by
anyone who looks at the file's end, which gave back the encoded size. Random filler is still
found by walking the boxes or elements (the ``free`` box and the ``Void`` say their own size), so
the padding hides only the size on the wire; what else a reader learns is measured in
``docs/viewing.md`` ("What the blinding hides, and what it does not"). PNG padding stays zeros
(its CRC is worked out as it is written; a rest poster is one picture for every clip anyway).

Every rewrite goes to a temporary sibling that replaces the file only once it is complete.
"""

import os
import shutil
import struct
import tempfile
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

# The smallest padding each format can hold, in bytes: an MP4 box header (size + type), a Void
# with a one-byte size and no data, a PNG chunk with no data (length + type + CRC).
MINIMUM_GAP = {".mp4": 8, ".webm": 2, ".png": 12}

_BLOCK = 1 << 20  # bytes copied or written per call
_EBML_ID, _SEGMENT_ID, _VOID_ID = 0x1A45DFA3, 0x18538067, 0xEC
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHUNK_MAX = 2**31 - 1  # the largest chunk data length PNG allows (3.2)
_PNG_PADDING = b"paDd"
_MP4_COMPACT_MAX = 2**32 - 1  # the largest box a 32-bit size field holds; larger takes largesize


@dataclass(frozen=True)
class _Layout:
    """Where a file's padding goes, found by walking its top-level structure."""

    insert_at: int  # byte offset of the padding; what follows it moves after the padding
    segment_size: tuple[int, int, int] | None = None  # WebM: (offset, width, value) of its size


def pad_to(path: Path, size: int) -> None:
    """Grow the file at ``path`` to exactly ``size`` bytes with its container's own padding.

    The format comes from the suffix (.mp4, .webm, .png). A file of ``size`` bytes is left as it
    is. Raises ValueError, leaving the file untouched, for an unknown suffix, a file larger than
    ``size``, a gap shorter than the format's smallest padding (``MINIMUM_GAP``), or a file whose
    structure cannot be walked (truncated, not of that format).
    """
    path = Path(path)
    layout, current = _inspect(path)
    gap = size - current
    if gap < 0:
        raise ValueError(f"{path}: the file is {current} bytes, larger than the target {size}")
    minimum = MINIMUM_GAP[path.suffix.lower()]
    if 0 < gap < minimum:
        raise ValueError(
            f"{path}: a gap of {gap} bytes cannot be filled; "
            f"{path.suffix.lower()} padding takes at least {minimum} bytes"
        )
    if gap:
        _rewrite(path, layout, gap, size)


def check(path: Path) -> int:
    """The size in bytes of the file at ``path`` once its structure has been walked.

    Raises ValueError, as ``pad_to`` would, when the file could not be padded: an unknown
    suffix, or a structure that is truncated or not of the suffix's format.
    """
    return _inspect(Path(path))[1]


def common_size(sizes: Iterable[int], minimum_gap: int) -> int:
    """The smallest size >= every one of ``sizes`` that each can be padded to exactly.

    A file is either already that size or short of it by at least ``minimum_gap`` bytes, so files
    of equal size stay as they are. 0 for no sizes.
    """
    sizes = set(sizes)
    target = max(sizes, default=0)
    while any(0 < target - size < minimum_gap for size in sizes):
        target += 1
    return target


def equalise_sizes(paths: Sequence[Path]) -> int:
    """Pad the files at ``paths``, all of one format, to one size (``common_size``); return it.

    Every file is walked before any is changed, so a ValueError (mixed or unknown formats, a
    file that cannot be read) leaves them all untouched.
    """
    paths = [Path(path) for path in paths]
    suffixes = {path.suffix.lower() for path in paths}
    if len(suffixes) > 1:
        raise ValueError(f"files of one format only, got {', '.join(sorted(suffixes))}")
    inspected = [_inspect(path) for path in paths]
    if not paths:
        return 0
    target = common_size([size for _, size in inspected], MINIMUM_GAP[suffixes.pop()])
    for path, (layout, size) in zip(paths, inspected, strict=True):
        if size < target:
            _rewrite(path, layout, target - size, target)
    return target


def _inspect(path: Path) -> tuple[_Layout, int]:
    walkers = {".mp4": _mp4_layout, ".webm": _webm_layout, ".png": _png_layout}
    walker = walkers.get(path.suffix.lower())
    if walker is None:
        raise ValueError(
            f"{path}: cannot pad a {path.suffix or 'suffix-less'} file (.mp4, .webm, .png)"
        )
    size = path.stat().st_size
    with open(path, "rb") as handle:
        try:
            return walker(handle, size), size
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None


def _rewrite(path: Path, layout: _Layout, gap: int, size: int) -> None:
    """Write ``path`` with ``gap`` bytes of padding at ``layout.insert_at``, then swap it in."""
    pieces = {".mp4": _free_box, ".webm": _void, ".png": _png_chunks}[path.suffix.lower()](gap)
    patch = _segment_size_patch(layout, gap)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with open(path, "rb") as source, os.fdopen(handle, "wb") as out:
            _copy(source, out, layout.insert_at)
            for piece in pieces:
                if isinstance(piece, _Noise):
                    _write_noise(out, piece.count)
                elif isinstance(piece, int):
                    _write_zeros(out, piece)
                else:
                    out.write(piece)
            shutil.copyfileobj(source, out, _BLOCK)
            if patch is not None:
                out.seek(patch[0])
                out.write(patch[1])
            out.flush()
            os.fsync(out.fileno())
        written = os.path.getsize(temporary)
        if written != size:  # a bug here must never reach a participant
            raise RuntimeError(f"{path}: padding wrote {written} bytes, expected {size}")
        shutil.copymode(path, temporary)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _copy(source, out, count: int) -> None:
    while count:
        block = source.read(min(count, _BLOCK))
        if not block:
            raise ValueError("the file shrank while it was being padded")
        out.write(block)
        count -= len(block)


@dataclass(frozen=True)
class _Noise:
    """``count`` random bytes of filler, in a list of padding pieces (an int is that many zeros)."""

    count: int


def _write_noise(out, count: int) -> None:
    while count:
        out.write(os.urandom(min(count, _BLOCK)))
        count -= min(count, _BLOCK)


def _write_zeros(out, count: int) -> None:
    zeros = bytes(min(count, _BLOCK))
    while count:
        out.write(zeros[: min(count, _BLOCK)])
        count -= min(count, _BLOCK)


# MP4: boxes of (32-bit size, 4-byte type[, 64-bit largesize]), ISO/IEC 14496-12 section 4.2.


def _mp4_layout(handle, file_size: int) -> _Layout:
    offset, types = 0, set()
    while offset < file_size:
        handle.seek(offset)
        header = handle.read(16)
        if len(header) < 8:
            raise ValueError(f"truncated: a box header at byte {offset} is cut off")
        size, kind = struct.unpack(">I4s", header[:8])
        if offset == 0 and kind != b"ftyp":  # 14496-12 4.3: before any variable-size box
            raise ValueError("not an MP4 file: it does not start with an ftyp box")
        header_size = 8
        if size == 1:
            if len(header) < 16:
                raise ValueError(f"truncated: a box header at byte {offset} is cut off")
            size, header_size = struct.unpack(">Q", header[8:16])[0], 16
        elif size == 0:
            raise ValueError(
                f"the {kind!r} box at byte {offset} has size 0 (to the end of the file), "
                "so nothing can follow it"
            )
        if size < header_size:
            raise ValueError(f"not an MP4 file: a box at byte {offset} declares {size} bytes")
        if offset + size > file_size:
            raise ValueError(
                f"truncated: the {kind!r} box at byte {offset} needs {size} bytes, "
                f"the file ends {file_size - offset} bytes after its start"
            )
        types.add(kind)
        offset += size
    if b"moov" not in types:
        raise ValueError("not an MP4 file: no moov box")
    return _Layout(insert_at=file_size)


def _free_box(gap: int) -> list:
    if gap <= _MP4_COMPACT_MAX:
        return [struct.pack(">I4s", gap, b"free"), _Noise(gap - 8)]
    return [struct.pack(">I4sQ", 1, b"free", gap), _Noise(gap - 16)]


# WebM: EBML elements of (ID, data size, data), both as variable-size integers, RFC 8794 sections
# 4-6. A size with every data bit set means "unknown".


def _webm_layout(handle, file_size: int) -> _Layout:
    header_id, header_size, offset = _ebml_element(handle, 0, file_size)
    if header_id != _EBML_ID:
        raise ValueError("not a WebM file: it does not start with an EBML header")
    if header_size is None or offset + header_size > file_size:
        raise ValueError("truncated, or not a WebM file: the EBML header is cut off or unsized")
    segment_at = offset + header_size
    segment_id, segment_size, data_at = _ebml_element(handle, segment_at, file_size)
    if segment_id != _SEGMENT_ID:
        raise ValueError(f"not a WebM file: no Segment after the EBML header (byte {segment_at})")
    end = file_size if segment_size is None else data_at + segment_size
    if end > file_size:
        raise ValueError(
            f"truncated: the Segment needs {segment_size} bytes, "
            f"the file holds {file_size - data_at}"
        )
    if end < file_size:
        raise ValueError(f"{file_size - end} bytes follow the Segment; expected one EBML document")
    offset = data_at
    while offset < end:  # the Segment's children must tile it
        _, size, child_data_at = _ebml_element(handle, offset, end)
        if size is None:  # an unknown-sized Cluster runs to the end
            break
        if child_data_at + size > end:
            raise ValueError(f"truncated: the element at byte {offset} runs past the Segment")
        offset = child_data_at + size
    if segment_size is None:
        return _Layout(insert_at=file_size)
    width = data_at - segment_at - 4
    return _Layout(insert_at=file_size, segment_size=(segment_at + 4, width, segment_size))


def _ebml_element(handle, offset: int, end: int) -> tuple[int, int | None, int]:
    """``(id, data size or None when unknown, offset of the data)`` of the element at ``offset``."""
    element_id, id_width = _vint(handle, offset, end, keep_marker=True)
    size, size_width = _vint(handle, offset + id_width, end, keep_marker=False)
    unknown = size == 2 ** (7 * size_width) - 1
    return element_id, None if unknown else size, offset + id_width + size_width


def _vint(handle, offset: int, end: int, *, keep_marker: bool) -> tuple[int, int]:
    handle.seek(offset)
    first = handle.read(1)
    if not first or offset >= end:
        raise ValueError(f"truncated: an element at byte {offset} is cut off")
    width = 9 - first[0].bit_length()
    if width > 8:
        raise ValueError(f"not a WebM file: bad variable-size integer at byte {offset}")
    rest = handle.read(width - 1)
    if len(rest) < width - 1 or offset + width > end:
        raise ValueError(f"truncated: an element at byte {offset} is cut off")
    value = int.from_bytes(first + rest, "big")
    return (value if keep_marker else value & ~(1 << (7 * width))), width


def _ebml_size(value: int, width: int) -> bytes:
    """``value`` as an EBML data size of ``width`` bytes (longer than needed is allowed, 6.1)."""
    return ((1 << (7 * width)) | value).to_bytes(width, "big")


def _void(gap: int) -> list:
    """A Void element of exactly ``gap`` bytes: ID, the narrowest size that fits, random bytes."""
    for width in range(1, 9):
        data_size = gap - 1 - width
        if 0 <= data_size < 2 ** (7 * width) - 1:  # all ones would mean "unknown"
            return [bytes([_VOID_ID]) + _ebml_size(data_size, width), _Noise(data_size)]
    raise ValueError(f"a Void element cannot be {gap} bytes long")


def _segment_size_patch(layout: _Layout, gap: int) -> tuple[int, bytes] | None:
    """The rewritten Segment size that takes the Void in, or None to leave the Segment as is."""
    if layout.segment_size is None:
        return None
    offset, width, value = layout.segment_size
    if value + gap >= 2 ** (7 * width) - 1:  # too wide for the field: the Void stays at root
        return None
    return offset, _ebml_size(value + gap, width)


# PNG: a signature, then chunks of (length, type, data, CRC of type + data), IHDR first and IEND
# last (PNG 1.2 sections 3.1-3.4).


def _png_layout(handle, file_size: int) -> _Layout:
    if handle.read(8) != _PNG_SIGNATURE:
        raise ValueError("not a PNG file: no PNG signature")
    offset = 8
    while True:
        handle.seek(offset)
        header = handle.read(8)
        if len(header) < 8:
            raise ValueError(f"truncated: no IEND chunk (the file ends at byte {file_size})")
        length, kind = struct.unpack(">I4s", header)
        if offset == 8 and kind != b"IHDR":
            raise ValueError("not a PNG file: the first chunk is not IHDR")
        if length > _PNG_CHUNK_MAX:
            raise ValueError(f"not a PNG file: the chunk at byte {offset} declares {length} bytes")
        end = offset + 12 + length
        if end > file_size:
            raise ValueError(f"truncated: the {kind!r} chunk at byte {offset} is cut off")
        if kind == b"IEND":
            if end != file_size:
                raise ValueError(f"{file_size - end} bytes follow the IEND chunk")
            return _Layout(insert_at=offset)
        offset = end


def _png_chunks(gap: int, largest: int = _PNG_CHUNK_MAX) -> list:
    """``paDd`` chunks of exactly ``gap`` bytes in all, as few as chunks of ``largest`` allow."""
    count = -(-gap // (largest + 12))
    data_total = gap - 12 * count
    pieces = []
    for i in range(count):
        length = data_total // count + (1 if i < data_total % count else 0)
        crc = zlib.crc32(_PNG_PADDING)
        for start in range(0, length, _BLOCK):
            crc = zlib.crc32(bytes(min(_BLOCK, length - start)), crc)
        pieces += [struct.pack(">I", length) + _PNG_PADDING, length, struct.pack(">I", crc)]
    return pieces
