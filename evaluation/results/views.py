"""The researcher's results pages: the report of an experiment, its download and the exports.

Staff only (``staff_member_required`` sends anyone else to the admin's login). Linked from the
experiment's admin change page. A researcher reaches only the experiments they own or
collaborate on (:mod:`evaluation.models.ownership`); any other is a 404. Every page and
download takes the same population switches (``?simulated=1``, ``?in_progress=1``,
:mod:`evaluation.analysis.population`); a value it cannot read is a 400 page that names it.
Each page shows the report of the experiment's design (:mod:`evaluation.results.downloads`);
the screening form only where its rules apply (the design says: MUSHRA's).
"""

from csp.constants import UNSAFE_INLINE
from csp.decorators import csp_update

from django.contrib import messages
from django.contrib.admin.views.decorators import staff_member_required
from django.http import Http404, HttpResponse, HttpResponseBadRequest, HttpResponseNotFound
from django.shortcuts import redirect, render
from django.template.loader import render_to_string
from django.urls import reverse
from django.views.decorators.http import require_http_methods, require_safe

from evaluation.analysis.population import Population
from evaluation.models.ownership import experiment_for
from evaluation.results import downloads
from evaluation.results.forms import ScreeningForm

TEXT = "text/plain; charset=utf-8"


def _population(request) -> Population | HttpResponseBadRequest:
    try:
        return Population.from_switches(request.GET)
    except ValueError as error:
        return HttpResponseBadRequest(f"Bad population switch: {error}.", content_type=TEXT)


@staff_member_required
@require_http_methods(["GET", "POST"])
# matplotlib's SVG plots, inline on the page, style their shapes with style attributes.
@csp_update({"style-src": [UNSAFE_INLINE]})
def report(request, slug):
    """The report page; posting the screening form changes the experiment's rules."""
    experiment = experiment_for(request, slug=slug)
    population = _population(request)
    if isinstance(population, HttpResponseBadRequest):
        return population
    if not experiment.design_kind.screens:
        if request.method == "POST":
            return HttpResponseBadRequest(
                "No screening rule applies to this design.", content_type=TEXT
            )
        form = None
    else:
        form = ScreeningForm(request.POST or None, initial=ScreeningForm.initial_for(experiment))
    if form is not None and request.method == "POST" and form.is_valid():
        _save_screening(experiment, form.cleaned_data)
        messages.success(request, "Screening rules saved; the report below uses them.")
        url = reverse("evaluation:report", kwargs={"slug": experiment.slug})
        return redirect(url + population.query())
    context = {
        "experiment": experiment,
        "results": downloads.report(experiment, population=population),
        "population": population,
        "query": population.query(),
        "form": form,
        "title": f"Results: {experiment.title}",
        "report_template": experiment.design_kind.report_template,
        "design": experiment.design_kind,
        "downloads": downloads.download_links(experiment),
    }
    status = 400 if form is not None and form.is_bound else 200
    return render(request, "evaluation/staff/report.html", context, status=status)


def _save_screening(experiment, data: dict) -> None:
    experiment.screen_study_threshold = data["study_threshold"]
    experiment.screen_bs1534_reference = data["bs1534_reference"]
    experiment.screen_bs1534_anchor = data["bs1534_anchor"]
    experiment.attention_tolerance = data["attention_tolerance"]
    experiment.screen_attention = data["attention"]
    experiment.save()


@staff_member_required
@require_safe
def report_file(request, slug):
    """The same report as one self-contained HTML file (plots inline), as a download."""
    experiment = experiment_for(request, slug=slug)
    population = _population(request)
    if isinstance(population, HttpResponseBadRequest):
        return population
    html = render_to_string(
        "evaluation/staff/report_file.html",
        {
            "experiment": experiment,
            "results": downloads.report(experiment, population=population),
            "report_template": experiment.design_kind.report_template,
            "design": experiment.design_kind,
        },
    )
    response = HttpResponse(html, content_type="text/html; charset=utf-8")
    filename = f"{experiment.slug}-report{population.suffix()}.html"
    response["Content-Disposition"] = f'attachment; filename="{filename}"'
    return response


@staff_member_required
@require_safe
def export(request, slug, fmt):
    """Every rating (or answer) as ``csv``, ``json``, ``mushra`` or ``paired``, of the
    population the switches choose; a format that does not fit the design is a 404 saying so."""
    experiment = experiment_for(request, slug=slug)
    if fmt not in downloads.FORMATS:
        raise Http404("No such export format.")
    population = _population(request)
    if isinstance(population, HttpResponseBadRequest):
        return population
    try:
        download = downloads.export(experiment, fmt, population)
    except downloads.FormatUnfit as error:
        return HttpResponseNotFound(
            f"No such export for this experiment: {error}.", content_type=TEXT
        )
    response = HttpResponse(download.text, content_type=download.content_type)
    response["Content-Disposition"] = f'attachment; filename="{download.filename}"'
    response["X-Population"] = population.describe()
    return response
