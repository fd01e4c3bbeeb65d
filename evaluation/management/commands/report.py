"""``manage.py report SLUG [--json] [--simulated] [--in-progress]``: the experiment's results
report in the terminal, over the participants the report page covers by default, for its
design (MUSHRA, pairwise preference, speech appropriateness, single stimulus)."""

import json

from django.core.management.base import BaseCommand, CommandError

from evaluation.models import Experiment
from evaluation.results import downloads


class Command(BaseCommand):
    help = (
        "Print an experiment's results report for its design: for MUSHRA and single-stimulus "
        "ratings per-condition figures, every pair of conditions, the condition model and (MUSHRA) "
        "the screening, before and after; for pairwise preference every pair and the "
        "Bradley-Terry strengths; for speech appropriateness each condition's MAS and every pair."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument("--json", action="store_true", help="print the report as JSON")
        downloads.add_population_arguments(parser)

    def handle(self, *args, **options):
        experiment = Experiment.objects.filter(slug=options["slug"]).first()
        if experiment is None:
            raise CommandError(f"no experiment with slug {options['slug']!r}")
        report = downloads.report(
            experiment, figures=False, population=downloads.population_of(options)
        )
        if options["json"]:
            data = {"experiment": experiment.slug, "design": experiment.design}
            data |= downloads.report_dict(report)
            self.stdout.write(json.dumps(data, indent=2))
        else:
            self.stdout.write(f"{experiment.title} ({experiment.slug})")
            self.stdout.write(downloads.report_text(report), ending="")
