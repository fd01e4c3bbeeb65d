"""Figures of a survey's results as SVG text: Matplotlib on the Agg canvas, no pyplot, no Django.

Each function takes a ``caption`` saying what the figure is computed over (participants, ratings,
after which exclusions; :func:`evaluation.analysis.ratings.sample_caption` writes one) and prints it
under the figure, so that a figure never travels without it. Text stays text in the SVG
(``svg.fonttype = "none"``) and the file carries no date, so the same data give the same bytes.

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: say so in the caption when that applies.
"""

import io
import re
import textwrap
from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from evaluation.analysis.ratings import Ratings, mean_ci, participant_means

SVG_STYLE = {"svg.fonttype": "none", "svg.hashsalt": "evaluation.analysis.plots"}
# The share of the figure's width a line of a title or caption may take (the rest: a margin).
TEXT_ROOM = 0.96
MEAN_MARKER = {"marker": "s", "markerfacecolor": "tab:red", "markeredgecolor": "tab:red"}


def _figure(width_in: float = 7.0, height_in: float = 4.5) -> Figure:
    figure = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(figure)
    return figure


def _svg(figure: Figure, caption: str) -> str:
    words = figure.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8, parse_math=False)
    _wrap(words, figure.bbox.width * TEXT_ROOM, figure.canvas.get_renderer())
    figure.tight_layout(rect=(0, 0.07, 1, 1))
    if _fit_titles(figure):
        figure.tight_layout(rect=(0, 0.07, 1, 1))  # room for the titles' extra lines
    buffer = io.StringIO()
    with matplotlib.rc_context(SVG_STYLE):
        figure.savefig(buffer, format="svg", metadata={"Date": None})
    return buffer.getvalue()


def _fit_titles(figure: Figure) -> bool:
    """Wrap each axes' title onto as many lines as it needs to lie inside the figure: a title is
    centred over its axes, which the layout moves off the figure's middle (the y label's side),
    so it may reach as far as the nearer edge on either side, less a margin. Returns whether any
    title was wrapped (a long one was cut at the figure's edges and ran over the axes' tick
    labels: issue 30)."""
    renderer = figure.canvas.get_renderer()
    wrapped = False
    for axes in figure.axes:
        box = axes.get_position()
        centre = box.x0 + box.width / 2  # a fraction of the figure's width
        room = 2 * min(centre, 1 - centre) * figure.bbox.width * TEXT_ROOM
        wrapped |= _wrap(axes.title, room, renderer)
    return wrapped


def _wrap(text, room_px: float, renderer) -> bool:
    """Wrap ``text`` (a Matplotlib Text) at word boundaries so that no line is wider than
    ``room_px``; returns whether it was wrapped."""
    words = text.get_text()
    if not words or text.get_window_extent(renderer).width <= room_px:
        return False
    chars = max(12, len(words))
    while chars > 12:
        text.set_text("\n".join(textwrap.wrap(words, chars)))
        if text.get_window_extent(renderer).width <= room_px:
            break
        chars -= max(1, chars // 20)
    return True


def condition_box_plot(ratings: Ratings, caption: str, over: str = "ratings") -> str:
    """A box per condition, the study's Fig. 5.2 style: red median line, red square at the mean.

    ``over="ratings"`` draws every rating, ``"participant_means"`` each participant's condition
    mean. Whiskers reach the furthest point within 1.5 IQR of the quartiles and crosses mark the
    points beyond (the study's caption says "1.5 standard deviations"; a box plot's rule is 1.5
    IQR, which is what Matplotlib draws).
    """
    if over == "ratings":
        data = [ratings.scores_of(c) for c in ratings.conditions]
    elif over == "participant_means":
        means = participant_means(ratings)
        data = [np.array(list(means[c].values())) for c in ratings.conditions]
    else:
        raise ValueError(f"over must be 'ratings' or 'participant_means', got {over!r}")
    figure = _figure()
    axes = figure.add_subplot()
    axes.boxplot(
        data,
        tick_labels=[str(c) for c in ratings.conditions],
        whis=1.5,
        showmeans=True,
        meanprops=MEAN_MARKER,
        medianprops={"color": "tab:red"},
        flierprops={"marker": "+"},
    )
    axes.set_ylim(-2, 102)
    axes.set_ylabel("score (0-100)")
    label = "ratings" if over == "ratings" else "per-participant condition means"
    axes.set_title(f"Scores per condition ({label})")
    return _svg(figure, caption)


def natural_key(value) -> list:
    """Sorts text with the numbers in it compared as numbers."""
    return [
        (0, int(part), "") if part.isdigit() else (1, 0, part)
        for part in re.split(r"(\d+)", str(value))
    ]


def phrase_means_plot(ratings: Ratings, caption: str, confidence: float = 0.95) -> str:
    """Each phrase's mean score per condition with its t-based confidence interval.

    The mean and interval of a phrase and condition are over its ratings (one per participant who
    saw the phrase); a cell with one rating has no interval. Phrases go in the order of their
    keys, numbers in them as numbers (``phrase-2`` before ``phrase-10``), not in the order the
    first participant happened to see them.
    """
    phrases, conditions = sorted(ratings.phrases, key=natural_key), ratings.conditions
    figure = _figure(max(7.0, 0.8 * len(phrases) + 2), 4.5)
    axes = figure.add_subplot()
    width = 0.8 / max(len(conditions), 1)
    for k, condition in enumerate(conditions):
        centres, lows, highs = [], [], []
        for phrase in phrases:
            scores = ratings.score[(ratings.phrase == phrase) & (ratings.condition == condition)]
            mean = scores.mean() if len(scores) else np.nan
            low, high = mean_ci(scores, confidence)
            centres.append(mean)
            lows.append(mean - low if np.isfinite(low) else 0.0)
            highs.append(high - mean if np.isfinite(high) else 0.0)
        x = np.arange(len(phrases)) + (k - (len(conditions) - 1) / 2) * width
        axes.errorbar(x, centres, yerr=[lows, highs], fmt="o", capsize=3, label=str(condition))
    axes.set_xticks(np.arange(len(phrases)), [str(p) for p in phrases], rotation=45, ha="right")
    axes.set_ylim(-2, 102)
    axes.set_ylabel("mean score (0-100)")
    axes.set_title(f"Mean score per phrase with {confidence:.0%} CI (over the phrase's ratings)")
    axes.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1))
    return _svg(figure, caption)


