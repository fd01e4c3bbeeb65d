"""Single stimulus (ACR / MOS): a page per clip, rated on five categories, 5 Excellent .. 1 Bad
as ITU-T P.800 and P.910 name them, stored as the category; its report is the MUSHRA report's
statistics over the categories read as numbers (evaluation.analysis.acr_report)."""

from evaluation.designs.base import Design, Question, is_stimulus
from evaluation.designs.mushra import rating_export

# The single-stimulus categories on the checks' 0-100 scale (ITU-T P.800's labels).
CHECK_LABELS = {0: "Bad", 25: "Poor", 50: "Fair", 75: "Good", 100: "Excellent"}


class Acr(Design):
    key = "acr"
    name = "single stimulus"
    label = "Single stimulus (ACR / MOS): one clip a page on five categories"
    question = Question(
        "How natural does this clip's head motion look?",
        ((5, "Excellent"), (4, "Good"), (3, "Fair"), (2, "Poor"), (1, "Bad")),
        "Each page shows one clip. Play it to its end, then rate how natural its head motion "
        "looks, from Excellent to Bad.",
    )
    rating_scale = (1, 5)
    clip_template = "evaluation/designs/_categories.html"
    report_note = (
        "single stimulus (ACR): one clip a page rated on five categories, 5 Excellent, 4 Good, "
        "3 Fair, 2 Poor, 1 Bad, read as numbers; a condition's mean is its mean opinion score "
        "(MOS)."
    )
    mean_label = "MOS (mean)"

    def instruction(self, instructed_score: int) -> str:
        return f"Answer: {CHECK_LABELS[instructed_score]}"

    def score_problem(self, instructed_score: int) -> str | None:
        if instructed_score not in CHECK_LABELS:
            named = ", ".join(f"{score} {label}" for score, label in CHECK_LABELS.items())
            return f"a single-stimulus check asks for a category: {named}; got {instructed_score}"
        return None

    def check_score(self, answer: int) -> int:
        """A category c (1..5) as 25 (c - 1)."""
        return 25 * (answer - 1)

    def page_count(self, phrase_count: int, condition_count: int) -> int:
        """A page per clip of the phrases."""
        return phrase_count * condition_count

    def draw_pages(self, seed, phrases, conditions, twins, sources=None):
        """Each compared condition on each phrase, in one random order."""
        import random

        pages = [(phrase, [c]) for phrase in phrases for c in sorted(conditions)]
        random.Random(f"{seed}:acr").shuffle(pages)
        return pages

    def simulated_answer(self, truth, rng, clips, scores):
        from evaluation.analysis import simulation

        ((letter, clip),) = clips
        if not is_stimulus(clip):  # "Answer: Good": the category the check names
            return {letter: clip.instructed_score // 25 + 1}
        score = truth.means[clip.condition.name] + rng.normal(0.0, 12.0)
        return {letter: simulation.category_for(score)}

    def report(self, experiment, rows, names, figures, population, who):
        from evaluation.analysis.acr_report import build_acr_report

        return build_acr_report(rows, names, figures, population, who)

    def export(self, experiment, fmt: str, population, meta) -> tuple[str, str]:
        return rating_export(self, experiment, fmt, population, meta)


DESIGN = Acr()
