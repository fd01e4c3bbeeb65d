"""Speech appropriateness without tells (issue 29): a twin's kind (mismatched motion or
mismatched speech) and a phrase's mismatch source from outside the experiment's phrases."""

from django.db import migrations, models


def twins_show_mismatched_motion(apps, schema_editor):
    """The twins made before this migration all showed another phrase's motion."""
    Condition = apps.get_model("evaluation", "Condition")
    Condition.objects.filter(matched__isnull=False).update(mismatch="motion")


class Migration(migrations.Migration):
    dependencies = [("evaluation", "0014_designs")]

    operations = [
        migrations.AddField(
            model_name="condition",
            name="mismatch",
            field=models.CharField(
                blank=True,
                choices=[
                    ("", "Not a mismatched twin"),
                    (
                        "motion",
                        "Mismatched motion: another phrase's motion over this phrase's speech",
                    ),
                    (
                        "speech",
                        "Mismatched speech: this phrase's motion over another phrase's speech",
                    ),
                ],
                default="",
                max_length=8,
            ),
        ),
        migrations.AddField(
            model_name="phrase",
            name="mismatch_outside",
            field=models.JSONField(blank=True, default=dict),
        ),
        migrations.RunPython(twins_show_mismatched_motion, migrations.RunPython.noop),
        migrations.AddConstraint(
            model_name="condition",
            constraint=models.CheckConstraint(
                condition=models.Q(("matched__isnull", True), ("mismatch", ""))
                | models.Q(("matched__isnull", False), ("mismatch__in", ["motion", "speech"])),
                name="condition_twin_has_a_mismatch_kind",
            ),
        ),
    ]
