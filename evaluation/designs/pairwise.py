"""Pairwise preference: a page shows two conditions' clips of one phrase, left and right, and
asks which head motion looks more natural (+2 the left much better .. -2 the right much better);
read as Bradley-Terry strengths (evaluation.analysis.pairwise_report)."""

from evaluation.designs.base import PairPages, Question, design_seed


class Pairwise(PairPages):
    key = "pairwise"
    name = "pairwise preference"
    label = "Pairwise preference: which of two clips looks more human"
    question = Question(
        "Which clip's head motion looks more natural, like a real person talking?",
        (
            (2, "Clip A much better"),
            (1, "Clip A better"),
            (0, "No preference"),
            (-1, "Clip B better"),
            (-2, "Clip B much better"),
        ),
        "Each page shows two clips of the same sentence, A on the left and B on the right. "
        "Play both to their end, then say which head motion looks more natural.",
    )
    formats = ("csv", "json", "paired")
    own_formats = {
        "paired": ("webMUSHRA paired_comparison.csv", "paired_comparison")
    }  # (link label, file name)
    report_template = "evaluation/staff/_report_pairwise.html"

    @property
    def columns(self):
        from evaluation.analysis.exports import PAIR_COLUMNS

        return PAIR_COLUMNS

    def draw_pages(self, seed, phrases, conditions, twins, sources=None):
        """A page per phrase, two conditions left and right, by
        :func:`evaluation.analysis.pairwise.pair_schedule` (balanced pairs and sides)."""
        from evaluation.analysis import pairwise

        pairs = pairwise.pair_schedule(sorted(conditions), len(phrases), design_seed(seed))
        return [
            (phrase, [left, right]) for phrase, (left, right) in zip(phrases, pairs, strict=False)
        ]

    def simulated_pair(self, truth, rng, left, right) -> int:
        from evaluation.analysis import simulation

        names = left.condition.name, right.condition.name
        return simulation.pair_answer(rng, truth.strengths, *names)

    def describe_truth(self, truth) -> str:
        return "strengths " + ", ".join(f"{n} {s:+.2f}" for n, s in truth.strengths.items())

    def readiness_problems(self, facts) -> list[str]:
        compared = [name for name, _ in facts.conditions if name not in facts.twins]
        if len(compared) == 1:
            return ["It has one condition; a pairwise page compares two: add another."]
        return []

    def report(self, experiment, rows, names, figures, population, who):
        from evaluation.analysis.pairwise_report import build_pairwise_report

        return build_pairwise_report(rows, names, figures, population, who)

    def report_module(self):
        from evaluation.analysis import pairwise_report

        return pairwise_report

    def extra_export(self, experiment, fmt: str, rows, attention) -> tuple[str, str]:
        """webMUSHRA's ``paired_comparison.csv``."""
        from evaluation.analysis import exports

        roles = dict(experiment.shown_conditions().values_list("name", "role"))
        names = self.compared_conditions(experiment)
        text = exports.to_paired_comparison_csv(rows, names, roles, attention)
        return text, "text/csv; charset=utf-8"


DESIGN = Pairwise()
