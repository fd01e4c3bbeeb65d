"""Participant.drawn_stimuli: a MUSHRA participant's clips per page, drawn at enrolment, so
that clips stored later never join a page drawn before (docs/running-a-study.md, "Changing a
live study"). Participants stored before keep [] and read their phrase's stimuli when shown."""

from django.db import migrations, models


class Migration(migrations.Migration):
    dependencies = [
        ("evaluation", "0017_attention_clip_length"),
    ]

    operations = [
        migrations.AddField(
            model_name="participant",
            name="drawn_stimuli",
            field=models.JSONField(blank=True, default=list),
        ),
    ]
