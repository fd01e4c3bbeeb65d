"""What every study design is made of (:class:`Design`), and the parts that several share: the
page of two clips (:class:`PairPages`), the drawing of attention checks' own pages, the storing
of a page's scores or of a pair's answer.

A design never imports :mod:`evaluation.models` (that package imports the registry for the
model's choices); it reads and writes the participation rows through ``apps.get_model``, as
:meth:`evaluation.models.Experiment.has_responses` does, and is handed the experiment, the
participant and their page's clips by the code that asks it.
"""

import random
from collections.abc import Sequence
from dataclasses import dataclass

from django.apps import apps
from django.utils import timezone

from evaluation.designs.workload import Workload, checks_placed

# The admin's fields of the MUSHRA slider and its screening rules, which no other design reads.
SLIDER_FIELDS = ("slider_start",)
SCALE_FIELDS = ("scale",)
SCREENING_FIELDS = (
    "screen_study_threshold",
    "screen_bs1534_reference",
    "screen_bs1534_anchor",
)


@dataclass(frozen=True)
class Question:
    text: str  # the page's question, shown above its answers
    answers: tuple[tuple[int, str], ...]  # (stored value, label), in the order shown
    instructions: str  # one sentence for the instructions page


def model(name: str):
    """The evaluation model called ``name`` (looked up: this package sits below the models)."""
    return apps.get_model("evaluation", name)


def is_stimulus(clip) -> bool:
    """Whether a page's ``clip`` is a stimulus (else an attention check's clip)."""
    return clip.record_key[0] is not None


