"""Randomisation of what a participant sees, and the opaque codes they carry.

Plain functions over plain data; everything is reproducible from a participant's stored seed, so a
reload shows the same phrase order and the same clip order on every page.
"""

import random
import secrets
import string
from collections.abc import Sequence

# Letters and digits a participant can copy without confusing 0/O or 1/I/L.
CODE_ALPHABET = "".join(c for c in string.ascii_uppercase + string.digits if c not in "0O1IL")


def new_token(nbytes: int = 16) -> str:
    """A URL-safe random token (``nbytes`` random bytes) for anything a browser sees.

    It starts with a letter or digit: a leading ``-`` reads as an option on a command line and
    as a formula in a spreadsheet (the exports would have to quote it, and a join on the code
    would then fail).
    """
    while True:
        token = secrets.token_urlsafe(nbytes)
        if token[0].isalnum():
            return token


def new_seed() -> int:
    """A random seed for a participant's orders (fits a signed 64-bit database column)."""
    return secrets.randbits(62)


def completion_code(length: int = 8) -> str:
    """A random completion code of ``length`` unambiguous upper-case letters and digits."""
    if length < 4:
        raise ValueError(f"a completion code needs at least 4 characters, got length={length}")
    return "".join(secrets.choice(CODE_ALPHABET) for _ in range(length))


def letters(count: int) -> list[str]:
    """Clip labels ``A, B, C, ...`` for ``count`` clips (1 to 26)."""
    if not 1 <= count <= 26:
        raise ValueError(f"a page shows 1 to 26 clips, got {count}")
    return list(string.ascii_uppercase[:count])


def phrase_order(seed: int, phrase_ids: Sequence[int], count: int) -> list[int]:
    """``count`` of ``phrase_ids`` in an order drawn from ``seed`` (a random subset if fewer).

    ``phrase_ids`` is sorted first, so the result depends only on the seed and the set of ids.
    Raises ValueError when ``count`` is not between 1 and ``len(phrase_ids)``.
    """
    if not 1 <= count <= len(phrase_ids):
        raise ValueError(f"count must be between 1 and {len(phrase_ids)} phrases, got {count}")
    return random.Random(seed).sample(sorted(phrase_ids), count)


def clip_order(seed: int, position: int, count: int) -> list[int]:
    """A permutation of ``range(count)`` for page ``position`` (1-based) of one participant.

    Each page gets its own draw from ``(seed, position)``; the same pair gives the same order.
    """
    if position < 1:
        raise ValueError(f"page position is 1-based, got {position}")
    order = list(range(count))
    random.Random(f"{seed}:{position}").shuffle(order)
    return order
