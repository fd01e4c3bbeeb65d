"""``manage.py simulate_participants SLUG [--n 20] [--seed 0] [--mean NAME=SCORE ...]``.

Adds completed SIMULATED participants (``Participant.simulated``) with pages, plays, sliders,
responses and ratings, so that the report can be seen at once on the demo. See
evaluation.analysis.simulation for how scores are drawn.
"""

from datetime import timedelta

import numpy as np

from django.core.management.base import BaseCommand, CommandError
from django.db import transaction
from django.utils import timezone

from evaluation.analysis.simulation import condition_means, simulate_pages
from evaluation.models import (
    ClipEvent,
    Condition,
    Experiment,
    PageView,
    Participant,
    Rating,
    Response,
    SliderValue,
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
        conditions = list(experiment.conditions.values_list("name", "role"))
        try:
            means = condition_means(conditions, dict(map(mean_option, options["mean"])))
        except ValueError as error:
            raise CommandError(str(error)) from None
        if not experiment.phrases.exists():
            raise CommandError(f"experiment {experiment.slug!r} has no phrases")
        references = [name for name, role in conditions if role == Condition.Role.REFERENCE]
        rng = np.random.default_rng(options["seed"])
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
        ratings = []
        for seq, (_, stimulus) in enumerate(clips):
            moment += timedelta(seconds=0.5)
            ClipEvent.objects.create(
                page_view=view, stimulus=stimulus, play=1, kind="start", at=moment,
                seq=3 * seq + 1, client_ms=moment.timestamp() * 1000,
            )  # fmt: skip
            played_s = stimulus.duration_s + PLAY_SLACK_S
            moment += timedelta(seconds=played_s)
            ClipEvent.objects.create(
                page_view=view, stimulus=stimulus, play=1, kind="end", at=moment,
                seq=3 * seq + 2, client_ms=moment.timestamp() * 1000,
                covered_s=stimulus.duration_s,
            )  # fmt: skip
            score = page.scores[stimulus.condition.name]
            SliderValue.objects.create(
                page_view=view, stimulus=stimulus, value=score, seq=3 * seq + 3, set_at=moment
            )
            ratings.append(
                Rating(stimulus=stimulus, score=score, play_count=1, seconds_played=played_s)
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
