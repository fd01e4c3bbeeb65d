"""The deployment app: registers config.checks and makes the cache table at each migrate."""

from django.apps import AppConfig, apps
from django.db.models.signals import post_migrate


class DeploymentConfig(AppConfig):
    """The project's own checks of its settings (config.checks), and the cache table; no models."""

    name = "config"
    label = "deployment"
    verbose_name = "Deployment"

    def ready(self):
        from config import checks  # noqa: F401  (registers the checks)

        # post_migrate is sent for apps with models only, and this one has none: hang it on the
        # sessions app, which is always installed.
        post_migrate.connect(create_cache_table, sender=apps.get_app_config("sessions"))


def create_cache_table(sender, using="default", verbosity=1, **kwargs):
    """Every ``migrate`` makes the database cache's table when it is missing (the rate limits
    count in it when no Redis is set), so no deployment forgets ``createcachetable``."""
    from django.core.management import call_command

    call_command("createcachetable", database=using, verbosity=max(verbosity - 1, 0))
