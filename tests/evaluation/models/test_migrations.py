"""The models and the committed migrations agree (a model change without its migration fails)."""

from io import StringIO

import pytest

from django.core.management import call_command


@pytest.mark.django_db
def test_every_model_change_has_its_migration():
    out = StringIO()
    try:
        call_command("makemigrations", "--check", "--dry-run", stdout=out, stderr=out)
    except SystemExit as exit:  # makemigrations --check exits 1 when a migration is missing
        pytest.fail(f"missing migration (exit {exit.code}):\n{out.getvalue()}")