def time_on_page_plot(seconds: Sequence[float], caption: str, bins: int = 20) -> str:
    """A histogram of time on page in seconds (one value per submitted page), median marked."""
    values = np.asarray(seconds, dtype=float)
    values = values[np.isfinite(values)]
    figure = _figure()
    axes = figure.add_subplot()
    if len(values):
        axes.hist(values, bins=bins, color="tab:blue")
        median = float(np.median(values))
        axes.axvline(median, color="tab:red", label=f"median {median:.1f} s")
        axes.legend(fontsize=8)
    axes.set_xlabel("time on page (s)")
    axes.set_ylabel("pages")
    axes.set_title(f"Time on page ({len(values)} pages)")
    return _svg(figure, caption)


def win_matrix_plot(
    conditions: Sequence, share: Sequence[Sequence[float]], counts: Sequence[Sequence[int]],
    caption: str,
) -> str:  # fmt: skip
    """A heat map of a pairwise design's win rates: the cell in row ``a`` and column ``b`` is
    ``share[a][b]``, the share of the answers with a preference comparing ``a`` and ``b`` in
    which ``a`` was preferred, labelled with it in per cent and ``counts[a][b]``, the number of
    those answers. The diagonal and pairs with no preference given stay blank (NaN)."""
    values = np.asarray(share, dtype=float)
    labels = [str(c) for c in conditions]
    figure = _figure(max(5.5, 1.1 * len(labels) + 3), max(4.5, 0.9 * len(labels) + 2.5))
    axes = figure.add_subplot()
    image = axes.imshow(np.ma.masked_invalid(values), cmap="RdBu", vmin=0.0, vmax=1.0)
    for i in range(len(labels)):
        for j in range(len(labels)):
            if np.isfinite(values[i, j]):
                text = f"{values[i, j]:.0%}\n(n = {counts[i][j]})"
                colour = "white" if abs(values[i, j] - 0.5) > 0.3 else "black"
                axes.text(j, i, text, ha="center", va="center", fontsize=8, color=colour)
    axes.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
    axes.set_yticks(range(len(labels)), labels)
    axes.set_xlabel("against (column)")
    axes.set_ylabel("preferred (row)")
    axes.set_title("Win rate: share of preferences for the row")
    figure.colorbar(image, ax=axes, fraction=0.046, pad=0.04)
    return _svg(figure, caption)


def interval_plot(
    labels: Sequence, estimates: Sequence[float], lows: Sequence[float],
    highs: Sequence[float], caption: str, ylabel: str, title: str,
    ylim: tuple[float, float] | None = None, line_at: float | None = None,
) -> str:  # fmt: skip
    """One point per label at its estimate with its interval ``[low, high]`` as an error bar
    (none where the interval is undefined), in the order given; ``line_at`` draws a dashed
    reference line (0 for a score centred on "no difference"). A percentile bootstrap interval
    need not hold its estimate (with few participants): such an interval is drawn where it is,
    beside its point, not around it."""
    estimates = np.asarray(estimates, dtype=float)
    lows, highs = np.asarray(lows, dtype=float), np.asarray(highs, dtype=float)
    defined = np.isfinite(lows) & np.isfinite(highs)
    around = defined & (lows <= estimates) & (estimates <= highs)
    below = np.where(around, estimates - lows, 0.0)
    above = np.where(around, highs - estimates, 0.0)
    figure = _figure(max(6.0, 1.0 * len(labels) + 3), 4.5)
    axes = figure.add_subplot()
    x = np.arange(len(labels))
    axes.errorbar(x, estimates, yerr=[below, above], fmt="s", capsize=5, color="tab:blue")
    aside = defined & ~around
    if aside.any():
        middle, half = (lows[aside] + highs[aside]) / 2, (highs[aside] - lows[aside]) / 2
        axes.errorbar(x[aside], middle, yerr=half, fmt="none", capsize=5, color="tab:blue")
    if line_at is not None:
        axes.axhline(line_at, color="grey", linestyle="--", linewidth=1)
    axes.set_xticks(x, [str(label) for label in labels], rotation=30, ha="right")
    if ylim is not None:
        axes.set_ylim(*ylim)
    axes.set_xlim(-0.5, len(labels) - 0.5)
    axes.set_ylabel(ylabel)
    axes.set_title(title)
    return _svg(figure, caption)
