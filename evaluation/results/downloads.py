"""An experiment's exports and report, read from the database: the glue between the ORM
(:meth:`Experiment.rating_rows`) and the plain modules evaluation.analysis.exports and
evaluation.analysis.report. The views and the management commands both call these, with the
same :class:`~evaluation.analysis.population.Population` (by default: people who completed the
survey), so that the report and every export describe the same participants.

The report's module (SciPy, statsmodels, Matplotlib) is imported when a report or an export is
asked for, not when the URLs load: at the top it cost every process that starts Django (a
gunicorn worker, a task worker, each manage.py command) about 1.9 s of its 5.2 s start
(``python -X importtime manage.py check``, 2026-12-23)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from evaluation.analysis import exports
from evaluation.analysis.population import Population
from evaluation.models import Experiment

if TYPE_CHECKING:
    from evaluation.analysis.report import ResultsReport

FORMATS = ("csv", "json", "mushra")
PEOPLE_WHO_COMPLETED = Population()


@dataclass(frozen=True)
class Download:
    text: str
    content_type: str
    filename: str


def export(
    experiment: Experiment, fmt: str, population: Population = PEOPLE_WHO_COMPLETED
) -> Download:
    """Every rating of the participants ``population`` covers as ``fmt`` (one of
    :data:`FORMATS`), with the exclusions the experiment's screening makes among them: the
    same participants and exclusions as :func:`report` with the same population."""
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    from evaluation.analysis import report as results

    rows = experiment.rating_rows(population)
    ratings = results.ratings_from_rows(rows)
    settings = experiment.screening_settings()
    attention = results.attention_outcome(
        experiment.attention_rows(population), settings.attention_tolerance
    )
    found, _ = results.exclusions(ratings, settings, attention)
    records = exports.long_records(rows, results.excluded_by(found), attention.summary)
    if fmt == "csv":
        text, content_type = exports.to_csv(records), "text/csv; charset=utf-8"
    elif fmt == "json":
        meta = experiment.to_dict() | {
            "screening": settings.describe(),
            "population": population.describe(),
            "population_switches": population.to_dict(),
            "simulated_included": population.simulated,
        }
        text, content_type = exports.to_json(records, meta), "application/json"
    else:
        text, content_type = exports.to_mushra_csv(rows), "text/csv; charset=utf-8"
    name = "mushra" if fmt == "mushra" else "ratings"
    extension = "json" if fmt == "json" else "csv"
    filename = f"{experiment.slug}-{name}{population.suffix()}.{extension}"
    return Download(text, content_type, filename)


def report(
    experiment: Experiment, figures: bool = True, population: Population = PEOPLE_WHO_COMPLETED
) -> ResultsReport:
    """The results report over the participants ``population`` covers (the report says who)."""
    from evaluation.analysis import report as results

    return results.build_report(
        experiment.rating_rows(population),
        experiment.screening_settings(),
        figures=figures,
        attention_rows=experiment.attention_rows(population),
        population=population,
        left_out=left_out(experiment, population),
    )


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
    """Who has rated something and is outside ``population``, in words ("" for no one)."""
    outside = (
        experiment.participants.filter(responses__isnull=False)
        .exclude(pk__in=experiment.participants_in(population))
        .distinct()
    )
    n_simulated = outside.filter(simulated=True).count()
    n_in_progress = outside.filter(simulated=False).count()  # people who have not finished
    parts = []
    if n_in_progress:
        parts.append(
            f"{n_in_progress} {'person' if n_in_progress == 1 else 'people'} still taking the "
            "survey (switch: in_progress)"
        )
    if n_simulated:
        parts.append(f"{n_simulated} simulated participants (switch: simulated)")
    return "; ".join(parts)
