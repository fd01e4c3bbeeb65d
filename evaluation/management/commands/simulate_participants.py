"""``manage.py simulate_participants SLUG [--n 20] [--seed 0] [--mean NAME=SCORE ...]``.

Adds completed SIMULATED participants (``Participant.simulated``) with pages, plays, sliders,
responses and ratings or answers, so that the report can be seen at once on the demo. They are
enrolled and their answers stored by the survey's own functions (:mod:`evaluation.actions`,
:class:`evaluation.models.PageView`'s reports), with the moments the simulation gives them. See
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

from evaluation import actions
from evaluation.analysis import simulation
from evaluation.analysis.simulation import condition_means, simulate_pages
from evaluation.models import Condition, Experiment, PageView, Participant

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
        truth = Truth(means, conditions)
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
                try:
                    add_participant(experiment, truth, pages, rng, start)
                except ValueError as error:  # a clip the design needs is missing
                    raise CommandError(f"{experiment.slug}: {error}") from None
        self.stdout.write(
            f"Added {options['n']} SIMULATED participants to {experiment.slug!r} "
            f"({experiment.design}: {experiment.design_kind.describe_truth(truth)})."
        )


class Truth:
    """What simulated participants answer from, all known: the conditions' ``means`` (0-100),
    their Bradley-Terry ``strengths`` and each condition's preference for its ``matched`` clip
    (:mod:`evaluation.analysis.simulation`); each design reads what it needs."""

    def __init__(self, means: dict, conditions: list):
        self.means = means
        self.strengths = simulation.strengths_from_means(means)
        self.matched = simulation.matched_preferences(conditions)


def add_participant(experiment: Experiment, truth: Truth, pages: list, rng, start) -> Participant:
    """A completed simulated participant, enrolled as a person is (:func:`actions.enrol`),
    whose every page the server saw shown, played and answered by the page's own reports
    (:class:`PageView`), and stored by :func:`actions.store_answer`; ``pages`` are MUSHRA's
    drawn scores and seconds per page (:func:`simulate_pages`), read by the design that uses
    them."""
    participant = actions.enrol(
        experiment, {}, "simulated (manage.py simulate_participants)",
        seed=int(rng.integers(2**62)), simulated=True, consented_at=start,
        instructions_read_at=start + timedelta(seconds=30),
    )  # fmt: skip
    design = experiment.design_kind
    moment = start + timedelta(seconds=60)
    for position in range(1, participant.page_count + 1):
        drawn = pages[(position - 1) % len(pages)]
        clips = participant.clips_at(position)
        view = PageView.show(participant, position, at=moment)
        moment = _played(view, clips, moment)
        answer = design.simulated_answer(truth, rng, clips, drawn.scores)
        moment += timedelta(seconds=drawn.extra_s)
        _answered(view, clips, answer, moment)
        record = view.record(clips, now=moment)
        actions.store_answer(participant, position, clips, record, answer, submitted_at=moment)
        moment += timedelta(seconds=2)
    participant.refresh_from_db()
    return participant


def _played(view: PageView, clips: list, moment):
    """Report one whole play of each of ``clips`` in turn from ``moment`` (start and end reports
    numbered 1, 2, 4, 5, ...: a slider report takes every third number); returns the moment
    after."""
    for k, (_, clip) in enumerate(clips):  # a stimulus or an attention check's clip
        moment += timedelta(seconds=0.5)
        view.record_play(clip, "start", 1, 3 * k + 1, moment.timestamp() * 1000, at=moment)
        moment += timedelta(seconds=clip.duration_s + PLAY_SLACK_S)
        view.record_play(
            clip, "end", 1, 3 * k + 2, moment.timestamp() * 1000, clip.duration_s, at=moment
        )
    return moment


def _answered(view: PageView, clips: list, answer, moment) -> None:
    """Report the page's answer as its script does: each clip's score as a slider report, or a
    pair page's one answer."""
    if isinstance(answer, dict):
        for k, (letter, clip) in enumerate(clips):
            view.record_slider(clip, answer[letter], 3 * k + 3, at=moment)
    else:
        view.record_answer(answer, 3 * len(clips) + 1, at=moment)
