"""An experiment's exports and report, read from the database: the glue between the ORM
(:meth:`Experiment.rating_rows`, :meth:`Experiment.pair_rows`) and the plain modules
evaluation.analysis.exports and the reports of each design (evaluation.analysis.mushra_report for
MUSHRA, acr_report for single-stimulus ratings, pairwise_report, appropriateness_report),
as the experiment's design (:mod:`evaluation.designs`) builds them. The views and the management commands both call these, with the
same :class:`~evaluation.analysis.population.Population` (by default: people who completed the
survey), so that the report and every export describe the same participants.

The report's module (SciPy, statsmodels, Matplotlib) is imported when a report or an export is
asked for, not when the URLs load: at the top it cost every process that starts Django (a
gunicorn worker, a task worker, each manage.py command) about 1.9 s of its 5.2 s start
(``python -X importtime manage.py check``, 2026-12-23)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from evaluation.analysis.population import Population
from evaluation.designs import DESIGNS
from evaluation.models import Experiment

if TYPE_CHECKING:
    from evaluation.analysis.appropriateness_report import AppropriatenessReport
    from evaluation.analysis.mushra_report import ResultsReport
    from evaluation.analysis.pairwise_report import PairwiseReport

# Every export format of some design (evaluation.designs: each design names its own).
FORMATS = tuple(dict.fromkeys(fmt for design in DESIGNS.values() for fmt in design.formats))
# Every design's long table; a design's own formats have their labels and file names there.
FORMAT_LABELS = {"csv": "(CSV)", "json": "(JSON)"}
PEOPLE_WHO_COMPLETED = Population()


class FormatUnfit(ValueError):
    """An export format that does not fit the experiment's design (``mushra`` for a pairwise
    experiment); the message names the formats that do."""


@dataclass(frozen=True)
class Download:
    text: str
    content_type: str
    filename: str


def formats_for(experiment: Experiment) -> tuple[str, ...]:
    """The export formats that fit ``experiment``'s design."""
    return experiment.design_kind.formats


def download_links(experiment: Experiment) -> list[tuple[str, str]]:
    """``(format, label)`` of each download the report page offers for this design."""
    design = experiment.design_kind
    return [
        (fmt, f"{design.answers_noun} {FORMAT_LABELS[fmt]}")
        if fmt in FORMAT_LABELS
        else (fmt, design.own_formats[fmt][0])
        for fmt in formats_for(experiment)
    ]


def export(
    experiment: Experiment, fmt: str, population: Population = PEOPLE_WHO_COMPLETED
) -> Download:
    """Every rating (or, for the designs with two clips a page, every answer) of the
    participants ``population`` covers as ``fmt`` (one of :data:`FORMATS`), with the exclusions
    the experiment's screening makes among them: the same participants and exclusions as
    :func:`report` with the same population. Raises ValueError for an unknown format and
    :class:`FormatUnfit` for one that does not fit the design."""
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if fmt not in formats_for(experiment):
        raise FormatUnfit(
            f"the {fmt} export does not fit this experiment's design ({experiment.design}: "
            f"{experiment.get_design_display()}); its exports are "
            f"{', '.join(formats_for(experiment))}"
        )
    text, content_type = experiment.design_kind.export(
        experiment, fmt, population, lambda rows: _meta(experiment, population, rows)
    )
    name = experiment.design_kind.own_formats.get(fmt, (fmt, "ratings"))[1]
    extension = "json" if fmt == "json" else "csv"
    filename = f"{experiment.slug}-{name}{population.suffix()}.{extension}"
    return Download(text, content_type, filename)


def _meta(experiment: Experiment, population: Population, rows: list[dict]) -> dict:
    """The JSON export's ``experiment``: its definition, and counts of the participants the
    export holds (``participants``, ``completed``), not of everyone enrolled (``enrolled``)."""
    exported = {row["participant"]: row["completed"] for row in rows}
    return experiment.to_dict() | {
        "participants": len(exported),
        "completed": sum(bool(done) for done in exported.values()),
        "enrolled": experiment.participants.count(),
        "population": population.describe(),
        "population_switches": population.to_dict(),
        "simulated_included": population.simulated,
    }


def screening_settings(experiment: Experiment):
    """The experiment's screening rules where its design applies them, else none."""
    return experiment.design_kind.screening_settings(experiment)


