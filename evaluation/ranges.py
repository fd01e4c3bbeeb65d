"""HTTP Range requests (RFC 9110, single byte ranges) for serving media files.

Chromium seeks in video with ``Range: bytes=START-`` requests and expects 206 answers.
"""

import re

RANGE_PATTERN = re.compile(r"^bytes=(\d*)-(\d*)$")


class UnsatisfiableRange(ValueError):
    """A Range header that selects no byte of the file (answer 416)."""


def parse_range(header: str | None, size: int) -> tuple[int, int] | None:
    """``(first, last)`` byte positions (inclusive) a ``Range`` header asks for, or None for all.

    Malformed or multi-range headers are ignored (None: send the whole file, as RFC 9110 allows).
    Raises UnsatisfiableRange when the range lies outside a file of ``size`` bytes.
    """
    if not header:
        return None
    match = RANGE_PATTERN.match(header.strip())
    if not match or match.groups() == ("", ""):
        return None
    start, end = match.groups()
    if start == "":  # the last N bytes
        length = int(end)
        if length == 0 or size == 0:
            raise UnsatisfiableRange(header)
        return max(size - length, 0), size - 1
    first = int(start)
    last = min(int(end), size - 1) if end else size - 1
    if first >= size or (end and int(end) < first):
        raise UnsatisfiableRange(header)
    return first, last


def read_chunks(path, first: int, last: int, chunk_size: int = 64 * 1024):
    """Yield the bytes ``first..last`` (inclusive) of the file at ``path``, in chunks."""
    with open(path, "rb") as handle:
        handle.seek(first)
        remaining = last - first + 1
        while remaining > 0:
            chunk = handle.read(min(chunk_size, remaining))
            if not chunk:
                return
            remaining -= len(chunk)
            yield chunk
