"""``manage.py add_mismatches SLUG [--seed N] [--redraw]``: a speech appropriateness
experiment's mismatched clips (:mod:`evaluation.clips.mismatches`).

Draws each phrase's mismatch source once (``--redraw`` draws again and makes those clips anew),
adds each compared condition's ``<name>_mismatched`` twin, and queues a clip task per phrase and
twin; a task worker (``manage.py db_worker``) renders them and publishes each phrase's new clips,
padded with its others.
"""

from django.core.management.base import BaseCommand, CommandError

from evaluation.clips.mismatches import DEFAULT_SEED, MismatchError, add_mismatches
from evaluation.models import Experiment


class Command(BaseCommand):
    help = "Queue the mismatched clips of a speech appropriateness experiment."

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument(
            "--seed", type=int, default=DEFAULT_SEED,
            help="seeds the draw of each phrase's mismatch source (default %(default)s)",
        )  # fmt: skip
        parser.add_argument(
            "--redraw", action="store_true",
            help="draw every phrase's mismatch source again and make its mismatched clips anew",
        )  # fmt: skip

    def handle(self, *args, slug, seed, redraw, **options):
        experiment = Experiment.objects.filter(slug=slug).first()
        if experiment is None:
            raise CommandError(f"no experiment with the slug {slug!r}")
        try:
            added = add_mismatches(experiment, seed=seed, redraw=redraw)
        except MismatchError as error:
            raise CommandError(str(error)) from None
        self.stdout.write(added.summary())
