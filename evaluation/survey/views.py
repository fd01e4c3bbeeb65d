"""The participant's way through: entry and consent, instructions, one page per phrase, the end.

Every URL carries a random code (experiment, participant, stimulus token); nothing a browser
receives names a condition or a database id.
"""

import functools
import logging

from csp.decorators import csp_exempt

from django.conf import settings
from django.contrib import messages
from django.db import IntegrityError, transaction
from django.http import HttpResponse, StreamingHttpResponse
from django.shortcuts import redirect, render
from django.utils import timezone
from django.views.decorators.http import (
    require_GET,
    require_http_methods,
    require_POST,
    require_safe,
)

from evaluation import actions
from evaluation.lib import errors
from evaluation.lib.ranges import StorageUnavailable, UnsatisfiableRange, open_stored, parse_range
from evaluation.models import AttentionCheck, AttentionClip, PageView, Participant, viewing
from evaluation.models.participants import PageUnavailable
from evaluation.survey.access import (
    browser_key,
    clip_on_show,
    experiment_for_code,
    external_id,
    page_on_show,
    participant_and_view,
    participant_for_code,
    prolific_id_taken,
    remember_participant,
    remembered_participant,
    stimulus_for_media,
)
from evaluation.survey.forms import (
    ClipEventForm,
    ConsentForm,
    PairAnswerReportForm,
    duplicated_fields,
)
from evaluation.survey.ratelimits import limited

ALREADY_SUBMITTED = "This page was already submitted; nothing was changed."
MEDIA_TYPES = {
    "mp4": "video/mp4",
    "webm": "video/webm",
    "png": "image/png",
    "vtt": "text/vtt; charset=utf-8",
}
# One line per refused page POST, naming the rule (evaluation.models.viewing); no participant data.
log = logging.getLogger("evaluation.models.viewing")
# A page or an enrolment that cannot be served (docs/running-a-study.md, "Changing a live study").
unavailable_log = logging.getLogger("evaluation.survey")
PAGE_UNAVAILABLE = (
    "This page of the study cannot be shown just now: its clips are missing on the server. "
    "Nothing you have done so far is lost, and the problem has been logged for the "
    "researchers. Please try again later; if it stays, contact the researchers and quote the "
    "request id below."
)
EXTERNAL_IDS = {"PROLIFIC_PID": "prolific_pid", "STUDY_ID": "study_id", "SESSION_ID": "session_id"}


@require_safe
def home(request):
    """``/``: what this server is; participants come in through the link they were given."""
    return render(request, "evaluation/home.html")


def _page_or_unavailable(view):
    """``view``, or a plain 503 page (and a logged error) when the participant's page has no
    clip to show (:class:`PageUnavailable`): never a server error."""

    @functools.wraps(view)
    def wrapped(request, *args, **kwargs):
        try:
            return view(request, *args, **kwargs)
        except PageUnavailable as error:
            unavailable_log.error(
                "page unavailable: %s request=%s", error, getattr(request, "request_id", "-")
            )
            return errors.unavailable_page(request, PAGE_UNAVAILABLE)

    return wrapped


@limited("entry")
@require_http_methods(["GET", "POST"])
def entry(request, code):
    """``/s/<experiment code>/``: the consent page; agreeing enrols a participant."""
    experiment = experiment_for_code(code)
    if not experiment.admits(request.user):
        return _not_open(request, experiment)
    participant = remembered_participant(request, experiment)
    if participant is not None:
        remember_participant(request, participant)
        return redirect(participant)
    if taken := prolific_id_taken(request, experiment):
        return _prolific_id_taken(request, taken)
    if request.method == "POST" and (refused := _duplicated_fields(request)):
        return refused
    form = ConsentForm(request.POST if request.method == "POST" else None)
    if request.method == "POST" and form.is_valid():
        try:
            participant = _enrol(request, experiment)
        except ValueError as error:  # no phrase has all its clips, or a clip the design needs
            if experiment.is_open:  # a pilot of a draft is told; an open study should not be here
                unavailable_log.error("enrolment refused in %s: %s", experiment.slug, error)
            return errors.unavailable_page(request, f"This study cannot start yet: {error}.")
        if participant is None:  # the Prolific id was enrolled a moment ago, elsewhere
            return _prolific_id_taken(request, prolific_id_taken(request, experiment))
        remember_participant(request, participant)
        return redirect(participant)
    browser_key(request)  # a session from the first view on, so a double-clicked consent has one
    context = {
        "experiment": experiment,
        "form": form,
        "question": experiment.design_kind.question,
        "pages": experiment.pages_per_participant(),  # as enrolment will draw them
        "minutes": experiment.expected_minutes(),
    }
    return render(request, "evaluation/consent.html", context)


