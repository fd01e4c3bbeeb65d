"""The draw of each design's pages (each design's draw_pages and appropriateness.page_schedule):
balanced conditions and sides, matched with its own twin, every clip once, reproducible."""

from collections import Counter

import pytest

from evaluation.analysis.appropriateness import page_schedule
from evaluation.designs import DESIGNS
from evaluation.designs.base import check_pages

PHRASES = list(range(100, 112))
CONDITIONS = [1, 2, 3, 4]
TWINS = {1: 11, 2: 12, 3: 13, 4: 14}


@pytest.mark.parametrize("n_pages", [1, 3, 4, 7, 12])
@pytest.mark.parametrize("seed", range(20))
def test_each_condition_and_side_comes_as_often_as_the_pages_allow(n_pages, seed):
    pages = page_schedule(CONDITIONS, n_pages, seed)
    assert len(pages) == n_pages
    per_condition = Counter(c for c, _ in pages)
    assert (
        max(per_condition.values(), default=0) - min([per_condition.get(c, 0) for c in CONDITIONS])
        <= 1
    )
    sides = Counter(side for _, side in pages)
    assert abs(sides["left"] - sides["right"]) <= 1
    for condition in CONDITIONS:
        mine = Counter(side for c, side in pages if c == condition)
        assert abs(mine["left"] - mine["right"]) <= 1


def test_over_many_participants_every_condition_gets_the_extra_pages_alike():
    counts = Counter(c for seed in range(2000) for c, _ in page_schedule(CONDITIONS, 5, seed))
    assert all(abs(n / 2000 - 1.25) < 0.05 for n in counts.values())


@pytest.mark.parametrize("seed", range(10))
def test_an_appropriateness_page_shows_a_condition_and_its_own_twin(seed):
    pages = DESIGNS["appropriateness"].draw_pages(seed, PHRASES[:8], CONDITIONS, TWINS)
    assert [p for p, _ in pages] == PHRASES[:8]
    for _, shown in pages:
        matched = [c for c in shown if c in TWINS]
        assert len(matched) == 1 and sorted(shown) == sorted([matched[0], TWINS[matched[0]]])


@pytest.mark.parametrize("seed", range(10))
def test_a_pairwise_page_shows_two_different_compared_conditions(seed):
    pages = DESIGNS["pairwise"].draw_pages(seed, PHRASES, CONDITIONS, {})
    assert [p for p, _ in pages] == PHRASES
    assert all(len(set(shown)) == 2 and set(shown) <= set(CONDITIONS) for _, shown in pages)
    pairs = Counter(frozenset(shown) for _, shown in pages)
    assert set(pairs.values()) == {2}  # 12 pages over 6 pairs


def test_single_stimulus_pages_show_every_clip_of_the_phrases_once_in_a_drawn_order():
    pages = DESIGNS["acr"].draw_pages(7, PHRASES[:3], CONDITIONS, {})
    assert sorted((p, c) for p, (c,) in pages) == [(p, c) for p in PHRASES[:3] for c in CONDITIONS]
    assert pages != sorted(pages)
    assert pages == DESIGNS["acr"].draw_pages(7, PHRASES[:3], CONDITIONS, {})
    assert pages != DESIGNS["acr"].draw_pages(8, PHRASES[:3], CONDITIONS, {})


def test_a_design_without_pages_to_draw_is_refused():
    with pytest.raises(ValueError, match="mushra"):
        DESIGNS["mushra"].draw_pages(1, PHRASES, CONDITIONS, {})
    with pytest.raises(ValueError, match="mismatched twin"):
        DESIGNS["appropriateness"].draw_pages(1, PHRASES, CONDITIONS, {})


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("design", ["pairwise", "acr"])
def test_each_check_gets_a_page_of_its_own_among_the_others(seed, design):
    phrases = PHRASES[:4]
    pages = [[p * 10, p * 10 + 1] if design == "pairwise" else [p * 10] for p in phrases]
    out_phrases, out_pages, attention = check_pages(seed, phrases, pages, [7, 8], design != "acr")
    assert len(out_pages) == len(out_phrases) == 6
    assert sorted(attention.values()) == [7, 8]
    assert [p for i, p in enumerate(out_pages, 1) if str(i) not in attention] == pages
    for position, check in attention.items():
        page, phrase = out_pages[int(position) - 1], out_phrases[int(position) - 1]
        assert {"check": check} in page
        others = [c for c in page if c != {"check": check}]
        if design == "pairwise":  # one clip of the phrase whose page it borrows
            assert len(others) == 1 and others[0] // 10 == phrase
        else:
            assert others == []
    assert (out_phrases, out_pages) == check_pages(seed, phrases, pages, [7, 8], design != "acr")[
        :2
    ]


def test_more_checks_than_pages_puts_one_on_each_page_at_most():
    _, pages, attention = check_pages(3, [1, 2], [[10], [20]], [5, 6, 7], partnered=False)
    assert len(attention) == 2 and len(pages) == 4
