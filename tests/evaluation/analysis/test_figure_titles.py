"""Every figure of every design's report fits its words in its figure: each line of text the SVG
holds (titles, axis labels, tick labels, the caption) lies inside the figure's width, and no
title runs into another line of text. SIMULATED participants (evaluation.analysis.simulation),
no database.

The SVG keeps text as text (``svg.fonttype = "none"``), so each line is measured here from the
SVG alone: its font size and anchor as written, its width as Matplotlib's Agg renderer measures
that string in DejaVu Sans (the font the SVG names first, and the one Matplotlib laid it out in).
"""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.font_manager import FontProperties

from evaluation.analysis import (
    acr_report,
    appropriateness_report,
    mushra_report,
    pairwise_report,
    ranking_report,
    simulation,
)
from evaluation.analysis.population import Population

SVG = "{http://www.w3.org/2000/svg}"
CONDITIONS = ["ground_truth", "rnn", "random_rnn", "encoder_decoder"]
ROLES = {"ground_truth": "reference", "rnn": "system", "random_rnn": "system",
         "encoder_decoder": "system"}  # fmt: skip
SIMULATED = Population(simulated=True)
RENDERER = RendererAgg(100, 100, 72)  # 72 dpi: one pixel is one point, the SVG's unit


def rating_rows(conditions, category: bool) -> list[dict]:
    rng = np.random.default_rng(5)
    means = simulation.condition_means([(c, ROLES[c]) for c in conditions])
    rows = []
    for person in range(6):
        for position, page in enumerate(simulation.simulate_pages(rng, means, conditions[0], 4), 1):
            for condition, score in page.scores.items():
                rows.append({
                    "participant": f"simulated-{person}", "phrase": f"phrase-{position}",
                    "condition": condition, "role": ROLES[condition], "position": position,
                    "score": simulation.category_for(score) if category else score,
                    "time_on_page_s": page.extra_s, "simulated": True,
                })  # fmt: skip
    return rows


def mushra(conditions):
    rows = rating_rows(conditions, category=False)
    settings = mushra_report.ScreeningSettings()
    return mushra_report.build_report(rows, settings, population=SIMULATED, conditions=conditions)


def acr(conditions):
    rows = rating_rows(conditions, category=True)
    return acr_report.build_acr_report(rows, conditions, population=SIMULATED)


def pairwise(conditions):
    strengths = simulation.strengths_from_means(simulation.DEFAULT_MEANS)
    strengths = {c: strengths[c] for c in conditions}
    rows = simulation.simulate_pair_answers(strengths, 8, 12, seed=2)
    return pairwise_report.build_pairwise_report(
        rows, conditions, population=SIMULATED, n_resamples=50, seed=0
    )


def appropriateness(conditions):
    preference = {c: simulation.DEFAULT_MATCHED[c] for c in conditions}
    rows = simulation.simulate_appropriateness_answers(preference, 8, 6, seed=3)
    return appropriateness_report.build_appropriateness_report(
        rows, conditions, population=SIMULATED
    )


def ranking(conditions):
    strengths = dict(zip(conditions, (1.0, 0.35, -0.1, -1.25), strict=False))
    rows = simulation.simulate_rankings(strengths, 8, 6, seed=4)
    return ranking_report.build_ranking_report(
        rows, conditions, population=SIMULATED, n_resamples=50
    )


REPORTS = {f.__name__: f for f in (mushra, acr, pairwise, appropriateness, ranking)}
# The study's four conditions, and two: the figures that grow with their conditions at their
# narrowest.
CONDITION_SETS = {"four": CONDITIONS, "two": CONDITIONS[:2]}


def text_lines(svg: str) -> tuple[float, list[dict]]:
    """The figure's width (pt) and each unrotated line of text: its words, size, and the box it
    covers horizontally (x0, x1) and vertically (y0 above the baseline, y1 below)."""
    root = ET.fromstring(svg)
    width = float(root.get("width").removesuffix("pt"))
    lines = []
    for element in root.iter(f"{SVG}text"):
        style, transform = element.get("style", ""), element.get("transform", "")
        rotated = re.search(r"rotate\((-?[\d.]+)", transform)
        if rotated and float(rotated.group(1)) != 0:
            continue  # rotated tick labels and the y label
        if element.get("x") is not None:  # one line, placed at its anchor
            x, y = float(element.get("x")), float(element.get("y"))
            anchor = re.search(r"text-anchor: (\w+)", style)
            anchor = anchor.group(1) if anchor else "start"
        else:  # a line of several, placed by its left end
            x, y = map(float, re.search(r"translate\(([-\d.]+) ([-\d.]+)\)", transform).groups())
            anchor = "start"
        words = "".join(element.itertext())
        size = float(re.search(r"font-size: ([\d.]+)px", style).group(1))
        measured, height, descent = RENDERER.get_text_width_height_descent(
            words, FontProperties(family="DejaVu Sans", size=size), ismath=False
        )
        start = {"middle": x - measured / 2, "end": x - measured}.get(anchor, x)
        lines.append({"words": words, "size": size, "x0": start, "x1": start + measured,
                      "y0": y - (height - descent), "y1": y + descent})  # fmt: skip
    return width, lines


def overlap(a: dict, b: dict) -> bool:
    return a["x0"] < b["x1"] and b["x0"] < a["x1"] and a["y0"] < b["y1"] and b["y0"] < a["y1"]


@pytest.fixture(scope="module", params=[(r, c) for r in REPORTS for c in CONDITION_SETS],
                ids=lambda p: f"{p[0]}-{p[1]}")  # fmt: skip
def figures(request):
    report, conditions = request.param
    drawn = REPORTS[report](CONDITION_SETS[conditions]).figures
    assert drawn, f"the {report} report over {conditions} conditions drew no figure"
    return drawn


def test_every_line_of_text_lies_inside_its_figure(figures):
    for figure in figures:
        width, lines = text_lines(figure.svg)
        for line in lines:
            assert 0 <= line["x0"] and line["x1"] <= width, (
                f"{figure.title!r}: {line['words']!r} spans {line['x0']:.0f}..{line['x1']:.0f} pt "
                f"of a {width:.0f} pt figure"
            )


def test_no_title_runs_into_other_text(figures):
    for figure in figures:
        _, lines = text_lines(figure.svg)
        titles = [line for line in lines if line["size"] >= 12]  # Matplotlib's title size
        assert titles, f"{figure.title!r} has no title"
        for title in titles:
            for other in lines:
                if other is not title and other not in titles:
                    assert not overlap(title, other), (
                        f"{figure.title!r}: its title {title['words']!r} runs into "
                        f"{other['words']!r}"
                    )


def test_a_title_too_long_for_its_figure_is_wrapped_not_cut():
    from evaluation.analysis import plots

    title = "A title far longer than any figure is wide, " * 3
    svg = plots.interval_plot(["a", "b"], [0.1, 0.2], [0.0, 0.1], [0.2, 0.3], "caption",
                              ylabel="score", title=title.strip())  # fmt: skip
    width, lines = text_lines(svg)
    wrapped = [line for line in lines if line["size"] >= 12]
    assert len(wrapped) > 1
    assert " ".join(line["words"] for line in wrapped) == " ".join(title.split())
    assert all(0 <= line["x0"] and line["x1"] <= width for line in wrapped)
