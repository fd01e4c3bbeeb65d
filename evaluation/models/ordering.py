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


def checks_placed(check_count: int, page_count: int) -> int:
    """How many of ``check_count`` attention checks a participant with ``page_count`` pages meets:
    one a page (MUSHRA) or a page of its own after one of those pages (the other designs), so as
    many as there are pages at most. Enrolment (:func:`attention_pages`, :func:`check_pages`) and
    the count the consent page promises (:func:`evaluation.models.workload.workload`) both ask
    this."""
    return min(check_count, page_count)


def attention_pages(seed: int, page_count: int, check_ids: Sequence[int]) -> dict[str, int]:
    """Where a participant meets the attention checks: ``{str(position): check id}``.

    Each check goes on its own page drawn from ``seed`` (as many checks as there are pages at
    most; which ones when fewer pages, drawn too). ``check_ids`` is sorted first, so the result
    depends only on the seed, the page count and the set of ids. Keys are strings (JSON's).
    """
    rng = random.Random(f"{seed}:attention")
    checks = sorted(check_ids)
    chosen = rng.sample(checks, checks_placed(len(checks), page_count))
    positions = rng.sample(range(1, page_count + 1), len(chosen))
    return {str(position): check for position, check in zip(positions, chosen, strict=True)}


def design_page_count(design: str, phrase_count: int, condition_count: int) -> int:
    """The pages :func:`design_pages` draws for ``phrase_count`` phrases and ``condition_count``
    compared conditions, before any attention check's page: one a phrase, or in ``acr`` one a
    clip of those phrases."""
    return phrase_count * condition_count if design == "acr" else phrase_count


def design_pages(
    design: str,
    seed: int,
    phrases: Sequence[int],
    conditions: Sequence[int],
    twins: dict[int, int],
    sources: dict[int, int | None] | None = None,
) -> list[tuple[int, list[int]]]:
    """The pages of a participant in a design other than MUSHRA: ``(phrase, condition ids in
    the order shown)`` per page, drawn from ``seed`` (docs/designs.md says how each is drawn).

    ``phrases`` are the participant's phrases in their drawn order, ``conditions`` the compared
    ones, ``twins`` ``{condition: its mismatched twin}`` (speech appropriateness), ``sources``
    ``{phrase: its mismatch source}`` when the twins show another phrase's motion (None: from
    outside the phrases), so that no participant sees one motion twice.

    - ``pairwise``: a page per phrase, two conditions left and right, by
      :func:`evaluation.analysis.pairwise.pair_schedule` (balanced pairs and sides);
    - ``appropriateness``: a page per phrase, one condition's matched clip and its mismatched
      twin's, by :func:`evaluation.analysis.appropriateness.page_schedule`, never one
      condition on a phrase and on its mismatch source (:func:`~evaluation.analysis.
      appropriateness.motion_conflicts`);
    - ``acr``: a page per clip of the phrases (each compared condition on each phrase), in one
      random order.
    """
    from evaluation.analysis import appropriateness, pairwise

    rng_seed = random.Random(f"{seed}:design").randrange(2**32)
    if design == "pairwise":
        pairs = pairwise.pair_schedule(sorted(conditions), len(phrases), rng_seed)
        return [
            (phrase, [left, right]) for phrase, (left, right) in zip(phrases, pairs, strict=False)
        ]
    if design == "appropriateness":
        matched = sorted(c for c in conditions if c in twins)
        if not matched:
            raise ValueError("speech appropriateness needs a condition with a mismatched twin")
        conflicts = appropriateness.motion_conflicts(phrases, sources) if sources else []
        pages = appropriateness.page_schedule(matched, len(phrases), rng_seed, conflicts)
        return [
            (phrase, [c, twins[c]] if side == "left" else [twins[c], c])
            for phrase, (c, side) in zip(phrases, pages, strict=False)
        ]
    if design == "acr":
        pages = [(phrase, [c]) for phrase in phrases for c in sorted(conditions)]
        random.Random(f"{seed}:acr").shuffle(pages)
        return pages
    raise ValueError(f"no pages to draw for design {design!r}")


def check_pages(
    design: str, seed: int, phrases: list[int], pages: list[list], check_ids: Sequence[int]
) -> tuple[list[int], list[list], dict[str, int]]:
    """``phrases`` and ``pages`` (stimulus pks per page, from :func:`design_pages`) with a page
    of its own for each attention check (as many as there are pages at most), put at positions
    drawn from ``seed``; and ``{str(position): check id}`` of those pages.

    A check page belongs to a page drawn among the others (its phrase, so the check's clip is
    that phrase's padded copy): on a pair page, the check's clip ``{"check": id}`` and one of that
    page's clips, sides drawn; on a single-stimulus page, the check's clip alone."""
    rng = random.Random(f"{seed}:checks")
    chosen = rng.sample(sorted(check_ids), checks_placed(len(check_ids), len(pages)))
    hosts = rng.sample(range(len(pages)), len(chosen))
    phrases, pages = list(phrases), [list(page) for page in pages]
    inserted = []
    for check, host in zip(chosen, hosts, strict=True):
        clips = [{"check": check}]
        if design != "acr":
            clips.append(rng.choice(pages[host]))
            rng.shuffle(clips)
        inserted.append((phrases[host], clips))
    for phrase, clips in inserted:
        position = rng.randrange(len(pages) + 1)
        phrases.insert(position, phrase)
        pages.insert(position, clips)
    attention = {
        str(i): page[j]["check"]
        for i, page in enumerate(pages, start=1)
        for j in range(len(page))
        if isinstance(page[j], dict)
    }
    return phrases, pages, attention
