"""An experiment's exports and report, read from the database: the glue between the ORM
(:meth:`Experiment.rating_rows`) and the plain modules evaluation.analysis.exports and evaluation.analysis.report.
The views and the management commands both call these.

The report's module (SciPy, statsmodels, Matplotlib) is imported when a report or an export is
asked for, not when the URLs load: at the top it cost every process that starts Django (a
gunicorn worker, a task worker, each manage.py command) about 1.9 s of its 5.2 s start
(``python -X importtime manage.py check``, 2026-12-23)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from evaluation.analysis import exports
from evaluation.models import Experiment

if TYPE_CHECKING:
    from evaluation.analysis.report import ResultsReport

FORMATS = ("csv", "json", "mushra")


@dataclass(frozen=True)
class Download:
    text: str
    content_type: str
    filename: str


def export(experiment: Experiment, fmt: str, include_simulated: bool = False) -> Download:
    """Every rating of ``experiment`` as ``fmt`` (one of :data:`FORMATS`).

    Simulated participants are left out unless ``include_simulated``; the exclusions are those
    of the experiment's screening settings over the ratings exported.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    from evaluation.analysis import report as results

    rows = experiment.rating_rows(include_simulated=include_simulated)
    ratings = results.ratings_from_rows(rows)
    settings = experiment.screening_settings()
    attention = results.attention_outcome(
        experiment.attention_rows(include_simulated=include_simulated),
        settings.attention_tolerance,
    )
    found, _ = results.exclusions(ratings, settings, attention)
    records = exports.long_records(rows, results.excluded_by(found), attention.summary)
    suffix = "-with-simulated" if include_simulated else ""
    if fmt == "csv":
        text, content_type = exports.to_csv(records), "text/csv; charset=utf-8"
    elif fmt == "json":
        meta = experiment.to_dict() | {
            "screening": experiment.screening_settings().describe(),
            "simulated_included": include_simulated,
        }
        text, content_type = exports.to_json(records, meta), "application/json"
    else:
        text, content_type = exports.to_mushra_csv(rows), "text/csv; charset=utf-8"
    name = "mushra" if fmt == "mushra" else "ratings"
    extension = "json" if fmt == "json" else "csv"
    return Download(text, content_type, f"{experiment.slug}-{name}{suffix}.{extension}")


def report(experiment: Experiment, figures: bool = True) -> ResultsReport:
    """The results report of ``experiment`` over every participant, simulated ones included
    (the report says so)."""
    from evaluation.analysis import report as results

    return results.build_report(
        experiment.rating_rows(include_simulated=True),
        experiment.screening_settings(),
        figures=figures,
        attention_rows=experiment.attention_rows(include_simulated=True),
    )
