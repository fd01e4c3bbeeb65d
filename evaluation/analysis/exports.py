"""Every rating or answer of an experiment as long CSV, JSON or webMUSHRA's CSV; no Django.

The input is the rating rows of :meth:`evaluation.models.Experiment.rating_rows` and the
exclusions the experiment's screening settings make (:func:`evaluation.analysis.mushra_report.exclusions`);
for the designs that show two clips a page, the answer rows of
:meth:`evaluation.models.Experiment.pair_rows`, one record per page with :data:`PAIR_COLUMNS`
(speech appropriateness: :data:`APPROPRIATENESS_COLUMNS`). The ranking design's rows, one per
clip of a page with its ``rank`` (1 the best) and ``position`` (its slot on the page), are one
record each with :data:`RANKING_COLUMNS` (:func:`ranking_records`).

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

**webMUSHRA's paired comparison** (pairwise preference only): the columns its ``write.php``
writes to ``paired_comparison.csv``, ``session_test_id``, the participant fields (here
``participant_id``), then ``trial_id, choice_reference, choice_non_reference, choice_answer,
choice_time, choice_comment`` (no ``session_uuid``: webMUSHRA writes none in this file). webMUSHRA
asks which of A and B is the hidden reference and answers ``correct``, ``incorrect`` or
``undecided``; a preference is read into that shape (:func:`to_paired_comparison_csv`): the
pair's ``choice_reference`` is its condition with the reference role, else the one first in
the experiment's order, ``choice_answer`` is ``correct`` when it was preferred, ``incorrect``
when the other was, ``undecided`` for no preference, and ``choice_comment`` keeps what the long
CSV has and the shape cannot (the sides and the strength: ``left much better (answer 2);
left rnn, right ground_truth``).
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
PAIR_COLUMNS = [
    "experiment", "participant", "simulated", "completed", "prolific_pid", "study_id", "session_id",
    "phrase", "position", "left", "right", "answer", "left_play_count", "left_seconds_played",
    "right_play_count", "right_seconds_played", "time_on_page_s", "submitted_at",
    "attention_check",
]  # fmt: skip
APPROPRIATENESS_COLUMNS = [
    *PAIR_COLUMNS[: PAIR_COLUMNS.index("answer") + 1], "condition", "matched_side", "score",
    *PAIR_COLUMNS[PAIR_COLUMNS.index("answer") + 1 :],
]  # fmt: skip
RANKING_COLUMNS = [
    "experiment", "participant", "simulated", "completed", "prolific_pid", "study_id", "session_id",
    "phrase", "condition", "role", "position", "rank", "play_count", "seconds_played",
    "time_on_page_s", "submitted_at", "attention_check",
]  # fmt: skip
PAIRED_COMPARISON_COLUMNS = [
    "session_test_id", "participant_id", "trial_id", "choice_reference", "choice_non_reference",
    "choice_answer", "choice_time", "choice_comment",
]  # fmt: skip
# As evaluation.analysis.pairwise.ANSWERS (not imported: it brings SciPy to every URL load).
PAIR_ANSWERS = {
    2: "left much better", 1: "left better", 0: "no preference", -1: "right better",
    -2: "right much better",
}  # fmt: skip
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
    :func:`evaluation.analysis.report_base.attention_outcome`); empty for who met none.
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


def pair_records(
    rows: Sequence[Mapping],
    columns: Sequence[str] = PAIR_COLUMNS,
    attention: Mapping[Hashable, str] | None = None,
) -> list[dict]:
    """One record per answer of a design with two clips a page, with ``columns``
    (:data:`PAIR_COLUMNS` or :data:`APPROPRIATENESS_COLUMNS`). No screening rule applies to
    these designs, so there are no exclusion columns; ``attention_check`` is the participant's
    attention checks in words, as in :func:`long_records`."""
    records = []
    for row in rows:
        record = {column: row.get(column, "") for column in columns}
        if "attention_check" in record:
            record["attention_check"] = (attention or {}).get(row["participant"], "")
        records.append(record)
    return records


def ranking_records(
    rows: Sequence[Mapping], attention: Mapping[Hashable, str] | None = None
) -> list[dict]:
    """One record per ranked clip with :data:`RANKING_COLUMNS` (a page's ``k`` clips are ``k``
    records sharing ``participant`` and ``phrase``); ``attention_check`` as in
    :func:`long_records`. No screening rule applies to this design."""
    records = []
    for row in rows:
        record = {column: row.get(column, "") for column in RANKING_COLUMNS}
        record["attention_check"] = (attention or {}).get(row["participant"], "")
        records.append(record)
    return records


def to_csv(records: Sequence[Mapping], columns: Sequence[str] = LONG_COLUMNS) -> str:
    """The long records as CSV text with ``columns``, text fields made spreadsheet-safe."""
    return _csv(columns, ([record[c] for c in columns] for record in records))


def to_json(records: Sequence[Mapping], meta: Mapping, key: str = "ratings") -> str:
    """``{"experiment": meta, key: records}`` as indented JSON (``key`` "answers" for the
    designs with two clips a page)."""
    return json.dumps({"experiment": dict(meta), key: list(records)}, indent=2) + "\n"


def to_paired_comparison_csv(
    rows: Sequence[Mapping],
    conditions: Sequence[Hashable],
    roles: Mapping[Hashable, str],
    attention: Mapping[Hashable, str] | None = None,
) -> str:
    """Pairwise answers in webMUSHRA's ``paired_comparison.csv`` layout (see the module
    docstring); ``conditions`` in the experiment's order, ``roles`` ``{condition: role}``;
    ``attention`` as for :func:`long_records`, added to the comment of each of the
    participant's rows (the layout has no column of its own for it)."""
    order = list(conditions)

    def reference_of(a, b):
        first, second = sorted((a, b), key=lambda c: (roles.get(c) != "reference", order.index(c)))
        return first, second

    lines = []
    for row in rows:
        reference, other = reference_of(row["left"], row["right"])
        preference = row["answer"] if row["left"] == reference else -row["answer"]
        answer = "correct" if preference > 0 else "incorrect" if preference < 0 else "undecided"
        comment = (
            f"{PAIR_ANSWERS[row['answer']]} (answer {row['answer']}); "
            f"left {row['left']}, right {row['right']}"
        )
        if checked := (attention or {}).get(row["participant"]):
            comment += f"; attention check: {checked}"
        time_ms = "" if row["time_on_page_s"] is None else round(row["time_on_page_s"] * 1000)
        lines.append(
            [row["experiment"], row["participant"], row["phrase"], reference, other, answer,
             time_ms, comment]
        )  # fmt: skip
    return _csv(PAIRED_COMPARISON_COLUMNS, lines)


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
