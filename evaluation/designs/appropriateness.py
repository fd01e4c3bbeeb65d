"""Speech appropriateness: a page shows one condition's clip made for the phrase's speech
(matched) and its mismatched twin's (the same condition's motion made for other speech), over
the same audio, and asks in which the motion fits the speech better; the answer is read from
the matched clip's side (evaluation.analysis.appropriateness)."""

from evaluation.designs.base import PairPages, Question, design_seed, listing


class Appropriateness(PairPages):
    key = "appropriateness"
    name = "speech appropriateness"
    label = "Speech appropriateness: matched against mismatched"
    question = Question(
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
    )
    report_template = "evaluation/staff/_report_appropriateness.html"
    # The admin's mismatch actions and the condition inline's twin field are for this design.
    makes_mismatches = True

    @property
    def columns(self):
        from evaluation.analysis.exports import APPROPRIATENESS_COLUMNS

        return APPROPRIATENESS_COLUMNS

    def page_conditions(self, experiment):
        """The compared conditions and their mismatched twins."""
        return experiment.conditions.all()

    def compared_conditions(self, experiment) -> list[str]:
        """Those with a mismatched twin."""
        conditions = experiment.shown_conditions().filter(mismatched__isnull=False)
        return list(conditions.order_by("pk").values_list("name", flat=True))

    def draw_pages(self, seed, phrases, conditions, twins, sources=None):
        """A page per phrase, one condition's matched clip and its mismatched twin's, by
        :func:`evaluation.analysis.appropriateness.page_schedule`, never one condition on a
        phrase and on its mismatch source (:func:`~evaluation.analysis.appropriateness.
        motion_conflicts`)."""
        from evaluation.analysis import appropriateness

        matched = sorted(c for c in conditions if c in twins)
        if not matched:
            raise ValueError("speech appropriateness needs a condition with a mismatched twin")
        conflicts = appropriateness.motion_conflicts(phrases, sources) if sources else []
        pages = appropriateness.page_schedule(matched, len(phrases), design_seed(seed), conflicts)
        return [
            (phrase, [c, twins[c]] if side == "left" else [twins[c], c])
            for phrase, (c, side) in zip(phrases, pages, strict=False)
        ]

    def pair_row(self, left, right, answer: int) -> dict:
        """The compared (matched) ``condition``, ``matched_side`` and the appropriateness
        ``score`` (+2 matched much better ..)."""
        from evaluation.analysis.appropriateness import score_for

        side = "left" if left.matched_id is None else "right"
        return {
            "condition": (left if side == "left" else right).name,
            "matched_side": side,
            "score": score_for(side, answer),
        }

    def simulated_pair(self, truth, rng, left, right) -> int:
        from evaluation.analysis import simulation

        matched_left = left.condition.matched_id is None
        condition = (left if matched_left else right).condition.name
        score = simulation.matched_score(rng, truth.matched[condition])
        return score if matched_left else -score

    def describe_truth(self, truth) -> str:
        return "matched preferred " + ", ".join(f"{n} {p:g}" for n, p in truth.matched.items())

    def readiness_problems(self, facts) -> list[str]:
        """A twin for every compared condition, a drawn mismatch source for every phrase (each
        phrase's twin clips are checked with its other clips)."""
        if not facts.conditions:
            return []
        how = (
            'add them with the action "Add mismatched clips" of the experiment list, or '
            "manage.py add_mismatches SLUG"
        )
        if len(facts.phrases) == 1:
            return ["It has one phrase; a mismatched clip takes another phrase's motion: add one."]
        found = []
        compared = [name for name, _ in facts.conditions if name not in facts.twins]
        if lacking := [name for name in compared if name not in facts.twins.values()]:
            found.append(f"Condition(s) {listing(lacking)} have no mismatched twin yet: {how}.")
        if facts.undrawn:
            found.append(
                f"Phrase(s) {listing(facts.undrawn)} have no mismatch source drawn: {how}."
            )
        return found

    def report(self, experiment, rows, names, figures, population, who):
        from evaluation.analysis.appropriateness_report import build_appropriateness_report

        return build_appropriateness_report(rows, names, figures, population, who)

    def report_module(self):
        from evaluation.analysis import appropriateness_report

        return appropriateness_report


DESIGN = Appropriateness()
