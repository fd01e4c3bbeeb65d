"""HTTP Range requests (RFC 9110, single byte ranges) for serving media files, from a folder or
from S3-compatible object storage.

Chromium seeks in video with ``Range: bytes=START-`` requests and expects 206 answers.
"""

import functools
import logging
import os
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

RANGE_PATTERN = re.compile(r"^bytes=(\d*)-(\d*)$")
# Positions of more digits than this exceed any file (10**18 bytes is an exabyte); they are not
# converted (``int()`` refuses strings of over 4,300 digits) but taken as "past the end".
MAX_DIGITS = 18
CHUNK_BYTES = 64 * 1024

log = logging.getLogger("evaluation.media")


class UnsatisfiableRange(ValueError):
    """A Range header that selects no byte of the file (answer 416)."""


class StorageUnavailable(Exception):
    """The media storage did not answer (an object store that is down or unreachable: 503)."""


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
    start, end = (_position(text) for text in match.groups())
    if start is None:  # the last N bytes
        if end == 0 or size == 0:
            raise UnsatisfiableRange(header)
        return max(size - end, 0), size - 1
    last = size - 1 if end is None else min(end, size - 1)
    if start >= size or (end is not None and end < start):
        raise UnsatisfiableRange(header)
    return start, last


def _position(digits: str) -> int | None:
    """A byte position, None when absent; too many digits read as a position past any file."""
    if not digits:
        return None
    significant = digits.lstrip("0") or "0"
    return 10**MAX_DIGITS if len(significant) > MAX_DIGITS else int(significant)


def read_chunks(path, first: int, last: int, chunk_size: int = CHUNK_BYTES):
    """Yield the bytes ``first..last`` (inclusive) of the file at ``path``, in chunks."""
    yield from _handle_range(open(path, "rb"), first, last, chunk_size)  # opened when iterated


@dataclass(frozen=True)
class StoredMedia:
    """A stored file's size in bytes, and ``chunks(first, last)``: its bytes ``first..last``
    (inclusive) as an iterator of chunks."""

    size: int
    chunks: Callable[[int, int], Iterator[bytes]]


def open_stored(field_file) -> StoredMedia | None:
    """The size and a byte-range reader of a model's stored file, through its storage.

    A folder (``FileSystemStorage``) is read at its path. S3-compatible storage
    (django-storages' ``S3Storage``) costs one HEAD for the size and one ranged GET for the bytes,
    streamed as they come, never the whole object for a range. Any other storage is read through
    ``open``, ``seek`` and ``read``. None (and a log line) when the file is missing from storage;
    StorageUnavailable (logged) when the storage fails otherwise.
    """
    storage, name = field_file.storage, field_file.name
    try:
        path = storage.path(name)
    except NotImplementedError:  # not a folder
        path = None
    try:
        if path is not None:
            return StoredMedia(os.stat(path).st_size, functools.partial(read_chunks, path))
        handle = storage.open(name, "rb")
    except FileNotFoundError:
        log.error("stored file missing: %s", name)
        return None
    except Exception as error:  # boto3's errors and the like: any storage's failure but absence
        log.exception("media storage failed for %s", name)
        raise StorageUnavailable(name) from error
    remote = getattr(handle, "obj", None)  # S3File: the boto3 object, loaded by a HEAD
    if remote is not None and hasattr(remote, "get"):
        return StoredMedia(remote.content_length, functools.partial(_object_range, remote))
    return StoredMedia(handle.size, functools.partial(_handle_range, handle))


def _object_range(remote, first: int, last: int) -> Iterator[bytes]:
    """Bytes ``first..last`` of an S3 object: asked for at once (so a failure is the view's), then
    streamed in chunks."""
    body = remote.get(Range=f"bytes={first}-{last}")["Body"]

    def stream():
        try:
            yield from body.iter_chunks(CHUNK_BYTES)
        finally:
            body.close()

    return stream()


def _handle_range(handle, first: int, last: int, chunk_size: int = CHUNK_BYTES) -> Iterator[bytes]:
    """Bytes ``first..last`` of an open file, in chunks; the file is closed at the end."""
    with handle:
        handle.seek(first)
        remaining = last - first + 1
        while remaining > 0:
            chunk = handle.read(min(chunk_size, remaining))
            if not chunk:
                return
            remaining -= len(chunk)
            yield chunk