class Design:
    """One study design: what its pages ask and show, how a participant's pages are drawn, how
    an answer is stored and read back, how its checks are scored, what readiness asks of it, and
    its report and exports. Subclasses fill in the class attributes and override the methods
    that differ; :data:`evaluation.designs.DESIGNS` lists one instance of each."""

    key: str = ""  # stored in Experiment.design, in manifests and in exports
    name: str = ""  # what it is called in a sentence ("pairwise preference")
    label: str = ""  # the admin's choice: what a page asks, in a line
    question: Question | None = None  # the page's question; None: a slider per clip
    # A clip's score on a page (lowest, highest); None: the page has one answer, about its pair.
    rating_scale: tuple[int, int] | None = (0, 100)
    # Whether the page's clips are the two sides of one answer (left, right).
    sides: tuple[str, ...] = ()
    formats: tuple[str, ...] = ("csv", "json")  # evaluation.results.downloads's formats
    # Formats of this design's own beyond CSV and JSON: {format: (link label, file name)}.
    own_formats: dict[str, tuple[str, str]] = {}  # noqa: RUF012 -- read only
    answers_noun = "Ratings"  # what the exports hold, as the download links say it
    report_template = "evaluation/staff/_report.html"
    report_note = ""  # one sentence above a ratings report that says what the design is
    mean_label = "mean"  # the ratings report's mean column
    # The templates of a page's parts (templates/evaluation/designs/).
    clip_template = "evaluation/designs/_slider.html"  # a clip's own answer
    answer_template = ""  # the page's one answer ("" for none)
    hint_template = "evaluation/designs/_hint_ratings.html"  # what Submit waits for
    # The page script's words for a clip's answer (phrase.js, from the form's data-* attributes):
    # its past participle, what Submit waits for once every clip has played, and the word before
    # a clip's value.
    answered_word = "rated"
    answer_prompt = "Rate each one to enable Submit."
    value_word = "Rating"
    # Whether its conditions get mismatched twins (the admin's actions, manage.py add_mismatches).
    makes_mismatches = False
    # The admin's experiment fields this design does not read, hidden on its change page.
    unused_fields: tuple[str, ...] = SLIDER_FIELDS + SCALE_FIELDS + SCREENING_FIELDS

    def __str__(self) -> str:
        return self.key

    # What a page asks --------------------------------------------------------------------

    def instruction(self, instructed_score: int) -> str:
        """An attention check's words on its clip and in its caption."""
        raise NotImplementedError

    def score_problem(self, instructed_score: int) -> str | None:
        """Why ``instructed_score`` cannot be a check's in this design; None when it can."""
        if not 0 <= instructed_score <= 100:
            return f"the instructed score must be in 0..100, got {instructed_score}"
        return None

    def check_problems(self, experiment, scores) -> list[str]:
        """Why attention checks asking for ``scores`` cannot be added to ``experiment``."""
        return [p for p in map(self.score_problem, scores) if p]

    def check_score(self, answer: int) -> int:
        """An answer to an attention check on the checks' 0-100 scale, so that one tolerance
        judges every design (docs/designs.md)."""
        return answer

    # Which clips a page shows ------------------------------------------------------------

    def page_conditions(self, experiment):
        """The conditions whose clips a page of this design shows."""
        return experiment.shown_conditions()

    def compared_conditions(self, experiment) -> list[str]:
        """The names of the conditions a report compares, in the experiment's order."""
        return list(experiment.shown_conditions().order_by("pk").values_list("name", flat=True))

    def page_count(self, phrase_count: int, condition_count: int) -> int:
        """The pages drawn for ``phrase_count`` phrases and ``condition_count`` compared
        conditions, before any attention check's page."""
        return phrase_count

    def workload(self, phrase_count: int, condition_count: int, check_count: int) -> Workload:
        """A participant's pages, clips and answers: by default each check is a page of its own
        (a pair page: the check and one other clip; a single-stimulus page: the check alone)."""
        pages = self.page_count(phrase_count, condition_count)
        pages += checks_placed(check_count, pages)
        per_page = len(self.sides) or 1
        return Workload(pages=pages, clips=pages * per_page, answers=pages)

    def draw_pages(self, seed, phrases, conditions, twins, sources=None):
        """``(phrase, condition ids in the order shown)`` per page, drawn from ``seed``:
        ``phrases`` are the participant's phrases in their drawn order, ``conditions`` the
        compared ones, ``twins`` ``{condition: its mismatched twin}`` (speech appropriateness),
        ``sources`` ``{phrase: its mismatch source}`` when the twins show another phrase's
        motion (None: from outside the phrases), so that no participant sees one motion twice.
        A design whose pages show every clip of a phrase (MUSHRA) draws none."""
        raise ValueError(f"no pages to draw for design {self.key!r}")

    def enrolment_pages(self, experiment, order: list[int], seed: int, check_ids) -> dict:
        """The fields of a new participant that say what each page shows: ``phrase_order``,
        ``page_clips``, ``drawn_stimuli`` and ``attention_pages`` (see
        :class:`evaluation.models.Participant`), for the phrases ``order`` drawn for them. By
        default each page's clips are drawn by :meth:`draw_pages` and each check gets a page of
        its own. Raises ValueError naming a clip the design needs and the experiment lacks."""
        order, page_clips = stimulus_pages(self, experiment, order, seed)
        order, page_clips, attention = check_pages(
            seed, order, page_clips, check_ids, partnered=bool(self.sides)
        )
        return {
            "phrase_order": order,
            "page_clips": page_clips,
            "drawn_stimuli": [],
            "attention_pages": attention,
        }

    # The answer --------------------------------------------------------------------------

    def answer_form(self, data, letters: list[str]):
        """The bound form of a submitted page; ``form.stored()`` is what :meth:`store` takes."""
        from evaluation.designs.forms import PageRatingForm

        lowest, highest = self.rating_scale
        return PageRatingForm(data, letters=letters, lowest=lowest, highest=highest)

    def submitted_record(self, view_class, participant, position, clips, form):
        """The server's record of the page with the submitted form joined to it: the scores as
        slider reports (:meth:`PageView.record_submit`)."""
        return view_class.record_submit(
            participant, position, clips, form.scores(), form.sequences()
        )

    def refusal_scores(self, form) -> dict | None:
        """What the viewing rule checks of the submitted answer besides the plays."""
        return form.scores()

    def store(self, participant, position: int, clips: list, page, answer, submitted_at=None):
        """Store page ``position``'s ``answer`` (``{letter: score}`` here) with what the server
        recorded of its ``clips``: a Rating per stimulus, an AttentionAnswer per check's clip."""
        response = _response(participant, position, page, submitted_at)
        seen_clips = list(zip(clips, page.clips, strict=True))
        model("Rating").objects.bulk_create(
            model("Rating")(
                response=response,
                stimulus=clip,
                score=answer[letter],
                play_count=seen.play_count,
                seconds_played=seen.seconds_played,
            )
            for (letter, clip), seen in seen_clips
            if is_stimulus(clip)
        )
        model("AttentionAnswer").objects.bulk_create(
            model("AttentionAnswer")(
                response=response,
                attention_check_id=clip.record_key[1],
                score=self.check_score(answer[letter]),
                play_count=seen.play_count,
                seconds_played=seen.seconds_played,
            )
            for (letter, clip), seen in seen_clips
            if not is_stimulus(clip)
        )

    def rows(self, experiment, population) -> list[dict]:
        """The stored answers as the exports and the report read them."""
        return experiment.rating_rows(population)

    # The simulator ------------------------------------------------------------------------

    def simulated_answer(self, truth, rng, clips, scores: dict | None):
        """What a simulated participant answers on a page of ``clips`` (``(letter, clip)``):
        ``truth`` is :class:`evaluation.analysis.simulation`'s known values, ``scores`` the
        page's drawn scores by condition name (MUSHRA's draw; None otherwise). A check's clip
        gets what it asks for."""
        raise NotImplementedError

    def describe_truth(self, truth) -> str:
        return "means " + ", ".join(f"{n} {m:g}" for n, m in truth.means.items())

    # Readiness and results ----------------------------------------------------------------

    def readiness_problems(self, facts) -> list[str]:
        """What this design needs of an experiment that others do not, one sentence each."""
        return []

    def screening_settings(self, experiment):
        """The screening rules that apply: none, unless the design uses the experiment's."""
        from evaluation.analysis.mushra_report import ScreeningSettings

        return ScreeningSettings()

    @property
    def screens(self) -> bool:
        """Whether the experiment's screening rules apply (the report page's form)."""
        return False

    def report(self, experiment, rows, names, figures, population, who):
        """The report of this design over ``rows``."""
        raise NotImplementedError

    def report_module(self):
        """The analysis module whose ``to_dict`` and ``format_text`` read this design's report."""
        from evaluation.analysis import mushra_report

        return mushra_report

    def export(self, experiment, fmt: str, population, meta) -> tuple[str, str]:
        """``(text, content type)`` of the export ``fmt`` (one of :attr:`formats`)."""
        raise NotImplementedError