def compared_conditions(experiment: Experiment) -> list[str]:
    """The names of the conditions a report compares, in the experiment's order (the design
    says which: for speech appropriateness those with a mismatched twin)."""
    return experiment.design_kind.compared_conditions(experiment)


def report(
    experiment: Experiment, figures: bool = True, population: Population = PEOPLE_WHO_COMPLETED
) -> ResultsReport | PairwiseReport | AppropriatenessReport:
    """The results report of ``experiment``'s design over the participants ``population``
    covers (the report says who): :class:`ResultsReport` for MUSHRA and single-stimulus
    ratings, :class:`PairwiseReport`, :class:`AppropriatenessReport`."""
    design, who = experiment.design_kind, left_out(experiment, population)
    rows = design.rows(experiment, population)
    notes = []
    if not design.screens:  # attention checks judged here; the screening's report does its own
        rows, notes = _attention(experiment, population, rows)
    results = design.report(experiment, rows, compared_conditions(experiment), figures,
                            population, who)  # fmt: skip
    results.notices.extend(notes)
    return results


def _attention(experiment: Experiment, population: Population, rows: list) -> tuple[list, list]:
    """A design without the screening's rules: ``rows`` less the participants who failed an
    attention check when the experiment excludes them, and what its checks found, in words.
    Each answer is on the checks' 0-100 scale (the design's ``check_score``), judged with the
    experiment's tolerance as MUSHRA's are."""
    from evaluation.analysis.report_base import attention_outcome

    answers = experiment.attention_rows(population)
    if not answers:
        return rows, []
    outcome = attention_outcome(answers, experiment.attention_tolerance)
    failed = sorted(outcome.failed)
    notes = [
        f"Attention checks: {len(answers)} answered by {len(outcome.summary)} participants; "
        f"{len(failed)} failed ({', '.join(failed) or 'none'})."
    ]
    if experiment.screen_attention and failed:
        rows = [row for row in rows if row["participant"] not in outcome.failed]
        notes.append(f"The {len(failed)} who failed are left out of every figure here.")
    elif failed:
        notes.append("They are kept: the experiment does not exclude attention failures.")
    return rows, notes


def report_dict(results) -> dict:
    """A report of any design as JSON-ready data (``manage.py report --json``)."""
    return _module_of(results).to_dict(results)


def report_text(results) -> str:
    """A report of any design as plain text (``manage.py report``)."""
    return _module_of(results).format_text(results)


def _module_of(results):
    return DESIGNS[results.design].report_module()


def add_population_arguments(parser) -> None:
    """The population switches of ``manage.py report`` and ``export_ratings``: the names the
    report page and the download links take (``--in-progress`` for ``in_progress``)."""
    parser.add_argument(
        "--simulated",
        "--include-simulated",
        dest="simulated",
        action="store_true",
        help="also cover simulated participants (marked in the simulated column)",
    )
    parser.add_argument(
        "--in-progress",
        dest="in_progress",
        action="store_true",
        help="also cover participants still taking the survey (completed column false)",
    )


def population_of(options: dict) -> Population:
    return Population(simulated=options["simulated"], in_progress=options["in_progress"])


def left_out(experiment: Experiment, population: Population) -> str:
    """Who has rated something and is outside ``population``, in words ("" for no one), each
    group with the switches that would bring it in: a simulated participant still taking the
    survey needs both, and a switch already on is never named."""
    outside = (
        experiment.participants.filter(responses__isnull=False)
        .exclude(pk__in=experiment.participants_in(population))
        .distinct()
    )
    groups = {}
    for simulated, completed in outside.values_list("simulated", "completed_at"):
        switches = tuple(
            name
            for name, needed in (
                ("simulated", simulated and not population.simulated),
                ("in_progress", completed is None and not population.in_progress),
            )
            if needed
        )
        groups[switches] = groups.get(switches, 0) + 1
    parts = []
    for switches, what in (
        (("in_progress",), "{n} {people} still taking the survey"),
        (("simulated",), "{n} simulated participants"),
        (("simulated", "in_progress"), "{n} simulated participants still taking the survey"),
    ):
        n = groups.get(switches, 0)
        if n:
            text = what.format(n=n, people="person" if n == 1 else "people")
            label = "switch" if len(switches) == 1 else "switches"
            parts.append(f"{text} ({label}: {' and '.join(switches)})")
    return "; ".join(parts)