@_page_or_unavailable
@limited("participant")
@require_GET
def participant_home(request, code):
    """``/p/<participant code>/``: whatever comes next (instructions, a phrase page, the end)."""
    participant = participant_for_code(code)
    experiment = participant.experiment
    remember_participant(request, participant)
    if participant.is_complete:
        return render(request, "evaluation/done.html", _done_context(participant))
    if not experiment.admits(request.user):
        return _not_open(request, experiment)
    if participant.instructions_read_at is None:
        context = {"participant": participant, "question": experiment.design_kind.question}
        return render(request, "evaluation/instructions.html", context)
    position = participant.current_position()
    view = PageView.show(participant, position)  # the page's clock starts at its first showing
    return _phrase_page(request, participant, position, view=view)


@limited("participant")
@require_POST
def start(request, code):
    """Instructions read: go on to the first phrase."""
    participant = participant_for_code(code)
    if participant.instructions_read_at is None:
        participant.instructions_read_at = timezone.now()
        participant.save(update_fields=["instructions_read_at"])
    return redirect(participant)


@_page_or_unavailable
@limited("participant")
@require_POST
def submit_page(request, code, position):
    """Store the ratings of page ``position``; a second submit of a page changes nothing."""
    participant = participant_for_code(code)
    if not 1 <= position <= participant.page_count:
        return HttpResponse("No such page.", status=404, content_type="text/plain")
    if position < participant.current_position() or participant.is_complete:
        messages.info(request, ALREADY_SUBMITTED)
        return redirect(participant)
    if not participant.experiment.admits(request.user):
        return _not_open(request, participant.experiment)
    if position > participant.current_position() or participant.instructions_read_at is None:
        return redirect(participant)
    if refused := _duplicated_fields(request):
        return refused
    clips = participant.clips_at(position)
    design = participant.experiment.design_kind
    form = design.answer_form(request.POST, [letter for letter, _ in clips])
    if not form.is_valid():
        return _phrase_page(request, participant, position, form.messages(), status=400)
    page = design.submitted_record(PageView, participant, position, clips, form)
    if refused := _refused(request, page, design.refusal_scores(form)):
        return _phrase_page(request, participant, position, refused, status=400)
    try:
        actions.store_answer(participant, position, clips, page, form.stored())
    except IntegrityError:  # a concurrent second submit won the race and stored the page
        messages.info(request, ALREADY_SUBMITTED)
    return redirect(participant)


@_page_or_unavailable
@limited("participant")
@require_POST
def clip_event(request, code, position, letter):
    """What the page's script reports of clip ``letter`` on page ``position``: a play's start or
    end, or a slider value, with the page's sequence number and the browser's measurements; the
    server notes when it arrived. 204 once recorded; a repeat or a replay changes nothing, so the
    page's script retries until it gets an answer."""
    participant, view = participant_and_view(code, position)
    if not participant.experiment.admits(request.user):
        return _not_open(request, participant.experiment)
    stimulus = clip_on_show(participant, view, position, letter)
    if refused := _duplicated_fields(request):
        return refused
    form = ClipEventForm(request.POST)
    if not form.is_valid():
        return errors.bad_request_page(request, " ".join(form.messages()))
    report = form.cleaned_data
    scale = participant.experiment.design_kind.rating_scale
    if report["event"] == "slider" and scale is None:
        return errors.bad_request_page(request, "A page of two clips has no slider to report.")
    lowest, highest = scale or (0, 0)
    if report["event"] == "slider" and not lowest <= report["value"] <= highest:
        message = f"value: a rating on this page is {lowest} to {highest}."
        return errors.bad_request_page(request, message)
    if report["event"] == "slider":
        view.record_slider(stimulus, report["value"], report["seq"])
    else:
        view.record_play(
            stimulus, report["event"], report["play"], report["seq"], report["client_ms"],
            report["covered_s"] if report["event"] == "end" else None,
        )  # fmt: skip
    return HttpResponse(status=204)