def _response(participant, position: int, page, submitted_at):
    return model("Response").objects.create(
        participant=participant,
        phrase_id=participant.phrase_order[position - 1],  # a check's page shows no stimulus
        position=position,
        time_on_page_s=round(page.seconds_shown, 3),
        submitted_at=submitted_at or timezone.now(),
    )


class PairPages(Design):
    """A page of two clips, left and right, and one answer about them (+2 the left much better
    .. -2 the right much better): pairwise preference and speech appropriateness."""

    rating_scale = None
    sides = ("left", "right")
    answers_noun = "Answers"
    clip_template = ""
    answer_template = "evaluation/designs/_pair_answer.html"
    hint_template = "evaluation/designs/_hint_pair.html"

    def instruction(self, instructed_score: int) -> str:
        return "Choose this clip: much better"

    def score_problem(self, instructed_score: int) -> str | None:
        if instructed_score != PAIR_CHECK_SCORE:
            return (
                f"a pair page's check asks for its own clip, much better: its score is "
                f"{PAIR_CHECK_SCORE}, got {instructed_score}"
            )
        return None

    def check_score(self, answer: int) -> int:
        """A pair page's answer read from the check's side (+2 it much better .. -2 the other
        much better) as 25 (a + 2)."""
        return 25 * (answer + 2)

    def answer_form(self, data, letters: list[str]):
        from evaluation.designs.forms import PairAnswerForm

        return PairAnswerForm(data)

    def submitted_record(self, view_class, participant, position, clips, form):
        return view_class.record_of(participant, position, clips)

    def refusal_scores(self, form) -> dict | None:
        return None

    def store(self, participant, position: int, clips: list, page, answer, submitted_at=None):
        """A PairAnswer, or on an attention check's page the check's AttentionAnswer, read from
        its side."""
        (_, left), (_, right) = clips
        seen_left, seen_right = page.clips
        response = _response(participant, position, page, submitted_at)
        for clip, seen, side in ((left, seen_left, 1), (right, seen_right, -1)):
            if not is_stimulus(clip):  # a check's page: its answer is the check's
                model("AttentionAnswer").objects.create(
                    response=response,
                    attention_check_id=clip.record_key[1],
                    score=self.check_score(side * answer),
                    play_count=seen.play_count,
                    seconds_played=seen.seconds_played,
                )
                return
        model("PairAnswer").objects.create(
            response=response,
            left=left,
            right=right,
            answer=answer,
            left_play_count=seen_left.play_count,
            left_seconds_played=seen_left.seconds_played,
            right_play_count=seen_right.play_count,
            right_seconds_played=seen_right.seconds_played,
        )

    def rows(self, experiment, population) -> list[dict]:
        return experiment.pair_rows(population, self.pair_row)

    def pair_row(self, left, right, answer: int) -> dict:
        """What this design adds to a pair row (:meth:`Experiment.pair_rows`)."""
        return {}

    def simulated_answer(self, truth, rng, clips, scores):
        checks = [side for side, (_, clip) in zip((1, -1), clips, strict=True)
                  if not is_stimulus(clip)]  # fmt: skip
        if checks:  # "Choose this clip: much better"
            return 2 * checks[0]
        (_, left), (_, right) = clips
        return self.simulated_pair(truth, rng, left, right)

    def simulated_pair(self, truth, rng, left, right) -> int:
        raise NotImplementedError

    def export(self, experiment, fmt: str, population, meta) -> tuple[str, str]:
        from evaluation.analysis import exports

        rows = self.rows(experiment, population)
        attention = _attention_summary(experiment, population)
        records = exports.pair_records(rows, self.columns, attention)
        if fmt == "csv":
            return exports.to_csv(records, self.columns), "text/csv; charset=utf-8"
        if fmt == "json":
            meta = meta(rows) | {"screening": []}
            return exports.to_json(records, meta, key="answers"), "application/json"
        return self.extra_export(experiment, fmt, rows, attention)

    def extra_export(self, experiment, fmt: str, rows, attention) -> tuple[str, str]:
        """An export of this design's own beyond CSV and JSON (:attr:`formats`)."""
        raise ValueError(f"no {fmt} export of {self.key}")

    columns: Sequence[str] = ()  # the CSV's columns (evaluation.analysis.exports)


