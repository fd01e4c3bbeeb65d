"""The researcher's results pages: the report of an experiment, its download and the exports.

Staff only (``staff_member_required`` sends anyone else to the admin's login). Linked from the
experiment's admin change page. A researcher reaches only the experiments they own or
collaborate on (:mod:`evaluation.models.ownership`); any other is a 404. Every page and
download takes the same population switches (``?simulated=1``, ``?in_progress=1``,
:mod:`evaluation.analysis.population`); a value it cannot read is a 400 page that names it.
"""

from csp.constants import UNSAFE_INLINE
from csp.decorators import csp_update

from django.contrib import messages
from django.contrib.admin.views.decorators import staff_member_required
from django.http import Http404, HttpResponse, HttpResponseBadRequest
from django.shortcuts import redirect, render
from django.template.loader import render_to_string
from django.urls import reverse
from django.views.decorators.http import require_http_methods, require_safe

from evaluation.analysis.population import Population
from evaluation.models.ownership import experiment_for
from evaluation.results import downloads
from evaluation.results.forms import ScreeningForm


def _population(request) -> Population | HttpResponseBadRequest:
    try:
        return Population.from_switches(request.GET)
    except ValueError as error:
        return HttpResponseBadRequest(
            f"Bad population switch: {error}.", content_type="text/plain; charset=utf-8"
        )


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
    form = ScreeningForm(request.POST or None, initial=ScreeningForm.initial_for(experiment))
    if request.method == "POST" and form.is_valid():
        experiment.screen_study_threshold = form.cleaned_data["study_threshold"]
        experiment.screen_bs1534_reference = form.cleaned_data["bs1534_reference"]
        experiment.screen_bs1534_anchor = form.cleaned_data["bs1534_anchor"]
        experiment.attention_tolerance = form.cleaned_data["attention_tolerance"]
        experiment.screen_attention = form.cleaned_data["attention"]
        experiment.save()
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
    }
    status = 400 if form.is_bound else 200
    return render(request, "evaluation/staff/report.html", context, status=status)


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
        },
    )
    response = HttpResponse(html, content_type="text/html; charset=utf-8")
    filename = f"{experiment.slug}-report{population.suffix()}.html"
    response["Content-Disposition"] = f'attachment; filename="{filename}"'
    return response


@staff_member_required
@require_safe
def export(request, slug, fmt):
    """Every rating as ``csv``, ``json`` or ``mushra``, of the population the switches choose."""
    experiment = experiment_for(request, slug=slug)
    if fmt not in downloads.FORMATS:
        raise Http404("No such export format.")
    population = _population(request)
    if isinstance(population, HttpResponseBadRequest):
        return population
    download = downloads.export(experiment, fmt, population)
    response = HttpResponse(download.text, content_type=download.content_type)
    response["Content-Disposition"] = f'attachment; filename="{download.filename}"'
    response["X-Population"] = population.describe()
    return response
