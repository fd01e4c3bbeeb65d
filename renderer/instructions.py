"""What an attention check's clip says, in one place: drawn on its frames by
:mod:`renderer.attention`, and its caption in the survey (no rendering imported: the web
process serves captions without OpenGL).

A check's ``instructed_score`` is on 0-100 in every design: MUSHRA's slider value; a
single-stimulus category, 0 Bad, 25 Poor, 50 Fair, 75 Good, 100 Excellent; on a pair page 100,
"this clip much better" (the survey stores each answer on the same scale: docs/designs.md)."""

# The single-stimulus categories on the checks' 0-100 scale (ITU-T P.800's labels).
ACR_CHECK_LABELS = {0: "Bad", 25: "Poor", 50: "Fair", 75: "Good", 100: "Excellent"}
PAIR_DESIGNS = ("pairwise", "appropriateness")
# What a pair page's check asks: its own side, much better.
PAIR_CHECK_SCORE = 100


def instruction(instructed_score: int, design: str = "mushra") -> str:
    """The check's words in ``design`` (MUSHRA's by default)."""
    if design in PAIR_DESIGNS:
        return "Choose this clip: much better"
    if design == "acr":
        return f"Answer: {ACR_CHECK_LABELS[instructed_score]}"
    return f"Set this slider to {instructed_score}"


def score_problem(instructed_score: int, design: str = "mushra") -> str | None:
    """Why ``instructed_score`` cannot be a check's in ``design``; None when it can."""
    if design in PAIR_DESIGNS and instructed_score != PAIR_CHECK_SCORE:
        return (
            f"a pair page's check asks for its own clip, much better: its score is "
            f"{PAIR_CHECK_SCORE}, got {instructed_score}"
        )
    if design == "acr" and instructed_score not in ACR_CHECK_LABELS:
        named = ", ".join(f"{score} {label}" for score, label in ACR_CHECK_LABELS.items())
        return f"a single-stimulus check asks for a category: {named}; got {instructed_score}"
    if not 0 <= instructed_score <= 100:
        return f"the instructed score must be in 0..100, got {instructed_score}"
    return None
