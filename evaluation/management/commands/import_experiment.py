"""``manage.py import_experiment MANIFEST.json [--open] [--replace] [--owner USERNAME]``: store
an experiment."""

from pathlib import Path

from django.contrib.auth import get_user_model
from django.core.management.base import BaseCommand, CommandError

from evaluation.clips.importing import ImportRefused, import_experiment
from evaluation.designs import DESIGNS
from stimuli.manifest import ManifestError, read_manifest


class Command(BaseCommand):
    help = (
        "Create an experiment (conditions, phrases, stimuli) from a JSON manifest, copying its "
        "media into MEDIA_ROOT under opaque names. All or nothing. Prints the participant link."
    )

    def add_arguments(self, parser):
        parser.add_argument("manifest", type=Path, help="path to the manifest JSON file")
        parser.add_argument(
            "--open", action="store_true", help="open the experiment to participants at once"
        )
        parser.add_argument(
            "--replace",
            action="store_true",
            help="replace an experiment with the same slug (refused once it has responses)",
        )
        parser.add_argument(
            "--owner",
            help="the staff account that owns it and sees it in the admin (default: none, so "
            "superusers only until one gives it an owner)",
        )

    def handle(self, *args, **options):
        owner = None
        if options["owner"]:
            owner = get_user_model().objects.filter(username=options["owner"]).first()
            if owner is None or not owner.is_staff:
                raise CommandError(f"--owner {options['owner']!r}: no staff account of that name")
        try:
            spec = read_manifest(options["manifest"], designs=DESIGNS)
            experiment = import_experiment(
                spec, open_now=options["open"], replace=options["replace"]
            )
        except (ManifestError, ImportRefused) as error:
            raise CommandError(str(error)) from None
        if owner is not None:
            experiment.owner = owner
            experiment.save(update_fields=["owner"])
        self.stdout.write(
            f"Imported {experiment.slug!r}: {experiment.phrases.count()} phrases x "
            f"{experiment.conditions.count()} conditions, status {experiment.status}."
        )
        self.stdout.write(experiment.get_absolute_url())
