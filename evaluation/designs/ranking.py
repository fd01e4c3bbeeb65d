"""Ranking: for each phrase, every compared condition's clip on one page in random order, without
labels, each played to its end, then ordered from best (1) to worst by a rank per clip: a group
of radio buttons ("Clip A rank: 1 (best), 2, ..., k (worst)"), so that the keyboard (Tab, the
arrow keys) and a screen reader (a named group per clip) work as the mouse does. The server
refuses a page whose ranks are not each of 1..k once (the page is shown again, as it was).

Each rank is stored as a Rating whose score is the rank (1..k, inside the Rating's 0-100
constraint), so a reload shows what was chosen as a slider's value is shown. An attention check
is one more clip on a page, as in MUSHRA ("Rank this clip first"): the stimuli's ranks are then
stored among themselves (1..k, the check's rank taken out) and the check's answer is 100 when it
was ranked first, else 0 (the checks' 0-100 scale). Read by the Friedman test, Kendall's W,
Plackett-Luce strengths and sign tests (evaluation.analysis.ranking_report); no screening rule
applies."""

from evaluation.designs.base import Design, Question, attention_pages, is_stimulus
from evaluation.designs.mushra import Mushra, _drawn
from evaluation.designs.workload import Workload

# What a ranking check asks: its own clip ranked first (on the checks' 0-100 scale).
RANKING_CHECK_SCORE = 100
MAX_RANK = 26  # a page shows 26 clips at most (evaluation.models.ordering.letters)


class Ranking(Design):
    key = "ranking"
    name = "ranking"
    label = "Ranking: every condition's clip of a phrase ordered from best to worst"
    question = Question(
        "Rank the clips by how natural their head motion looks, like a real person talking: "
        "1 the best.",
        ((1, "1: the most natural"), (2, "2: the next, and so on"), (MAX_RANK, "last: the least")),
        "Each page shows several clips of the same sentence, labelled A, B, C and so on. Play "
        "every clip to its end, then give each clip a different rank, 1 for the most natural "
        "head motion, 2 for the next, down to the last for the least natural.",
    )
    rating_scale = (1, MAX_RANK)  # a rank; each page's own highest is its clip count
    answers_noun = "Rankings"
    report_template = "evaluation/designs/_report_ranking.html"
    clip_template = "evaluation/designs/_rank.html"
    hint_template = "evaluation/designs/_hint_ranking.html"
    answered_word = "ranked"
    answer_prompt = "Give each one a different rank to enable Submit."
    value_word = "Rank"

    def instruction(self, instructed_score: int) -> str:
        return "Rank this clip first"

    def score_problem(self, instructed_score: int) -> str | None:
        if instructed_score != RANKING_CHECK_SCORE:
            return (
                f"a ranking check asks for its own clip ranked first: its score is "
                f"{RANKING_CHECK_SCORE}, got {instructed_score}"
            )
        return None

    def check_score(self, answer: int) -> int:
        """The check's rank as 100 (first, as asked) or 0 (any other)."""
        return RANKING_CHECK_SCORE if answer == 1 else 0

    def workload(self, phrase_count: int, condition_count: int, check_count: int) -> Workload:
        """As MUSHRA's: a check is one more clip on a page, ranked with the page's clips."""
        return Mushra.workload(self, phrase_count, condition_count, check_count)

    def enrolment_pages(self, experiment, order: list[int], seed: int, check_ids) -> dict:
        """As MUSHRA's: every page shows its phrase's clips of the compared conditions and, on
        the pages drawn for one, an attention check's clip; the clip order is drawn per page
        (:meth:`Participant.clips_at`)."""
        return {
            "phrase_order": order,
            "page_clips": [],
            "drawn_stimuli": _drawn(self, experiment, order),
            "attention_pages": attention_pages(seed, len(order), check_ids),
        }

    def answer_form(self, data, letters: list[str]):
        from evaluation.designs.forms import PageRankingForm

        return PageRankingForm(data, letters=letters)

    def store(self, participant, position: int, clips: list, page, answer, submitted_at=None):
        """The stimuli's ranks among themselves (a check's clip taken out), each a Rating's
        score; the check's own rank, an AttentionAnswer (:meth:`check_score`)."""
        stimuli = sorted((rank, letter) for letter, clip in clips
                         if is_stimulus(clip) for rank in [answer[letter]])  # fmt: skip
        among = {letter: r for r, (_, letter) in enumerate(stimuli, start=1)}
        stored = {letter: among.get(letter, answer[letter]) for letter, _ in clips}
        super().store(participant, position, clips, page, stored, submitted_at)

    def rows(self, experiment, population) -> list[dict]:
        """:meth:`Experiment.rating_rows` with each score read as the clip's ``rank``."""
        return [
            {("rank" if k == "score" else k): v for k, v in row.items()}
            for row in experiment.rating_rows(population)
        ]

    def simulated_answer(self, truth, rng, clips, scores):
        """A Plackett-Luce order of the page's stimuli from ``truth.strengths`` (each strength
        plus a standard Gumbel draw, best first: as
        :func:`evaluation.analysis.simulation.simulate_rankings`); a check's clip first."""
        checks = [letter for letter, clip in clips if not is_stimulus(clip)]
        drawn = sorted(
            (-(truth.strengths[clip.condition.name] + rng.gumbel()), letter)
            for letter, clip in clips
            if is_stimulus(clip)
        )
        order = checks + [letter for _, letter in drawn]
        return {letter: rank for rank, letter in enumerate(order, start=1)}

    def describe_truth(self, truth) -> str:
        return "Plackett-Luce strengths " + ", ".join(
            f"{n} {s:+.2f}" for n, s in truth.strengths.items()
        )

    def readiness_problems(self, facts) -> list[str]:
        if len(facts.conditions) == 1:
            return ["It has one condition; a ranking page orders two or more: add another."]
        return []

    def report(self, experiment, rows, names, figures, population, who):
        from evaluation.analysis.ranking_report import build_ranking_report

        return build_ranking_report(rows, names, figures, population, who)

    def report_module(self):
        from evaluation.analysis import ranking_report

        return ranking_report

    def export(self, experiment, fmt: str, population, meta) -> tuple[str, str]:
        from evaluation.analysis import exports
        from evaluation.designs.base import _attention_summary

        rows = self.rows(experiment, population)
        records = exports.ranking_records(rows, _attention_summary(experiment, population))
        if fmt == "csv":
            return exports.to_csv(records, exports.RANKING_COLUMNS), "text/csv; charset=utf-8"
        meta = meta(rows) | {"screening": []}
        return exports.to_json(records, meta, key="rankings"), "application/json"


DESIGN = Ranking()