def _attention_summary(experiment, population) -> dict:
    """``{participant: their check answers in words}``, judged with the experiment's tolerance."""
    from evaluation.analysis.report_base import attention_outcome

    answers = experiment.attention_rows(population)
    return attention_outcome(answers, experiment.attention_tolerance).summary


# What a pair page's check asks: its own side, much better (on the checks' 0-100 scale).
PAIR_CHECK_SCORE = 100


def stimulus_pages(design: Design, experiment, phrases: list[int], seed: int):
    """``(phrase per page, stimulus pks per page)`` for the participant shown ``phrases``, as
    ``design.draw_pages`` draws them. Raises ValueError naming a missing clip."""
    shown = list(experiment.shown_conditions().values_list("pk", flat=True))
    twins = dict(
        experiment.conditions.filter(matched__isnull=False).values_list("matched_id", "pk")
    )
    stimuli = {
        (phrase, condition): pk
        for phrase, condition, pk in model("Stimulus")
        .objects.filter(phrase_id__in=phrases)
        .values_list("phrase_id", "condition_id", "pk")
    }
    # Twins of mismatched motion show a phrase's source's motion: the draw keeps them apart.
    motion = experiment.conditions.filter(mismatch="motion").exists()  # Condition.Mismatch
    sources = dict(experiment.phrases.values_list("pk", "mismatch_source_id")) if motion else {}
    pages = design.draw_pages(seed, phrases, shown, twins, sources)
    try:
        return [p for p, _ in pages], [[stimuli[(p, c)] for c in cs] for p, cs in pages]
    except KeyError as missing:
        phrase_id, condition_id = missing.args[0]
        key = model("Phrase").objects.get(pk=phrase_id).key
        name = experiment.conditions.get(pk=condition_id).name
        raise ValueError(
            f"phrase {key!r} has no clip of condition {name!r}: the experiment is not ready"
        ) from None


