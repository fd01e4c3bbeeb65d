"""``manage.py simulate_participants SLUG [--n 20] [--seed 0] [--mean NAME=SCORE ...]``.

Adds completed SIMULATED participants (``Participant.simulated``) with pages, plays, sliders,
responses and ratings or answers, so that the report can be seen at once on the demo. See
evaluation.analysis.simulation for how they answer, with known truths, in each design:
MUSHRA scores around the condition means; pairwise answers with Bradley-Terry strengths from
those means; speech-appropriateness answers with each condition's known preference for its
matched clip; single-stimulus categories from the means' scores.
"""

from datetime import timedelta

import numpy as np

from django.core.management.base import BaseCommand, CommandError
from django.db import transaction
from django.utils import timezone

from evaluation.analysis import simulation
from evaluation.analysis.simulation import condition_means, simulate_pages
from evaluation.models import (
    AttentionAnswer,
    ClipEvent,
    Condition,
    Experiment,
    PageView,
    PairAnswer,
    Participant,
    Rating,
    Response,
    SliderValue,
    Stimulus,
    ordering,
)

PLAY_SLACK_S = 0.3  # each simulated play lasts its clip and this much more


def mean_option(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name, float(value)
    except ValueError:
        raise CommandError(f"--mean takes NAME=SCORE, got {text!r}") from None


class Command(BaseCommand):
    help = (
        "Add N simulated participants (marked simulated, never people) who rate every page with "
        "known condition means, for the demo's report."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument("--n", type=int, default=20, help="participants to add (default 20)")
        parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        parser.add_argument(
            "--mean",
            action="append",
            default=[],
            metavar="NAME=SCORE",
            help="a condition's mean score (repeatable); defaults: ground_truth 69, rnn 55, "
            "random_rnn 47, encoder_decoder 38, else by role (reference 69, system 50, anchor 20)",
        )
        parser.add_argument(
            "--low-reference",
            type=int,
            default=None,
            help="how many of them score the reference 45 points lower (default 2, or --n if "
            "smaller, as the two raters the study removed)",
        )
        parser.add_argument(
            "--noise-sd", type=float, default=12.0, help="SD of each rating (default 12)"
        )

    def handle(self, *args, **options):
        experiment = Experiment.objects.filter(slug=options["slug"]).first()
        if experiment is None:
            raise CommandError(f"no experiment with slug {options['slug']!r}")
        if options["low_reference"] is None:
            options["low_reference"] = min(2, options["n"])
        if options["n"] < 1 or not 0 <= options["low_reference"] <= options["n"]:
            raise CommandError("--n must be at least 1 and --low-reference between 0 and --n")
        conditions = list(experiment.shown_conditions().values_list("name", "role"))
        try:
            means = condition_means(conditions, dict(map(mean_option, options["mean"])))
        except ValueError as error:
            raise CommandError(str(error)) from None
        if not experiment.phrases.exists():
            raise CommandError(f"experiment {experiment.slug!r} has no phrases")
        references = [name for name, role in conditions if role == Condition.Role.REFERENCE]
        rng = np.random.default_rng(options["seed"])
        if experiment.design != Experiment.Design.MUSHRA:
            truth = _Truth(experiment, conditions, means)
            with transaction.atomic():
                for k in range(options["n"]):
                    start = timezone.now() - timedelta(hours=options["n"] - k)
                    try:
                        add_designed_participant(experiment, truth, rng, start)
                    except ValueError as error:  # a clip the design needs is missing
                        raise CommandError(f"{experiment.slug}: {error}") from None
            self.stdout.write(
                f"Added {options['n']} SIMULATED participants to {experiment.slug!r} "
                f"({experiment.design}: {truth.describe()})."
            )
            return
        with transaction.atomic():
            for k in range(options["n"]):
                pages = simulate_pages(
                    rng,
                    means,
                    references[0] if references else None,
                    experiment.pages_per_participant(),
                    low_reference=k < options["low_reference"],
                    noise_sd=options["noise_sd"],
                )
                start = timezone.now() - timedelta(hours=options["n"] - k)
                add_participant(experiment, pages, int(rng.integers(2**62)), start)
        self.stdout.write(
            f"Added {options['n']} SIMULATED participants to {experiment.slug!r} "
            f"(means {', '.join(f'{n} {m:g}' for n, m in means.items())})."
        )


class _Truth:
    """What simulated participants of a design other than MUSHRA answer from (all known)."""

    def __init__(self, experiment: Experiment, conditions: list, means: dict):
        self.design = experiment.design
        self.means = means
        self.strengths = simulation.strengths_from_means(means)
        self.matched = simulation.matched_preferences(conditions)

    def describe(self) -> str:
        if self.design == Experiment.Design.PAIRWISE:
            return "strengths " + ", ".join(f"{n} {s:+.2f}" for n, s in self.strengths.items())
        if self.design == Experiment.Design.APPROPRIATENESS:
            return "matched preferred " + ", ".join(f"{n} {p:g}" for n, p in self.matched.items())
        return "means " + ", ".join(f"{n} {m:g}" for n, m in self.means.items())

    def answer(self, rng, clips) -> int:
        """A pair page's answer (+2 .. -2, positive for the left clip A)."""
        (_, left), (_, right) = clips
        if self.design == Experiment.Design.PAIRWISE:
            names = left.condition.name, right.condition.name
            return simulation.pair_answer(rng, self.strengths, *names)
        matched_left = left.condition.matched_id is None
        condition = (left if matched_left else right).condition.name
        score = simulation.matched_score(rng, self.matched[condition])
        return score if matched_left else -score

    def category(self, rng, stimulus) -> int:
        """A single-stimulus page's category, 1 (Bad) .. 5 (Excellent)."""
        score = self.means[stimulus.condition.name] + rng.normal(0.0, 12.0)
        return simulation.category_for(score)


def add_designed_participant(experiment: Experiment, truth: _Truth, rng, start) -> Participant:
    """A completed simulated participant of a design other than MUSHRA, enrolled as a person is
    (pages drawn by ordering.design_pages), whose every page the server saw played and answered."""
    participant = Participant.enrol(
        experiment, {}, "simulated (manage.py simulate_participants)",
        seed=int(rng.integers(2**62)), simulated=True, consented_at=start,
        instructions_read_at=start + timedelta(seconds=30),
    )  # fmt: skip
    moment = start + timedelta(seconds=60)
    for position in range(1, participant.page_count + 1):
        clips = participant.clips_at(position)
        view = PageView.objects.create(
            participant=participant, position=position, first_shown_at=moment
        )
        moment, played = _played(view, clips, moment)
        moment += timedelta(seconds=float(rng.uniform(2, 8)))
        response = Response.objects.create(
            participant=participant, phrase_id=participant.phrase_order[position - 1],
            position=position, submitted_at=moment,
            time_on_page_s=round((moment - view.first_shown_at).total_seconds(), 3),
        )  # fmt: skip
        checks = [(c, seconds) for (_, c), seconds in zip(clips, played, strict=True)
                  if not isinstance(c, Stimulus)]  # fmt: skip
        if checks:  # an attention check's page: a simulated participant does as it says
            ((check, seconds),) = checks
            AttentionAnswer.objects.create(
                response=response, attention_check_id=check.record_key[1],
                score=check.instructed_score, play_count=1, seconds_played=seconds,
            )  # fmt: skip
        elif experiment.shows_pairs:
            (_, left), (_, right) = clips
            PairAnswer.objects.create(
                response=response, left=left, right=right, answer=truth.answer(rng, clips),
                left_play_count=1, left_seconds_played=played[0], right_play_count=1,
                right_seconds_played=played[1],
            )  # fmt: skip
        else:
            (_, stimulus), seconds = clips[0], played[0]
            category = truth.category(rng, stimulus)
            SliderValue.objects.create(page_view=view, stimulus=stimulus, value=category, seq=3)
            Rating.objects.create(
                response=response, stimulus=stimulus, score=category, play_count=1,
                seconds_played=seconds,
            )  # fmt: skip
        moment += timedelta(seconds=2)
    participant.pages_done = participant.page_count
    participant.completed_at = moment
    participant.save(update_fields=["pages_done", "completed_at"])
    return participant


def _played(view: PageView, clips: list, moment) -> tuple:
    """Record one whole play of each of ``clips`` in turn from ``moment`` (start and end events
    numbered 1, 2, 4, 5, ...: a slider report may take every third number); returns the moment
    after and each clip's seconds played."""
    played = []
    for k, (_, clip) in enumerate(clips):  # a stimulus or an attention check's clip
        moment += timedelta(seconds=0.5)
        ClipEvent.objects.create(
            page_view=view, play=1, kind="start", at=moment, seq=3 * k + 1,
            client_ms=moment.timestamp() * 1000, **clip.event_fields(),
        )  # fmt: skip
        seconds = clip.duration_s + PLAY_SLACK_S
        moment += timedelta(seconds=seconds)
        ClipEvent.objects.create(
            page_view=view, play=1, kind="end", at=moment, seq=3 * k + 2,
            client_ms=moment.timestamp() * 1000, covered_s=clip.duration_s,
            **clip.event_fields(),
        )  # fmt: skip
        played.append(seconds)
    return moment, played


def add_participant(experiment: Experiment, pages: list, seed: int, start) -> Participant:
    """A completed simulated participant whose pages the server saw played and rated."""
    phrase_ids = list(experiment.phrases.values_list("pk", flat=True))
    participant = Participant.objects.create(
        experiment=experiment,
        consented_at=start,
        instructions_read_at=start + timedelta(seconds=30),
        phrase_order=ordering.phrase_order(seed, phrase_ids, len(pages)),
        order_seed=seed,
        user_agent="simulated (manage.py simulate_participants)",
        simulated=True,
    )
    moment = start + timedelta(seconds=60)
    for position, page in enumerate(pages, start=1):
        view = PageView.objects.create(
            participant=participant, position=position, first_shown_at=moment
        )
        clips = participant.clips_at(position)
        moment, played = _played(view, clips, moment)
        ratings = []
        for k, ((_, stimulus), seconds) in enumerate(zip(clips, played, strict=True)):
            score = page.scores[stimulus.condition.name]
            SliderValue.objects.create(
                page_view=view, stimulus=stimulus, value=score, seq=3 * k + 3, set_at=moment
            )
            ratings.append(
                Rating(stimulus=stimulus, score=score, play_count=1, seconds_played=seconds)
            )
        moment += timedelta(seconds=page.extra_s)
        response = Response.objects.create(
            participant=participant,
            phrase=clips[0][1].phrase,
            position=position,
            submitted_at=moment,
            time_on_page_s=round((moment - view.first_shown_at).total_seconds(), 3),
        )
        for rating in ratings:
            rating.response = response
        Rating.objects.bulk_create(ratings)
        moment += timedelta(seconds=2)
    participant.pages_done = len(pages)
    participant.completed_at = moment
    participant.save(update_fields=["pages_done", "completed_at"])
    return participant
