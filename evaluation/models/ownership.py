"""Who may see an experiment on the staff side: one helper for every staff page and download.

:meth:`evaluation.models.experiments.ExperimentQuerySet.visible_to` is the rule (superusers see
all; other staff the experiments they own or collaborate on). :func:`experiment_for` fetches
one for a request or answers 404, so another researcher's experiment looks as if it did not
exist; :func:`limit_to_visible` narrows any admin queryset through its path to the experiment.
"""

from django.shortcuts import get_object_or_404

from evaluation.models.experiments import Experiment


def experiment_for(request, **lookup) -> Experiment:
    """The experiment ``lookup`` names (``slug=...`` or ``pk=...``) if the request's user may
    see it; Http404 otherwise, the same answer as for no such experiment."""
    return get_object_or_404(Experiment.objects.visible_to(request.user), **lookup)


def limit_to_visible(queryset, request, path: str):
    """``queryset`` (of any model) narrowed to rows whose experiment, reached through ``path``
    (``"experiment"``, ``"participant__experiment"``, ...), the request's user may see."""
    if request.user.is_superuser:
        return queryset
    return queryset.filter(**{f"{path}__in": Experiment.objects.visible_to(request.user)})