@limited("participant")
@require_POST
def page_answer(request, code, position):
    """What a pair page's script reports each time the participant chooses its one answer, with
    the page's sequence number: the answer chosen last is the one a reload shows chosen. 204 once
    recorded; a repeat or an older report changes nothing. Submit still sends the answer that
    is stored; this one only keeps the page as the participant left it."""
    participant, view = participant_and_view(code, position)
    if not participant.experiment.admits(request.user):
        return _not_open(request, participant.experiment)
    view = page_on_show(participant, view, position)
    if participant.experiment.design_kind.rating_scale is not None:  # a score per clip
        return errors.bad_request_page(request, "This page has no answer about a pair of clips.")
    if refused := _duplicated_fields(request):
        return refused
    form = PairAnswerReportForm(request.POST)
    if not form.is_valid():
        return errors.bad_request_page(request, " ".join(form.messages()))
    view.record_answer(form.cleaned_data["answer"], form.cleaned_data["seq"])
    return HttpResponse(status=204)


@csp_exempt()  # a video or image, not a document: a policy header would only add a header
@limited("media")
@require_safe
def stimulus_media(request, token, kind):
    """A stimulus's video or poster, with byte ranges and only neutral headers (no file name),
    from whatever storage holds it (a folder, or S3 streamed through here: docs/deployment.md);
    or its captions (``vtt``) when the experiment shows them."""
    stimulus = stimulus_for_media(token, request.user)
    if kind == "vtt":
        return _captions(stimulus)
    stored = stimulus.media_file(kind)
    if stored is None:
        return HttpResponse("No such media.", status=404, content_type="text/plain")
    try:
        media = open_stored(stored)
    except StorageUnavailable:  # logged by open_stored
        response = HttpResponse("Media storage unavailable.", status=503, content_type="text/plain")
        response["Retry-After"] = "30"
        return response
    if media is None:  # in the database, not in storage: logged by open_stored
        return HttpResponse("No such media.", status=404, content_type="text/plain")
    size, content_type = media.size, MEDIA_TYPES[kind]
    try:
        byte_range = parse_range(request.headers.get("Range"), size)
    except UnsatisfiableRange:
        response = HttpResponse(status=416)
        response["Content-Range"] = f"bytes */{size}"
        return response
    first, last = byte_range or (0, size - 1)
    response = StreamingHttpResponse(media.chunks(first, last), content_type=content_type)
    if byte_range:
        response.status_code = 206
        response["Content-Range"] = f"bytes {first}-{last}/{size}"
    response["Content-Length"] = str(last - first + 1)
    response["Accept-Ranges"] = "bytes"
    response["Cache-Control"] = "private, max-age=3600"
    return response


def _captions(clip) -> HttpResponse:
    """The clip's WebVTT track: the phrase's words for a stimulus, the instruction for an
    attention check, padded to one size for every clip of the phrase's page (as the clips are)."""
    from stimuli import captions

    if isinstance(clip, AttentionCheck):  # stored before checks were padded per phrase
        experiment, phrase, check = clip.experiment, None, clip
    else:
        experiment, phrase = clip.phrase.experiment, clip.phrase
        check = clip.attention_check if isinstance(clip, AttentionClip) else None
    if not experiment.captions:
        return HttpResponse("No such media.", status=404, content_type="text/plain")
    design = experiment.design_kind

    def told(c) -> str:
        return captions.webvtt([(0.0, c.duration_s, design.instruction(c.instructed_score))])

    tracks = [told(c) for c in experiment.attention_checks.all()]
    if phrase is not None:
        words = captions.webvtt(captions.cues_from_timings(phrase.timings or []))
        tracks.append(words)
    # A check's cue lasts as long as this page's copy of it (rendered at its phrase's length).
    mine = told(clip if isinstance(clip, AttentionClip) else check) if check is not None else words
    data = captions.padded(mine, captions.padded_size(tracks))
    response = HttpResponse(data, content_type=MEDIA_TYPES["vtt"])
    response["Cache-Control"] = "private, max-age=3600"
    return response


