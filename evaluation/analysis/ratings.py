"""The ratings table the statistics read (:class:`Ratings`: row ``i`` says that
``participant[i]`` gave ``score[i]`` (0-100) to the clip of ``condition[i]`` for ``phrase[i]``; one
row per participant, phrase and condition, and a participant may have seen only some phrases),
each participant's condition means (as floats, and exact for the rank tests), the t-based
interval of a mean, and the caption that says what a figure is computed over. Plain functions,
no Django; the subjects built on it: :mod:`.conditions` (per condition), :mod:`.pairs` (pairs of
conditions), :mod:`.condition_model` (the condition effect), :mod:`.clustered` (answers several
per participant), :mod:`.summary` (all of them over one set of ratings).

NaN marks a figure that is undefined (fewer than two participants, no spread).

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: the tests generate ratings with numpy, and the demo's clips come from a procedural corpus.
"""

import math
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
# Rank tests read each score as the nearest fraction with at most this denominator (see
# exact_score): the survey's whole points come out exactly, as would any finer step a scale might
# have (halves, tenths), and float noise in a score (anything below about 5e-7) vanishes.
SCORE_DENOMINATOR = 1000


@dataclass(frozen=True)
class Ratings:
    """A long table of ratings, one row per (participant, phrase, condition).

    ``participant``, ``phrase`` and ``condition`` hold hashable labels, ``score`` the 0-100 scores;
    all four have the same length. ``roles`` maps a condition to its role (``reference``,
    ``system`` or ``anchor``, as in the survey's Condition.Role); conditions named in ``roles``
    come first in :attr:`conditions`, in its order, then the others in order of first appearance.
    Raises ValueError for unequal lengths, a score that is not finite, or a repeated row.
    """

    participant: np.ndarray
    phrase: np.ndarray
    condition: np.ndarray
    score: np.ndarray
    roles: Mapping[Hashable, str] = field(default_factory=dict)

    def __post_init__(self):
        columns = {
            name: _labels(getattr(self, name)) for name in ("participant", "phrase", "condition")
        }
        score = np.asarray(self.score, dtype=float).reshape(-1)
        lengths = {len(column) for column in columns.values()} | {len(score)}
        if len(lengths) != 1:
            raise ValueError(f"columns differ in length: {sorted(lengths)}")
        if not np.all(np.isfinite(score)):
            raise ValueError("every score must be a finite number")
        for name, column in columns.items():
            object.__setattr__(self, name, column)
        object.__setattr__(self, "score", score)
        object.__setattr__(self, "roles", dict(self.roles))
        keys = set(zip(self.participant, self.phrase, self.condition, strict=True))
        if len(keys) != len(score):
            raise ValueError("a participant rated the same condition of a phrase more than once")

    @classmethod
    def from_records(
        cls, records: Iterable[Mapping], roles: Mapping[Hashable, str] | None = None
    ) -> "Ratings":
        """A table from mappings with the keys ``participant``, ``phrase``, ``condition``, ``score``."""
        rows = [(r["participant"], r["phrase"], r["condition"], r["score"]) for r in records]
        columns = list(zip(*rows, strict=True)) if rows else [(), (), (), ()]
        return cls(*columns, roles=roles or {})

    def __len__(self) -> int:
        return len(self.score)

    @property
    def participants(self) -> list:
        """Participants in order of first appearance."""
        return _unique(self.participant)

    @property
    def phrases(self) -> list:
        """Phrases in order of first appearance."""
        return _unique(self.phrase)

    @property
    def conditions(self) -> list:
        """Conditions named in ``roles`` (in its order), then the others as they first appear."""
        present = _unique(self.condition)
        named = [c for c in self.roles if c in set(present)]
        return named + [c for c in present if c not in set(named)]

    def role(self, condition: Hashable) -> str:
        """The condition's role, or ``""`` when ``roles`` does not name it."""
        return self.roles.get(condition, "")

    def condition_with_role(self, role: str, name: Hashable | None = None) -> Hashable:
        """``name`` if given (it must be a condition), else the one condition with ``role``.

        Raises ValueError when ``name`` is not a condition, or no or several conditions have the role.
        """
        if name is not None:
            if name not in self.conditions:
                raise ValueError(f"{name!r} is not one of the conditions {self.conditions}")
            return name
        found = [c for c in self.conditions if self.role(c) == role]
        if len(found) != 1:
            raise ValueError(f"{len(found)} conditions have the role {role!r}: name one")
        return found[0]

    def without(self, participants: Iterable[Hashable]) -> "Ratings":
        """The same table without the rows of ``participants``."""
        dropped = set(participants)
        keep = np.array([p not in dropped for p in self.participant], dtype=bool)
        return Ratings(
            self.participant[keep],
            self.phrase[keep],
            self.condition[keep],
            self.score[keep],
            roles=self.roles,
        )

    def scores_of(self, condition: Hashable) -> np.ndarray:
        """Every rating of ``condition``."""
        return self.score[self.condition == condition]


