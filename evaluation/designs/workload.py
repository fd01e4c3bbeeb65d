"""What the consent page promises before anyone enrols: the pages a participant will see, and how
long they take, from the experiment's settings and its clips' lengths.

Plain arithmetic over plain numbers. Each design counts its pages by enrolment's own rules
(:meth:`evaluation.designs.base.Design.workload`), so the count promised is the count shown; the
time is an estimate, by the formula in docs/running-a-study.md.
"""

import math
from dataclasses import dataclass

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


def checks_placed(check_count: int, page_count: int) -> int:
    """How many of ``check_count`` attention checks a participant with ``page_count`` pages meets:
    one a page (MUSHRA) or a page of its own after one of those pages (the other designs), so as
    many as there are pages at most. Enrolment and the count the consent page promises both ask
    this."""
    return min(check_count, page_count)
