"""The answer forms of a page, one per kind of answer: a score per clip (MUSHRA's sliders, the
single-stimulus categories) or one answer about a pair of clips. Field names use the page's clip
letters, never ids. Each design chooses its own (:meth:`evaluation.designs.base.Design.answer_form`).
"""

from django import forms

# Reports one page may number: far more than any participant sends (a report per play start,
# end and slider pause).
MAX_SEQ = 1_000_000


class PageRatingForm(forms.Form):
    """The scores of one phrase page: ``score_X`` for clip letter X, and ``seq_X``, the page's
    sequence number of the slider report that set it (0 or absent: the page sent none).

    Whether each clip was played to its end, and each slider set, is not this form's to say:
    the browser's word could be anything. The server's own record of the page decides
    (:mod:`evaluation.models.viewing`); the score and its sequence number join that record like a
    slider report, so a report lost or overtaken on the way never decides which value counts.
    """

    def __init__(self, *args, letters: list[str], lowest: int = 0, highest: int = 100, **kwargs):
        super().__init__(*args, **kwargs)
        self.letters = letters
        for letter in letters:
            self.fields[f"score_{letter}"] = forms.IntegerField(min_value=lowest, max_value=highest)
            self.fields[f"seq_{letter}"] = forms.IntegerField(
                min_value=0, max_value=MAX_SEQ, required=False
            )

    def stored(self) -> dict[str, int]:
        """What the design stores: the scores (after ``is_valid()``)."""
        return self.scores()

    def scores(self) -> dict[str, int]:
        """``{letter: score}``; call after ``is_valid()``."""
        return {x: self.cleaned_data[f"score_{x}"] for x in self.letters}

    def sequences(self) -> dict[str, int]:
        """``{letter: seq}`` of each score (0 where the page sent none); after ``is_valid()``."""
        return {x: self.cleaned_data[f"seq_{x}"] or 0 for x in self.letters}

    def messages(self) -> list[str]:
        """Every error as one sentence that names the clip it is about."""
        result = list(self.non_field_errors())
        for field, errors in self.errors.items():
            if field != "__all__":
                kind, letter = field.split("_", 1)
                what = "rating" if kind == "score" else "rating's report number"
                result += [f"Clip {letter} {what}: {error}" for error in errors]
        return result


class PairAnswerForm(forms.Form):
    """The one answer of a page of two clips: ``answer``, +2 (clip A, the left one, much
    better) to -2 (clip B, the right one, much better), 0 for no preference or no difference."""

    answer = forms.TypedChoiceField(
        choices=[(str(v), str(v)) for v in (2, 1, 0, -1, -2)],
        coerce=int,
        error_messages={"required": "Please choose one of the five answers about the two clips."},
    )

    def stored(self) -> int:
        """What the design stores: the answer (after ``is_valid()``)."""
        return self.cleaned_data["answer"]

    def messages(self) -> list[str]:
        return [error for errors in self.errors.values() for error in errors]


class PageRankingForm(PageRatingForm):
    """The ranks of one ranking page: ``score_X``, clip X's rank (1 the best .. k the worst, k
    the page's clips), and ``seq_X`` as in :class:`PageRatingForm`. Valid only when the ranks
    are each of 1..k once: a page with a rank given twice or left out is refused whole."""

    def __init__(self, *args, letters: list[str], **kwargs):
        super().__init__(*args, letters=letters, lowest=1, highest=len(letters), **kwargs)

    def clean(self):
        cleaned = super().clean()
        ranks = {x: cleaned[f"score_{x}"] for x in self.letters if f"score_{x}" in cleaned}
        if len(ranks) < len(self.letters):
            return cleaned  # a rank missing or out of range: its field's error says so
        count = len(self.letters)
        shared = {
            rank: [x for x, r in ranks.items() if r == rank] for rank in sorted(set(ranks.values()))
        }
        problems = [
            f"rank {rank} is given to clips {', '.join(xs[:-1])} and {xs[-1]}"
            for rank, xs in shared.items()
            if len(xs) > 1
        ]
        unused = [str(rank) for rank in range(1, count + 1) if rank not in shared]
        if problems:
            problems.append(f"no clip is ranked {', '.join(unused)}")
            raise forms.ValidationError(
                f"Give each clip a different rank, 1 (best) to {count} (worst): "
                + "; ".join(problems)
                + "."
            )
        return cleaned

    def messages(self) -> list[str]:
        return [m.replace(" rating", " rank") for m in super().messages()]
