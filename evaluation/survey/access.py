"""Small helpers that fetch what a view needs, or answer 404, and say who a browser is.

Who a participant is comes from the server's side: the session that enrolled them, or their own
participant link. A Prolific id in the query string is a claim; alone it never opens anyone's
pages. Prolific sends the same ``PROLIFIC_PID`` *and* ``SESSION_ID`` when a participant returns
to the same submission, so that pair resumes.
"""

import hashlib

from django.http import Http404
from django.shortcuts import get_object_or_404

from evaluation.lib.compiled import CompiledQuery
from evaluation.models import (
    AttentionCheck,
    AttentionClip,
    Experiment,
    PageView,
    Participant,
    Stimulus,
)

SESSION_KEY = "survey_participants"
MAX_POSITION = 32767  # PageView.position is a PositiveSmallIntegerField
MAX_EXTERNAL_ID = 64


def experiment_for_code(code: str) -> Experiment:
    return get_object_or_404(Experiment, code=code)


# The lookups every clip report, page and media request makes, compiled once per process
# (evaluation.lib.compiled says why). The sample values only mark where each value goes.
_PARTICIPANT = CompiledQuery(
    lambda code: Participant.objects.select_related("experiment").filter(code=code).order_by()[:1],
    samples=("compiled-sample-code",),
)
_PARTICIPANT_AND_VIEW = CompiledQuery(
    lambda code, position: PageView.objects.select_related("participant__experiment")
    .filter(participant__code=code, position=position)
    .order_by()[:1],
    samples=("compiled-sample-code", 32_001),
)
_STIMULUS_BY_TOKEN = CompiledQuery(
    lambda token: Stimulus.objects.select_related("phrase__experiment")
    .filter(token=token)
    .order_by()[:1],
    samples=("compiled-sample-token",),
)


def participant_for_code(code: str) -> Participant:
    """The participant of ``code``, with its experiment; 404 if there is none."""
    participant = _PARTICIPANT.first(code)
    if participant is None:
        raise Http404("No such participant.")
    return participant


def stimulus_for_media(token: str, user) -> Stimulus | AttentionClip | AttentionCheck:
    """The clip behind a media URL (a stimulus, or an attention check: one URL scheme for both,
    so that none stands out), only while its experiment is open (or for staff)."""
    # A token is unique: no ordering (the default one joins the condition and sorts by it).
    clip = _STIMULUS_BY_TOKEN.first(token)
    experiment = clip.phrase.experiment if clip else None
    if clip is None:
        clip = (
            AttentionClip.objects.select_related("attention_check__experiment")
            .filter(token=token)
            .order_by()
            .first()
        )
        experiment = clip.attention_check.experiment if clip else None
    if clip is None:  # a check whose phrase was stored before checks were padded per page
        clip = get_object_or_404(AttentionCheck.objects.select_related("experiment"), token=token)
        experiment = clip.experiment
    if not (experiment.is_open or user.is_staff):
        raise Http404("No such media.")
    return clip


def participant_and_view(code: str, position: int) -> tuple[Participant, PageView | None]:
    """The participant of ``code`` (404 if none) and their view of page ``position`` (None if
    that page was never shown): one query for a shown page, the case of every clip report,
    the survey's most frequent request (docs/load.md)."""
    # A position no page can have never reaches the database (SQLite refuses integers past
    # 64 bits; the column holds up to 32767).
    if not 1 <= position <= MAX_POSITION:
        return participant_for_code(code), None
    view = _PARTICIPANT_AND_VIEW.first(code, position)
    if view is None:
        return participant_for_code(code), None
    return view.participant, view


def page_on_show(participant: Participant, view: PageView | None, position: int) -> PageView:
    """``view`` (from :func:`participant_and_view`) if page ``position`` is the one on show
    now (shown, not yet submitted), or 404: reports are taken only for that page."""
    if participant.is_complete or position != participant.current_position() or view is None:
        raise Http404("No such page on show.")
    return view


def clip_on_show(participant: Participant, view: PageView | None, position: int, letter: str):
    """The clip ``letter`` on ``participant``'s page ``position`` (``view``, from
    :func:`participant_and_view`), or 404: reports are taken only for the page on show now
    (:func:`page_on_show`), and only for its own clips."""
    page_on_show(participant, view, position)
    stimulus = dict(participant.clips_at(position)).get(letter)
    if stimulus is None:
        raise Http404("No such clip.")
    return stimulus


def external_id(request, name: str) -> str:
    """A Prolific query parameter (``PROLIFIC_PID``, ``STUDY_ID``, ``SESSION_ID``), trimmed."""
    return request.GET.get(name, "").strip()[:MAX_EXTERNAL_ID]


def remembered_participant(request, experiment: Experiment) -> Participant | None:
    """The participant this browser already is in ``experiment``: the one its session enrolled
    or opened, or a Prolific return to the same submission (same PROLIFIC_PID and SESSION_ID)."""
    code = request.session.get(SESSION_KEY, {}).get(experiment.code)
    found = experiment.participants.filter(code=code).first() if code else None
    if found is not None:
        return found
    pid, session_id = external_id(request, "PROLIFIC_PID"), external_id(request, "SESSION_ID")
    if pid and session_id:
        return experiment.participants.filter(prolific_pid=pid, session_id=session_id).first()
    return None


def prolific_id_taken(request, experiment: Experiment) -> Participant | None:
    """The participant who already holds this request's PROLIFIC_PID, when the request has not
    shown it is them (call after :func:`remembered_participant` found nobody)."""
    pid = external_id(request, "PROLIFIC_PID")
    return experiment.participants.filter(prolific_pid=pid).first() if pid else None


def browser_key(request) -> str:
    """A digest of this browser's session key (the session is created if it has none)."""
    if request.session.session_key is None:
        request.session.save()
    return hashlib.sha256(request.session.session_key.encode()).hexdigest()


def remember_participant(request, participant: Participant) -> None:
    """Make this browser ``participant`` in their experiment, unless it already is someone there:
    opening another participant's link never moves a browser to them."""
    mapping = request.session.get(SESSION_KEY, {})
    if participant.experiment.code not in mapping:  # else unchanged: no session write
        request.session[SESSION_KEY] = {**mapping, participant.experiment.code: participant.code}