def _labels(values) -> np.ndarray:
    array = np.empty(len(values), dtype=object)
    array[:] = list(values)
    return array


def _unique(values) -> list:
    return list(dict.fromkeys(values.tolist()))


def participant_means(ratings: Ratings) -> dict[Hashable, dict[Hashable, float]]:
    """``{condition: {participant: mean score over the phrases they rated}}``."""
    sums: dict = {}
    for participant, condition, score in zip(
        ratings.participant, ratings.condition, ratings.score, strict=True
    ):
        total, count = sums.setdefault(condition, {}).get(participant, (0.0, 0))
        sums[condition][participant] = (total + score, count + 1)
    return {
        condition: {p: total / count for p, (total, count) in sums[condition].items()}
        for condition in ratings.conditions
    }


def exact_score(score: float) -> Fraction:
    """``score`` as the exact value a rank test compares: the nearest fraction with a
    denominator of at most :data:`SCORE_DENOMINATOR`.

    Why not the float: a rank test asks which values are *equal*, and float arithmetic answers
    that wrongly. Each participant's condition mean is a multiple of 1/k (k phrases), and two
    participants' equal differences of such means, computed in floats, come out a few bits apart
    (7/9 - 4/9 is not 5/9 - 2/9 in binary), so SciPy saw no ties where there were many. Every
    scale the survey stores is whole points (0-100 sliders, 1-5 categories, -2..+2 answers), so
    reading a score back as a small-denominator fraction is exact, and the sums and means built
    from it with :class:`~fractions.Fraction` are exact too.
    """
    return Fraction(float(score)).limit_denominator(SCORE_DENOMINATOR)


def exact_participant_means(ratings: Ratings) -> dict[Hashable, dict[Hashable, Fraction]]:
    """``{condition: {participant: exact mean score}}``, as :func:`participant_means` but in
    exact arithmetic over :func:`exact_score`, for the rank tests."""
    sums: dict = {}
    for participant, condition, score in zip(
        ratings.participant, ratings.condition, ratings.score, strict=True
    ):
        total, count = sums.setdefault(condition, {}).get(participant, (Fraction(0), 0))
        sums[condition][participant] = (total + exact_score(score), count + 1)
    return {
        condition: {p: total / count for p, (total, count) in sums[condition].items()}
        for condition in ratings.conditions
    }


def mean_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The t-based confidence interval of the mean of ``values`` (NaN for fewer than two)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return math.nan, math.nan
    mean = float(values.mean())
    half = (
        stats.t.ppf(0.5 + confidence / 2, len(values) - 1)
        * values.std(ddof=1)
        / math.sqrt(len(values))
    )
    return mean - float(half), mean + float(half)


def sample_caption(
    ratings: Ratings, excluded: Mapping[Hashable, Sequence[str]] | None = None, note: str = ""
) -> str:
    """What a figure is computed over, in words, for a title or caption.

    ``excluded`` maps each excluded participant to the rules that excluded them (as
    :class:`evaluation.analysis.screening.ScreeningResult.excluded` gives); ``note`` is appended (say
    there whether the ratings are simulated).
    """
    text = (
        f"{len(ratings.participants)} participants, {len(ratings)} ratings "
        f"({len(ratings.phrases)} phrases, {len(ratings.conditions)} conditions)"
    )
    if excluded:
        by_rule: dict[str, int] = {}
        for rules in excluded.values():
            for rule in rules:
                by_rule[rule] = by_rule.get(rule, 0) + 1
        rules = ", ".join(f"{rule}: {count}" for rule, count in by_rule.items())
        text += f", after excluding {len(excluded)} participants ({rules})"
    else:
        text += ", no exclusions"
    return f"{text}; {note}" if note else text
