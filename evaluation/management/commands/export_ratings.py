"""``manage.py export_ratings SLUG [--format csv|json|mushra] [--out FILE] [--include-simulated]``."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evaluation.models import Experiment
from evaluation.results import downloads


class Command(BaseCommand):
    help = (
        "Write every rating of an experiment as long CSV, JSON or webMUSHRA's mushra.csv, with "
        "who the experiment's screening excludes. Simulated participants are left out unless "
        "--include-simulated."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument(
            "--format", choices=downloads.FORMATS, default="csv", help="output format (default csv)"
        )
        parser.add_argument("--out", type=Path, help="file to write (default: standard output)")
        parser.add_argument(
            "--include-simulated",
            action="store_true",
            help="also export simulated participants (marked in the simulated column)",
        )

    def handle(self, *args, **options):
        experiment = Experiment.objects.filter(slug=options["slug"]).first()
        if experiment is None:
            raise CommandError(f"no experiment with slug {options['slug']!r}")
        download = downloads.export(experiment, options["format"], options["include_simulated"])
        if options["out"] is None:
            self.stdout.write(download.text, ending="")
        else:
            options["out"].write_text(download.text, encoding="utf-8")
            self.stderr.write(f"Wrote {options['out']}")
