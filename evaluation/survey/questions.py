"""What a page asks in each design, in the participant's words: the question and its answers.

The values are what is stored: a pair page's answer is +2 (clip A, the left one, much better)
to -2 (clip B, the right one, much better); a single-stimulus page's score is the ACR category,
5 (Excellent) to 1 (Bad), as ITU-T P.800 and P.910 name them.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Question:
    text: str  # the page's question, shown above its answers
    answers: tuple[tuple[int, str], ...]  # (stored value, label), in the order shown
    instructions: str  # one sentence for the instructions page


PAIR_ANSWERS = ("much better", "better")

QUESTIONS = {
    "pairwise": Question(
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
    ),
    "appropriateness": Question(
        "In which clip does the head motion fit the speech better?",
        (
            (2, "Clip A fits much better"),
            (1, "Clip A fits better"),
            (0, "No difference"),
            (-1, "Clip B fits better"),
            (-2, "Clip B fits much better"),
        ),
        "Each page shows two clips with the same speech, A on the left and B on the right. "
        "Play both to their end, then say in which one the head motion fits what is said.",
    ),
    "acr": Question(
        "How natural does this clip's head motion look?",
        ((5, "Excellent"), (4, "Good"), (3, "Fair"), (2, "Poor"), (1, "Bad")),
        "Each page shows one clip. Play it to its end, then rate how natural its head motion "
        "looks, from Excellent to Bad.",
    ),
}
# The single-stimulus categories' range, as its form checks them.
ACR_LOWEST, ACR_HIGHEST = 1, 5


def question_for(design: str) -> Question | None:
    """The question of ``design``'s pages; None for MUSHRA, whose clips each have a slider."""
    return QUESTIONS.get(design)
