"""Small helpers that fetch what a view needs, or answer 404."""

from django.http import Http404
from django.shortcuts import get_object_or_404

from evaluation.models import Experiment, Participant, Stimulus

SESSION_KEY = "survey_participants"


def experiment_for_code(code: str) -> Experiment:
    return get_object_or_404(Experiment, code=code)


def participant_for_code(code: str) -> Participant:
    return get_object_or_404(Participant.objects.select_related("experiment"), code=code)


def stimulus_for_media(token: str, user) -> Stimulus:
    """The stimulus behind a media URL, only while its experiment is open (or for staff)."""
    stimulus = get_object_or_404(Stimulus.objects.select_related("phrase__experiment"), token=token)
    if not (stimulus.phrase.experiment.is_open or user.is_staff):
        raise Http404("No such media.")
    return stimulus


def remembered_participant(request, experiment: Experiment) -> Participant | None:
    """The participant this browser (session) or this Prolific id already is in ``experiment``."""
    pid = request.GET.get("PROLIFIC_PID", "").strip()
    if pid:
        found = experiment.participants.filter(prolific_pid=pid[:64]).first()
        if found:
            return found
    code = request.session.get(SESSION_KEY, {}).get(experiment.code)
    return experiment.participants.filter(code=code).first() if code else None


def remember_participant(request, participant: Participant) -> None:
    mapping = dict(request.session.get(SESSION_KEY, {}))
    mapping[participant.experiment.code] = participant.code
    request.session[SESSION_KEY] = mapping
