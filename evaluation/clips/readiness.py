"""Whether an experiment is ready to open, and if not, what is missing.

:func:`problems` is the rule, a plain function over plain facts (:class:`ExperimentFacts`), tested
without a database; :func:`check` gathers the facts of a stored experiment and applies it. The
admin shows the result on the experiment's page and refuses to open an experiment that has any.

A **live** experiment (open, or answered by anyone) is judged by the phrases participants can
draw: a phrase whose clips are not all stored yet reaches nobody until they are
(``Phrase.objects.ready_for``), so it is no reason to call the experiment not ready;
:func:`notes` says that it is being prepared instead.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from evaluation.clips import rules
from evaluation.designs import DEFAULT, DESIGNS
from evaluation.designs.base import listing

# A page labels its clips A to Z: the conditions, and one attention check on some pages.
MAX_CLIPS_PER_PAGE = 26
# Both ways in: the upload page, and clips made here from text or motion files.
NO_PHRASES = (
    "It has no phrases: upload clips (Upload clips, at the top of this page) or make them from "
    'text or motion files (the link "Make clips from text or motion files" below).'
)


@dataclass(frozen=True)
class ClipFacts:
    """What the rule needs to know of one stored clip."""

    frame_count: int  # of its MP4
    has_webm: bool
    has_poster: bool


@dataclass(frozen=True)
class ExperimentFacts:
    scale: str  # a key of stimuli.scales.SCALES
    conditions: list[tuple[str, str]]  # (name, role) in the experiment's order
    # {phrase key: {condition name: its clip}}; a condition without a clip is absent.
    phrases: Mapping[str, Mapping[str, ClipFacts]] = field(default_factory=dict)
    reference_rule_on: bool = False  # a screening rule that reads the reference is switched on
    anchor_rule_on: bool = False  # BS.1534-3's anchor rule is switched on
    attention_checks: int = 0
    design: str = DEFAULT  # a key of evaluation.designs.DESIGNS: its own rules apply
    # Speech appropriateness: {twin's name: the name of the condition it is the mismatch of}.
    twins: Mapping[str, str] = field(default_factory=dict)
    # Speech appropriateness: the keys of the phrases with no mismatch source drawn.
    undrawn: list[str] = field(default_factory=list)
    # Open, or answered by anyone: participants draw only the phrases with all their clips.
    live: bool = False
    # The keys of the phrases with clip tasks still to finish (queued, rendering or rendered).
    rendering: frozenset[str] = frozenset()


def problems(facts: ExperimentFacts) -> list[str]:
    """Every reason the experiment cannot be opened, one sentence each; [] when it is ready.

    In a live experiment the phrases still waiting for clips (:func:`incomplete`) are left out:
    nobody draws them until they have all their clips."""
    found = _condition_problems(facts)
    if not facts.phrases:
        found.append(NO_PHRASES)
    if facts.live and facts.phrases:
        waiting = incomplete(facts)
        facts = replace(
            facts,
            phrases={k: v for k, v in facts.phrases.items() if k not in waiting},
            undrawn=[k for k in facts.undrawn if k not in waiting],
        )
        if not facts.phrases:
            found.append(
                "No phrase has a clip of every condition yet, so nobody can enrol: wait for "
                "the clips being made, or upload them."
            )
    found += DESIGNS[facts.design].readiness_problems(facts)
    names = [name for name, _ in facts.conditions]
    for key, clips in facts.phrases.items():
        found += _phrase_problems(key, clips, names)
    return found


def incomplete(facts: ExperimentFacts) -> list[str]:
    """The keys of the phrases that lack a clip of some condition."""
    names = [name for name, _ in facts.conditions]
    return [key for key, clips in facts.phrases.items() if any(n not in clips for n in names)]


def notes(facts: ExperimentFacts) -> list[str]:
    """What a live experiment's researcher should know of its phrases still waiting for clips,
    one sentence each: none of them is a reason not to be ready (:func:`problems`)."""
    if not facts.live:
        return []
    waiting = incomplete(facts)
    rendering = [key for key in waiting if key in facts.rendering]
    stuck = [key for key in waiting if key not in facts.rendering]
    found = []
    if rendering:
        found.append(
            f"{len(rendering)} phrase(s) ({listing(rendering)}) are being prepared: they reach "
            "participants who enrol after all of their clips are published; participants "
            "enrolled before keep the pages they were drawn."
        )
    if stuck:
        found.append(
            f"Phrase(s) {listing(stuck)} lack a clip of some condition and no clip task is "
            "making one: no participant gets them until their clips are stored (upload them, "
            "or retry their failed tasks on the clip tasks page)."
        )
    return found


def _condition_problems(facts: ExperimentFacts) -> list[str]:
    if not facts.conditions:
        return ["It has no conditions: add at least one (name and role) below."]
    found = []
    # A mismatched twin has its condition's role, but is compared with it, not counted.
    shown = [(name, role) for name, role in facts.conditions if name not in facts.twins]
    count = {role: sum(r == role for _, r in shown) for role in ("reference", "anchor")}
    if count["reference"] > 1:
        found.append(
            f"{count['reference']} conditions have the role reference; "
            "the report and the screening rules need exactly one."
        )
    needs_reference = []
    if facts.scale == "bs1534":
        needs_reference.append("the BS.1534 scale")
    if facts.reference_rule_on:
        needs_reference.append("the screening rule that reads the reference")
    if needs_reference and count["reference"] == 0:
        found.append(
            f"No condition has the role reference, which {' and '.join(needs_reference)} needs."
        )
    if facts.anchor_rule_on and count["anchor"] != 1:
        found.append(
            f"{count['anchor']} conditions have the role anchor; "
            "BS.1534-3's anchor rule needs exactly one."
        )
    clips_per_page = len(shown) + (1 if facts.attention_checks else 0)
    if clips_per_page > MAX_CLIPS_PER_PAGE:
        found.append(
            f"A page would show {clips_per_page} clips (conditions and an attention check); "
            f"the letters A-Z allow {MAX_CLIPS_PER_PAGE}."
        )
    return found


def _phrase_problems(key: str, clips: Mapping[str, ClipFacts], names: list[str]) -> list[str]:
    found = []
    missing = [name for name in names if name not in clips]
    if missing:
        found.append(f"Phrase {key!r} has no clip for {listing(missing)}.")
    if not clips:
        return found
    if problem := rules.length_problem({n: clip.frame_count for n, clip in clips.items()}):
        found.append(f"Phrase {key!r}: {problem}.")
    # A WebM or poster for some clips of a page and not others would set those clips apart.
    for kind, label in (("has_webm", "a WebM"), ("has_poster", "a poster")):
        with_it = [name for name, clip in clips.items() if getattr(clip, kind)]
        if with_it and len(with_it) != len(clips):
            without = [name for name in clips if name not in with_it]
            found.append(
                f"In phrase {key!r} {listing(with_it)} have {label}, {listing(without)} not."
            )
    return found


def facts_of(experiment) -> ExperimentFacts:
    """The facts of a stored ``experiment`` (an unsaved one has no conditions or phrases)."""
    from evaluation.models import ClipJob, Stimulus  # the rule above needs no Django

    conditions, phrases, twins, undrawn, rendering, answered = [], {}, {}, [], frozenset(), False
    if experiment.pk is not None:
        answered = experiment.has_responses()
        waiting = [ClipJob.Status.QUEUED, ClipJob.Status.RUNNING, ClipJob.Status.RENDERED]
        rendering = frozenset(
            experiment.clip_jobs.filter(status__in=waiting).values_list("phrase__key", flat=True)
        )
        conditions = list(experiment.conditions.values_list("name", "role"))
        twins = dict(
            experiment.conditions.filter(matched__isnull=False).values_list("name", "matched__name")
        )
        phrases = {key: {} for key in experiment.phrases.values_list("key", flat=True)}
        # A phrase's source is another phrase or, for the longest, a corpus utterance.
        undrawn = [
            key
            for key, outside in experiment.phrases.filter(mismatch_source__isnull=True).values_list(
                "key", "mismatch_outside"
            )
            if not outside
        ]
        stimuli = Stimulus.objects.filter(phrase__experiment=experiment).values_list(
            "phrase__key", "condition__name", "frame_count", "webm", "poster"
        )
        for key, name, frame_count, webm, poster in stimuli:
            phrases[key][name] = ClipFacts(frame_count, bool(webm), bool(poster))
    return ExperimentFacts(
        scale=experiment.scale,
        conditions=conditions,
        phrases=phrases,
        reference_rule_on=(
            experiment.screen_study_threshold is not None or experiment.screen_bs1534_reference
        ),
        anchor_rule_on=experiment.screen_bs1534_anchor,
        attention_checks=experiment.attention_checks.count() if experiment.pk else 0,
        design=experiment.design,
        twins=twins,
        undrawn=undrawn,
        live=experiment.is_open or answered,
        rendering=rendering,
    )


def check(experiment) -> list[str]:
    """:func:`problems` of a stored experiment."""
    return problems(facts_of(experiment))


def check_notes(experiment) -> list[str]:
    """:func:`notes` of a stored experiment."""
    return notes(facts_of(experiment))
