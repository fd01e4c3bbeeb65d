"""evaluation.analysis.plots returns valid SVG that carries its "computed over" caption; no database."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from evaluation.analysis import plots
from evaluation.analysis.ratings import sample_caption
from tests.evaluation.simulated_ratings import simulate

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def ratings():
    return simulate(seed=4, participants=8, phrases=3)


def svg_text(svg: str) -> str:
    """All text of an SVG document, whitespace collapsed (wrapped lines joined)."""
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg"
    return " ".join(" ".join(root.itertext()).split())


def figures(ratings, caption):
    return {
        "box": plots.condition_box_plot(ratings, caption),
        "box of means": plots.condition_box_plot(ratings, caption, over="participant_means"),
        "phrase means": plots.phrase_means_plot(ratings, caption),
        "time on page": plots.time_on_page_plot([12.5, 30.0, 41.2, 18.0, 95.0], caption),
    }


def test_every_figure_is_svg_with_its_caption(ratings):
    caption = sample_caption(ratings, note="SIMULATED ratings, not human")
    for name, svg in figures(ratings, caption).items():
        assert caption in svg_text(svg), name


def test_the_titles_say_what_is_plotted(ratings):
    found = figures(ratings, "c")
    assert "Scores per condition (ratings)" in svg_text(found["box"])
    assert "(per-participant condition means)" in svg_text(found["box of means"])
    assert "over the phrase's ratings" in svg_text(found["phrase means"])
    assert "Time on page (5 pages)" in svg_text(found["time on page"])


def test_the_box_plot_names_every_condition(ratings):
    text = svg_text(plots.condition_box_plot(ratings, "c"))
    assert all(condition in text for condition in ratings.conditions)


def test_the_same_data_give_the_same_bytes(ratings):
    assert plots.phrase_means_plot(ratings, "c") == plots.phrase_means_plot(ratings, "c")


def test_a_caption_is_text_not_mathtext_or_markup(ratings):
    caption = "costs $5 & <more> than $10"
    assert caption in svg_text(plots.condition_box_plot(ratings, caption))


def test_time_on_page_ignores_missing_values_and_takes_none():
    assert "Time on page (2 pages)" in svg_text(plots.time_on_page_plot([np.nan, 3.0, 4.0], "c"))
    assert "Time on page (0 pages)" in svg_text(plots.time_on_page_plot([], "c"))


def test_the_box_plot_refuses_an_unknown_sample(ratings):
    with pytest.raises(ValueError, match="over must be"):
        plots.condition_box_plot(ratings, "c", over="phrases")


def test_the_phrase_plot_keeps_the_phrases_in_key_order_not_the_order_first_seen():
    from evaluation.analysis.ratings import Ratings

    seen = ["phrase-10", "phrase-2", "phrase-1"]  # as the first participant's random order
    records = [
        {"participant": p, "phrase": phrase, "condition": c, "score": 50 + i}
        for p in ("a", "b")
        for i, phrase in enumerate(seen)
        for c in ("x", "y")
    ]
    text = svg_text(plots.phrase_means_plot(Ratings.from_records(records), "c"))
    at = [text.index(key + " ") for key in ("phrase-1", "phrase-2", "phrase-10")]
    assert at == sorted(at)


def test_the_pair_designs_figures_are_svg_with_their_caption_and_the_same_bytes_each_time():
    caption = "3 participants, 18 answers (6 phrases, 3 conditions); SIMULATED participants"
    nan = float("nan")
    share = [[nan, 0.75, 0.9], [0.25, nan, 0.6], [0.1, 0.4, nan]]
    counts = [[0, 8, 10], [8, 0, 5], [10, 5, 0]]
    heat_map = plots.win_matrix_plot(["a", "b", "c"], share, counts, caption)
    intervals = plots.interval_plot(
        ["a", "b", "c"], [0.8, 0.1, -0.9], [0.4, -0.3, nan], [1.2, 0.5, nan], caption,
        ylabel="strength", title="Strengths", line_at=0.0,
    )  # fmt: skip
    for svg in (heat_map, intervals):
        assert caption in svg_text(svg)
    assert "75%" in svg_text(heat_map) and "(n = 8)" in svg_text(heat_map)
    assert heat_map == plots.win_matrix_plot(["a", "b", "c"], share, counts, caption)


def test_an_interval_beside_its_estimate_is_drawn_where_it_is():
    # A percentile bootstrap interval need not hold its estimate; it is drawn, not refused.
    svg = plots.interval_plot(
        ["a", "b"], [0.5, 0.0], [0.6, -1.0], [0.9, 1.0], "caption", ylabel="strength",
        title="Strengths",
    )  # fmt: skip
    assert "Strengths" in svg_text(svg)
