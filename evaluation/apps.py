"""The evaluation app: the survey, its clips, admin and results, under one app label."""

from django.apps import AppConfig


class EvaluationConfig(AppConfig):
    name = "evaluation"
    verbose_name = "Evaluation (MUSHRA-style survey)"
    default_auto_field = "django.db.models.BigAutoField"

    def ready(self):
        from evaluation.lib import middleware  # noqa: F401  (connects the unhandled-exception log)
