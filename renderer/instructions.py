"""What an attention check's clip says, in one place: drawn on its frames by
:mod:`renderer.attention`, and its caption in the survey (no rendering imported: the web
process serves captions without OpenGL)."""


def instruction(instructed_score: int) -> str:
    return f"Set this slider to {instructed_score}"
