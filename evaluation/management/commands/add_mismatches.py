"""``manage.py add_mismatches SLUG [--seed N] [--redraw] [--speech] [--corpus DIR]``: a speech
appropriateness experiment's mismatched clips (:mod:`evaluation.clips.mismatches`).

Draws each phrase's mismatch source once (``--redraw`` draws again and makes those clips anew),
adds each compared condition's ``<name>_mismatched`` twin (another phrase's motion over this
phrase's speech; ``--speech``: this phrase's motion over another's speech), and queues a clip
task per phrase and twin; a task worker (``manage.py db_worker``) renders them and publishes
each phrase's new clips, padded with its others. The phrase at the end of the order of lengths
takes its source from the corpus (``--corpus``, default the project's).
"""

from pathlib import Path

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
        parser.add_argument(
            "--speech", action="store_true",
            help="mismatched speech: each phrase's own motion over another phrase's speech "
            "(default: mismatched motion, another phrase's motion over this phrase's speech)",
        )  # fmt: skip
        parser.add_argument(
            "--corpus", type=Path, default=None,
            help="the corpus whose utterances serve the phrase no other phrase can "
            "(default: the project's, synthesis.paths.corpus_dir)",
        )  # fmt: skip

    def handle(self, *args, slug, seed, redraw, speech, corpus, **options):
        experiment = Experiment.objects.filter(slug=slug).first()
        if experiment is None:
            raise CommandError(f"no experiment with the slug {slug!r}")
        try:
            added = add_mismatches(
                experiment, seed=seed, redraw=redraw, speech=speech, corpus=corpus
            )
        except MismatchError as error:
            raise CommandError(str(error)) from None
        self.stdout.write(added.summary())
