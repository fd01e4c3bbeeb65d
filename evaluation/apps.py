"""The evaluation app: the survey, its clips, admin and results, under one app label."""

from django.apps import AppConfig


class EvaluationConfig(AppConfig):
    name = "evaluation"
    verbose_name = "Evaluation (head-motion surveys)"
    default_auto_field = "django.db.models.BigAutoField"

    def ready(self):
        from evaluation.lib import middleware  # noqa: F401  (connects the unhandled-exception log)

        superusers_only_in_admin(SUPERUSER_APPS)


# The task queue's results, Django-RQ's queues and django-axes' login records: the site's
# machinery, not a researcher's experiments, so the admin shows them to superusers only.
SUPERUSER_APPS = ("django_tasks_database", "django_rq", "axes")


def superusers_only_in_admin(app_labels) -> None:
    """Hide the admin sections of ``app_labels`` from everyone but superusers. Their admins are
    the libraries' own, registered by the admin's autodiscovery before this app is ready, so
    their permission checks are replaced on the registered instances."""
    from django.apps import apps
    from django.contrib import admin
    from django.contrib.admin.exceptions import NotRegistered

    def superuser(request, obj=None):
        return request.user.is_active and request.user.is_superuser

    for label in app_labels:
        for model in apps.get_app_config(label).get_models():
            try:
                model_admin = admin.site.get_model_admin(model)
            except NotRegistered:
                continue
            model_admin.has_module_permission = superuser
            model_admin.has_view_permission = superuser
