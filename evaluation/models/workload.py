"""What the consent page promises before anyone enrols: the pages a participant will see, and how
long they take, from the experiment's settings and its clips' lengths.

Plain functions over plain numbers. The page count follows enrolment's own rules
(:func:`ordering.design_page_count`, :func:`ordering.checks_placed`), so the count promised is
the count shown; the time is an estimate, by the formula in docs/running-a-study.md.
"""

import math
from dataclasses import dataclass

from evaluation.models import ordering

# A clip is played to its end at least once (the viewing rule) and, on average, replayed once to
# compare it with the others.
PLAYS_PER_CLIP = 2
# Seconds to give one answer: set a slider, choose a category or a side.
ANSWER_S = 5.0
# Reading the consent and the instructions.
INSTRUCTIONS_S = 60.0


@dataclass(frozen=True)
class Workload:
    pages: int  # pages numbered "Page 1 / pages" (MUSHRA: "Phrase 1 / pages")
    clips: int  # clips to watch, over every page, attention checks' included
    answers: int  # answers to give: MUSHRA a score per clip, the other designs one per page

    def expected_s(self, mean_clip_s: float) -> float:
        """Seconds it takes with clips of ``mean_clip_s`` on average: the instructions, each clip
        played :data:`PLAYS_PER_CLIP` times and :data:`ANSWER_S` per answer."""
        return INSTRUCTIONS_S + PLAYS_PER_CLIP * self.clips * mean_clip_s + ANSWER_S * self.answers

    def expected_minutes(self, mean_clip_s: float) -> int:
        """:meth:`expected_s` in whole minutes, rounded up (a promise is not an understatement)."""
        return max(1, math.ceil(self.expected_s(mean_clip_s) / 60))


def workload(design: str, phrase_count: int, condition_count: int, check_count: int) -> Workload:
    """A participant's pages, clips and answers in ``design`` (a value of Experiment.Design) with
    ``phrase_count`` phrases, ``condition_count`` compared conditions and ``check_count``
    attention checks.

    MUSHRA shows a check as one more clip on a page; the other designs give each check a page of
    its own (a pair page: the check and one other clip; a single-stimulus page: the check alone).
    """
    pages = ordering.design_page_count(design, phrase_count, condition_count)
    checks = ordering.checks_placed(check_count, pages)
    if design == "mushra":
        clips = pages * condition_count + checks
        return Workload(pages=pages, clips=clips, answers=clips)
    per_page = 2 if design in ("pairwise", "appropriateness") else 1
    pages += checks
    return Workload(pages=pages, clips=pages * per_page, answers=pages)
