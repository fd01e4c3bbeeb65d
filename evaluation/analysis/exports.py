"""Every rating of an experiment as long CSV, JSON or webMUSHRA's ``mushra.csv``; no Django.

The input is the rating rows of :meth:`evaluation.models.Experiment.rating_rows` and the
exclusions the experiment's screening settings make (:func:`evaluation.analysis.report.exclusions`).

**Spreadsheet safety.** A text field that starts with ``=``, ``+``, ``-`` or ``@`` (a Prolific id
or a phrase key someone typed) would run as a formula when the CSV is opened in a spreadsheet, so
the CSV writers prefix it with ``'`` (OWASP's advice on CSV injection). Numbers are written as
numbers and never prefixed, so a negative number stays a number. The JSON export is not altered.

**webMUSHRA's layout** is that of webMUSHRA's ``service/write.php``, as current webMUSHRA
writes it: ``session_test_id``, the participant fields, then ``session_uuid, trial_id,
rating_stimulus, rating_score, rating_time, rating_comment``. Here the participant field is
``participant_id`` and ``session_uuid`` is the participant's code as well (one session per
participant), so a script that groups by either finds one participant; a trial is a phrase, the
reference condition's stimulus is named ``reference`` (the name webMUSHRA gives the hidden
reference and pymushra looks for), other conditions by their name, and ``rating_time`` is the
time on the page in milliseconds (webMUSHRA's unit); ``rating_comment`` is empty.
"""

import csv
import io
import json
from collections.abc import Hashable, Mapping, Sequence

FORMULA_STARTS = ("=", "+", "-", "@")

LONG_COLUMNS = [
    "experiment", "participant", "simulated", "completed", "prolific_pid", "study_id", "session_id",
    "phrase", "condition", "role", "letter", "position", "score", "play_count",
    "seconds_played", "time_on_page_s", "submitted_at", "excluded", "excluded_by",
    "attention_check",
]  # fmt: skip
MUSHRA_COLUMNS = [
    "session_test_id", "participant_id", "session_uuid", "trial_id", "rating_stimulus", "rating_score",
    "rating_time", "rating_comment",
]  # fmt: skip


def spreadsheet_safe(value):
    """``value`` with ``'`` in front when it is text that a spreadsheet would read as a formula."""
    if isinstance(value, str) and value.startswith(FORMULA_STARTS):
        return "'" + value
    return value


def long_records(
    rows: Sequence[Mapping],
    excluded: Mapping[Hashable, Sequence[Mapping]],
    attention: Mapping[Hashable, str] | None = None,
) -> list[dict]:
    """One record per rating with :data:`LONG_COLUMNS`.

    ``excluded`` maps a participant to the rules that excluded them (``{"rule", "detail"}``
    dicts); ``excluded_by`` joins them as ``rule: detail; ...``. ``attention`` maps a participant
    to their attention checks in words (``passed: answered 22, instructed 20``, see
    :func:`evaluation.analysis.report.attention_outcome`); empty for who met none.
    """
    records = []
    for row in rows:
        reasons = excluded.get(row["participant"], ())
        record = {column: row.get(column, "") for column in LONG_COLUMNS}
        record["excluded"] = bool(reasons)
        record["excluded_by"] = "; ".join(f"{r['rule']}: {r['detail']}" for r in reasons)
        record["attention_check"] = (attention or {}).get(row["participant"], "")
        records.append(record)
    return records


def to_csv(records: Sequence[Mapping]) -> str:
    """The long records as CSV text, text fields made spreadsheet-safe."""
    return _csv(LONG_COLUMNS, ([record[c] for c in LONG_COLUMNS] for record in records))


def to_json(records: Sequence[Mapping], meta: Mapping) -> str:
    """``{"experiment": meta, "ratings": records}`` as indented JSON."""
    return json.dumps({"experiment": dict(meta), "ratings": list(records)}, indent=2) + "\n"


def to_mushra_csv(rows: Sequence[Mapping]) -> str:
    """The ratings in webMUSHRA's ``mushra.csv`` layout (see the module docstring)."""
    lines = (
        [
            row["experiment"],
            row["participant"],
            row["participant"],
            row["phrase"],
            "reference" if row["role"] == "reference" else row["condition"],
            row["score"],
            "" if row["time_on_page_s"] is None else round(row["time_on_page_s"] * 1000),
            "",
        ]
        for row in rows
    )
    return _csv(MUSHRA_COLUMNS, lines)


def _csv(header: Sequence[str], lines) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for line in lines:
        writer.writerow([spreadsheet_safe(value) for value in line])
    return buffer.getvalue()