def check_pages(
    seed: int, phrases: list[int], pages: list[list], check_ids: Sequence[int], partnered: bool
) -> tuple[list[int], list[list], dict[str, int]]:
    """``phrases`` and ``pages`` (stimulus pks per page) with a page of its own for each
    attention check (as many as there are pages at most), put at positions drawn from ``seed``;
    and ``{str(position): check id}`` of those pages.

    A check page belongs to a page drawn among the others (its phrase, so the check's clip is
    that phrase's padded copy): ``partnered`` (a pair page), the check's clip ``{"check": id}``
    and one of that page's clips, sides drawn; else the check's clip alone."""
    rng = random.Random(f"{seed}:checks")
    chosen = rng.sample(sorted(check_ids), checks_placed(len(check_ids), len(pages)))
    hosts = rng.sample(range(len(pages)), len(chosen))
    phrases, pages = list(phrases), [list(page) for page in pages]
    inserted = []
    for check, host in zip(chosen, hosts, strict=True):
        clips = [{"check": check}]
        if partnered:
            clips.append(rng.choice(pages[host]))
            rng.shuffle(clips)
        inserted.append((phrases[host], clips))
    for phrase, clips in inserted:
        position = rng.randrange(len(pages) + 1)
        phrases.insert(position, phrase)
        pages.insert(position, clips)
    attention = {
        str(i): page[j]["check"]
        for i, page in enumerate(pages, start=1)
        for j in range(len(page))
        if isinstance(page[j], dict)
    }
    return phrases, pages, attention


def attention_pages(seed: int, page_count: int, check_ids: Sequence[int]) -> dict[str, int]:
    """Where a participant meets the attention checks on pages of their own phrase's clips
    (MUSHRA): ``{str(position): check id}``.

    Each check goes on its own page drawn from ``seed`` (as many checks as there are pages at
    most; which ones when fewer pages, drawn too). ``check_ids`` is sorted first, so the result
    depends only on the seed, the page count and the set of ids. Keys are strings (JSON's).
    """
    rng = random.Random(f"{seed}:attention")
    checks = sorted(check_ids)
    chosen = rng.sample(checks, checks_placed(len(checks), page_count))
    positions = rng.sample(range(1, page_count + 1), len(chosen))
    return {str(position): check for position, check in zip(positions, chosen, strict=True)}


def design_seed(seed: int) -> int:
    """The seed of a participant's design draw, from their order seed."""
    return random.Random(f"{seed}:design").randrange(2**32)


def listing(names: list[str]) -> str:
    """``'a'``, ``'a' and 'b'``, ``'a', 'b' and 'c'``: names in a sentence."""
    quoted = [repr(name) for name in names]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " and " + quoted[-1]
