"""The rule over the server's record of a page (evaluation.models.viewing), without the database."""

import pytest

from evaluation.models.viewing import TOLERANCE_S, Clip, Event, Page, refusals, tolerance_s


def watched(letter="A", duration_s=1.0, seq=1, client_s=10.0, length_s=1.05, arrived_s=30.0,
            covered_s=None, slider=60) -> Clip:  # fmt: skip
    """A clip whose play ``seq`` (start) / ``seq + 1`` (end) the browser measured ``length_s``;
    its end arrived ``arrived_s`` after the page was shown."""
    start = Event(seq, arrived_s - length_s, client_s)
    covered = duration_s if covered_s is None else covered_s
    end = Event(seq + 1, arrived_s, client_s + length_s, covered)
    return Clip(letter, duration_s, {1: start}, {1: end}, slider, seq + 2 if slider else 0)


def page_of(*clips, seconds_shown=60.0) -> Page:
    return Page(tuple(clips), seconds_shown)


def rules(page, scores):
    return [refusal.rule for refusal in refusals(page, scores)]


@pytest.mark.parametrize(
    "duration_s, expected", [(1.0, TOLERANCE_S), (5.0, 0.2), (6.0, 0.24), (9.0, 0.36)]
)
def test_the_tolerance_is_a_fifth_of_a_second_or_4_percent_whichever_is_larger(
    duration_s, expected
):
    assert tolerance_s(duration_s) == pytest.approx(expected)


@pytest.mark.parametrize(
    "length_s, viewed", [(1.0, True), (0.81, True), (0.79, False), (0.1, False), (-1.0, False)]
)
def test_a_play_counts_when_the_browser_measured_the_clip_within_the_tolerance(length_s, viewed):
    assert page_of(watched(length_s=length_s)).viewed() == {"A": viewed}


@pytest.mark.parametrize("covered_s, viewed", [(1.0, True), (0.85, True), (0.5, False)])
def test_a_play_counts_only_when_its_played_ranges_cover_the_clip(covered_s, viewed):
    assert page_of(watched(covered_s=covered_s)).viewed() == {"A": viewed}


def test_a_start_without_an_end_or_an_end_without_a_start_is_no_viewing():
    start, end = Event(1, 1.0, 10.0), Event(2, 5.0, 11.1, 1.0)
    for clip in (Clip("A", 1.0, starts={1: start}), Clip("A", 1.0, ends={1: end}),
                 Clip("A", 1.0, starts={1: start}, ends={2: end})):  # fmt: skip
        assert page_of(clip).viewed() == {"A": False}


def test_a_report_without_the_browsers_time_is_no_viewing():
    clip = Clip("A", 1.0, {1: Event(1, 1.0, None)}, {1: Event(2, 5.0, None, 1.0)})
    assert page_of(clip).viewed() == {"A": False}


@pytest.mark.parametrize("delay_s", [0.0, 0.5, 2.0, 60.0])
def test_delay_never_refuses_an_honest_page(delay_s):
    """Four 1 s clips played one after another from 2 s after the page was shown; every end
    report arrives ``delay_s`` late (or, with the start reports, in any order)."""
    clips = [
        watched(x, seq=1 + 3 * i, length_s=1.02, arrived_s=2.0 + 1.02 * (i + 1) + delay_s)
        for i, x in enumerate("ABCD")
    ]
    assert rules(page_of(*clips), {x: 60 for x in "ABCD"}) == []


def test_a_page_reported_at_once_is_refused_clip_by_clip_after_the_first():
    """A script posts four whole accounts 1.5 s after the page was shown: one 1 s clip fits in
    that time, the other three do not."""
    clips = [watched(x, seq=1 + 3 * i, arrived_s=1.5) for i, x in enumerate("ABCD")]
    assert rules(page_of(*clips), {x: 60 for x in "ABCD"}) == ["too_soon"] * 3
    (message, *_) = [r.message for r in refusals(page_of(*clips), {x: 60 for x in "ABCD"})]
    assert message.startswith("Clip B: the server received the end of its play sooner")


def test_the_bound_follows_the_browsers_order_not_the_arrival_order():
    """B's end was sent after A's (seq) but arrived first: each is judged in the browser's order."""
    a = watched("A", 2.0, seq=1, length_s=2.0, arrived_s=4.5)
    b = watched("B", 2.0, seq=4, length_s=2.0, arrived_s=4.2)
    assert page_of(a, b).viewed() == {"A": True, "B": True}
    early = watched("B", 2.0, seq=4, length_s=2.0, arrived_s=3.0)  # 4 s of clips by 3 s: no
    assert page_of(a, early).viewed() == {"A": True, "B": False}


def test_a_later_whole_play_counts_when_the_first_came_too_soon():
    clip = watched("A", seq=1, arrived_s=0.3)  # reported at once ...
    again = Event(3, 9.0, 20.0), Event(4, 10.0, 21.0, 1.0)  # ... then played properly
    clip = Clip("A", 1.0, {**clip.starts, 2: again[0]}, {**clip.ends, 2: again[1]}, 60, 5)
    assert page_of(clip).viewed() == {"A": True}


def test_plays_and_seconds_come_from_the_browsers_account():
    starts = {1: Event(1, 1.0, 1.0), 2: Event(3, 3.0, 3.0), 3: Event(5, 6.0, 6.0)}
    ends = {1: Event(2, 2.2, 2.2, 1.0), 3: Event(6, 7.5, 7.5, 1.0)}
    clip = Clip("A", 1.0, starts, ends)
    assert clip.play_count == 3 and clip.last_play == 3
    assert clip.seconds_played == pytest.approx(1.2 + 1.5)
    assert Clip("B", 1.0).last_play == 0 and Clip("B", 1.0).seconds_played == 0
    assert page_of(clip).last_seq == 6


def test_an_honest_page_counts():
    page = page_of(watched("A", slider=10), watched("B", seq=4, arrived_s=40, slider=90))
    assert refusals(page, {"A": 10, "B": 90}) == []


def test_a_page_with_nothing_recorded_is_refused_clip_by_clip():
    page = page_of(Clip("A", 1.0), Clip("B", 1.0), seconds_shown=0.0)
    assert [r.message for r in refusals(page, {"A": 50, "B": 50})] == [
        f"Clip {x}: the server has no record of this clip being played to its end. Please play "
        "it to its end (again, if you already did: a report may not have reached the server), "
        "then submit."
        for x in "AB"
    ]


def test_a_sped_up_play_and_a_skipped_one_are_told_apart():
    fast = watched("A", 6.0, length_s=3.0)
    skipped = watched("B", 6.0, seq=4, length_s=6.0, covered_s=2.0, arrived_s=50)
    refused = refusals(page_of(fast, skipped), {"A": 60, "B": 60})
    assert [r.rule for r in refused] == ["play_short", "play_skipped"]
    assert "measured its play as 3.0 s of a 6.0 s clip" in refused[0].message


def test_a_slider_never_set_is_refused_even_at_its_start_value():
    (refusal,) = refusals(page_of(watched("A", slider=None)), {"A": 50})
    assert refusal.rule == "not_rated"
    assert refusal.message.startswith("Clip A: please rate it: move its slider, or press its Keep")


def test_a_score_older_than_the_servers_slider_is_refused_and_says_which_is_newer():
    (refusal,) = refusals(page_of(watched("A", slider=30)), {"A": 31})
    assert refusal.rule == "newer_rating"
    assert "a newer rating (30) was set for this clip than the one sent (31)" in refusal.message
