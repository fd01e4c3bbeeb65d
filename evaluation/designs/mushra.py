"""MUSHRA-style: for each phrase, every condition's clip side by side in random order, without
labels, each rated 0-100 on a slider (the study's design). An attention check is one more clip
on a page; the experiment's screening rules (the study's, BS.1534-3's) apply."""

from evaluation.designs.base import Design, attention_pages, is_stimulus, model
from evaluation.designs.workload import Workload, checks_placed


class Mushra(Design):
    key = "mushra"
    name = "MUSHRA-style"
    label = "MUSHRA-style: every condition's clip of a phrase rated 0-100"
    formats = ("csv", "json", "mushra")
    own_formats = {"mushra": ("webMUSHRA mushra.csv", "mushra")}  # (link label, file name)
    unused_fields = ()

    def instruction(self, instructed_score: int) -> str:
        return f"Set this slider to {instructed_score}"

    def check_problems(self, experiment, scores) -> list[str]:
        """Also refused: a check asking for where the sliders start."""
        found = super().check_problems(experiment, scores)
        if experiment.slider_start in scores:
            found.append(
                f"{experiment.slider_start} is where the sliders start: a participant who keeps "
                "the starting value would pass without reading the check"
            )
        return found

    def workload(self, phrase_count: int, condition_count: int, check_count: int) -> Workload:
        """A check is one more clip on a page, answered like the page's clips."""
        pages = self.page_count(phrase_count, condition_count)
        clips = pages * condition_count + checks_placed(check_count, pages)
        return Workload(pages=pages, clips=clips, answers=clips)

    def enrolment_pages(self, experiment, order: list[int], seed: int, check_ids) -> dict:
        """Every page shows its phrase's clips of the shown conditions (their pks kept in
        condition order, so that a clip stored later never joins a page drawn before) and, on
        the pages drawn for one, an attention check's clip."""
        return {
            "phrase_order": order,
            "page_clips": [],
            "drawn_stimuli": _drawn(self, experiment, order),
            "attention_pages": attention_pages(seed, len(order), check_ids),
        }

    def simulated_answer(self, truth, rng, clips, scores):
        return {
            letter: scores[clip.condition.name] if is_stimulus(clip) else clip.instructed_score
            for letter, clip in clips
        }

    def readiness_problems(self, facts) -> list[str]:
        return []

    def screening_settings(self, experiment):
        return experiment.screening_settings()

    @property
    def screens(self) -> bool:
        return True

    def report(self, experiment, rows, names, figures, population, who):
        from evaluation.analysis import mushra_report as results

        return results.build_report(
            rows,
            experiment.screening_settings(),
            figures=figures,
            attention_rows=experiment.attention_rows(population),
            population=population,
            left_out=who,
            conditions=names,
        )

    def export(self, experiment, fmt: str, population, meta) -> tuple[str, str]:
        from evaluation.analysis import exports

        if fmt == "mushra":
            rows = self.rows(experiment, population)
            return exports.to_mushra_csv(rows), "text/csv; charset=utf-8"
        return rating_export(self, experiment, fmt, population, meta)


def rating_export(design: Design, experiment, fmt: str, population, meta) -> tuple[str, str]:
    """The long CSV or JSON of a design that rates each clip, with the screening's exclusions."""
    from evaluation.analysis import exports
    from evaluation.analysis import mushra_report as results

    rows = design.rows(experiment, population)
    ratings = results.ratings_from_rows(rows)
    settings = design.screening_settings(experiment)
    attention = results.attention_outcome(
        experiment.attention_rows(population), settings.attention_tolerance
    )
    found, _ = results.exclusions(ratings, settings, attention)
    records = exports.long_records(rows, results.excluded_by(found), attention.summary)
    if fmt == "csv":
        return exports.to_csv(records), "text/csv; charset=utf-8"
    meta = meta(rows) | {"screening": settings.describe()}
    return exports.to_json(records, meta), "application/json"


def _drawn(design: Design, experiment, phrases: list[int]) -> list[list[int]]:
    """The Stimulus pks of each of ``phrases``, in condition order: the conditions the pages
    show, as :meth:`Participant.clips_at` lists them."""
    shown = design.page_conditions(experiment).values_list("pk", flat=True)
    by_phrase: dict[int, list[int]] = {phrase: [] for phrase in phrases}
    for phrase, pk in (
        model("Stimulus")
        .objects.filter(phrase_id__in=phrases, condition_id__in=list(shown))
        .order_by("condition_id")
        .values_list("phrase_id", "pk")
    ):
        by_phrase[phrase].append(pk)
    return [by_phrase[phrase] for phrase in phrases]


DESIGN = Mushra()