def _refused(request, page, scores) -> list[str]:
    """The viewing rule's refusals of ``page`` as sentences, each logged by its rule's name."""
    refused = viewing.refusals(page, scores)
    for refusal in refused:
        log.info(
            "page refused rule=%s request=%s", refusal.rule, getattr(request, "request_id", "-")
        )
    return [refusal.message for refusal in refused]


def _enrol(request, experiment) -> Participant | None:
    """Enrol this browser, once: concurrent consents from one session all find the first one's
    participant (a database constraint decides). None when the Prolific id is taken."""
    key = browser_key(request)
    ids = {field: external_id(request, name) for name, field in EXTERNAL_IDS.items()}
    user_agent = request.headers.get("User-Agent", "")
    try:
        with transaction.atomic():
            return actions.enrol(experiment, ids, user_agent, browser_key=key)
    except IntegrityError:
        return experiment.participants.filter(browser_key=key).first()


def _prolific_id_taken(request, participant):
    """One attempt per Prolific id: a visitor who has not shown they are its participant."""
    context = {"experiment": participant.experiment, "finished": participant.is_complete}
    return render(request, "evaluation/prolific_taken.html", context, status=403)


def _not_open(request, experiment):
    """The experiment's own page saying it is closed (410 Gone) or not open yet (403)."""
    status = 410 if experiment.status == experiment.Status.CLOSED else 403
    return render(request, "evaluation/closed.html", {"experiment": experiment}, status=status)


def _duplicated_fields(request):
    """400 when a form field is sent twice (which value was meant cannot be known), else None."""
    names = duplicated_fields(request.POST)
    if not names:
        return None
    message = f"The form sent {', '.join(names)} more than once; nothing was stored."
    return errors.bad_request_page(request, message)


def _phrase_page(request, participant, position, problems=(), status=200, view=None):
    """Page ``position`` as the server last recorded it: clips played to their end are shown
    played, with their sliders enabled, every slider set shows its value, and a pair page's
    answer is the one chosen last (or, after a refused Submit, the one it sent). ``view`` is the
    page's :class:`PageView` when the caller has it already."""
    clips = participant.clips_at(position)
    page = view.record(clips) if view else PageView.record_of(participant, position, clips)
    viewed = page.viewed()
    design = participant.experiment.design_kind
    chosen = _chosen(request, design, page)
    context = {
        "participant": participant,
        "experiment": participant.experiment,
        "position": position,
        "design": design,
        "clips": [
            (x, stimulus, seen, viewed[x], side)
            for (x, stimulus), seen, side in zip(
                clips, page.clips, design.sides or [""] * len(clips), strict=True
            )
        ],
        "last_seq": page.last_seq,
        "every_clip_viewed": all(viewed.values()),
        # A pair page's one answer is its own field: no clip of it is rated, the page answered.
        "every_clip_rated": bool(chosen)
        if design.rating_scale is None
        else all(seen.slider is not None for seen in page.clips),
        "clock_scale": settings.SURVEY_VIEWING_CLOCK_SCALE,
        "own_link": request.build_absolute_uri(participant.get_absolute_url()),
        "errors": problems,
        "mute_clips": settings.SURVEY_MUTE_CLIPS,
        "captions": participant.experiment.captions,
        "question": design.question,
        "chosen": chosen,
        "answer_seq": page.answer_seq,
    }
    return render(request, "evaluation/phrase.html", context, status=status)


def _chosen(request, design, page) -> str:
    """The pair page's answer to show chosen, as its radio's value: the one a refused Submit
    sent, else the one the server recorded last; "" for none (and on other designs' pages)."""
    question = design.question
    if question is None or design.rating_scale is not None:
        return ""
    sent = request.POST.get("answer", "") if request.method == "POST" else ""
    if sent in {str(value) for value, _ in question.answers}:
        return sent
    return "" if page.answer is None else str(page.answer)


def _done_context(participant):
    return {
        "participant": participant,
        "experiment": participant.experiment,
        "return_link": participant.experiment.completion_link(participant.completion_code),
    }
