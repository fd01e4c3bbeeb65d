import pytest

from evaluation.models import ordering


def test_phrase_order_is_reproducible_from_the_seed():
    ids = [5, 3, 9, 1, 7]
    assert ordering.phrase_order(42, ids, 5) == ordering.phrase_order(42, list(reversed(ids)), 5)


def test_phrase_order_is_a_permutation_or_a_subset():
    ids = list(range(10, 19))
    assert sorted(ordering.phrase_order(1, ids, 9)) == ids
    subset = ordering.phrase_order(1, ids, 4)
    assert len(set(subset)) == 4 and set(subset) <= set(ids)


def test_different_seeds_draw_different_phrase_orders():
    orders = {tuple(ordering.phrase_order(seed, range(9), 9)) for seed in range(20)}
    assert len(orders) > 15


@pytest.mark.parametrize("count", [0, 6])
def test_phrase_order_rejects_a_count_outside_the_phrases(count):
    with pytest.raises(ValueError, match="count must be between 1 and 5"):
        ordering.phrase_order(1, range(5), count)


def test_clip_order_differs_between_pages_but_not_between_reloads():
    assert ordering.clip_order(7, 3, 4) == ordering.clip_order(7, 3, 4)
    orders = {tuple(ordering.clip_order(7, page, 4)) for page in range(1, 30)}
    assert len(orders) > 5
    assert all(sorted(order) == [0, 1, 2, 3] for order in orders)


def test_clip_order_positions_are_1_based():
    with pytest.raises(ValueError, match="1-based"):
        ordering.clip_order(7, 0, 4)


def test_every_condition_lands_on_every_letter_over_many_participants():
    first_letters = {ordering.clip_order(seed, 1, 4)[0] for seed in range(200)}
    assert first_letters == {0, 1, 2, 3}


@pytest.mark.parametrize("count, expected", [(1, ["A"]), (4, ["A", "B", "C", "D"])])
def test_letters_label_clips_alphabetically(count, expected):
    assert ordering.letters(count) == expected


def test_letters_refuse_more_than_26_clips():
    with pytest.raises(ValueError, match="1 to 26"):
        ordering.letters(27)


def test_completion_codes_use_unambiguous_characters():
    codes = {ordering.completion_code() for _ in range(50)}
    assert len(codes) == 50
    assert all(len(c) == 8 and not set(c) & set("0O1IL") for c in codes)


def test_tokens_are_url_safe_and_distinct():
    tokens = {ordering.new_token() for _ in range(100)}
    assert len(tokens) == 100
    assert all(t.replace("-", "").replace("_", "").isalnum() for t in tokens)


def test_tokens_start_with_a_letter_or_digit(monkeypatch):
    """A code like '-Cb…' would be quoted by the exports' formula guard and break joins on it."""
    drawn = iter(["-leading-dash", "_leading-underscore", "Fine-token"])
    monkeypatch.setattr(ordering.secrets, "token_urlsafe", lambda nbytes: next(drawn))
    assert ordering.new_token() == "Fine-token"
