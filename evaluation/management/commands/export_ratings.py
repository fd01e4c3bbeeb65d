"""``manage.py export_ratings SLUG [--format csv|json|mushra|paired] [--out FILE] [--simulated]
[--in-progress]``: the formats that fit the experiment's design (``downloads.DESIGN_FORMATS``)."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evaluation.models import Experiment
from evaluation.results import downloads


class Command(BaseCommand):
    help = (
        "Write every rating of an experiment as long CSV, JSON or webMUSHRA's mushra.csv, with "
        "who the experiment's screening excludes (pairwise and speech-appropriateness "
        "experiments: every answer as long CSV or JSON, pairwise also as webMUSHRA's "
        "paired_comparison.csv with --format paired). It covers people who completed the survey, as "
        "the report does; --simulated and --in-progress add simulated participants and people "
        "still taking the survey."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument(
            "--format", choices=downloads.FORMATS, default="csv", help="output format (default csv)"
        )
        parser.add_argument("--out", type=Path, help="file to write (default: standard output)")
        downloads.add_population_arguments(parser)

    def handle(self, *args, **options):
        experiment = Experiment.objects.filter(slug=options["slug"]).first()
        if experiment is None:
            raise CommandError(f"no experiment with slug {options['slug']!r}")
        population = downloads.population_of(options)
        try:
            download = downloads.export(experiment, options["format"], population)
        except downloads.FormatUnfit as error:
            raise CommandError(str(error)) from error
        if options["out"] is None:
            self.stdout.write(download.text, ending="")
        else:
            options["out"].write_text(download.text, encoding="utf-8")
            self.stderr.write(f"Wrote {options['out']}: {population.describe()}")
