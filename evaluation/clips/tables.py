"""The one reader of the tables researchers upload (CSV files listing phrases or clips).

Columns are matched by name after trimming, in any order; a table names each required column
once and no unknown one. Every problem is reported with the table's name and line, as
``"<where>, line <n>: <what>"``, and reading goes on to find them all.

Encodings: UTF-8, with or without the byte-order mark Excel writes ("CSV UTF-8"). A table from
Excel's other CSV formats (Windows-1252) is refused as "not UTF-8" rather than guessed.
Delimiters: commas, as RFC 4180 and both uploads' documentation say; a header of semicolons
(Excel's CSV where the decimal mark is a comma) is named as such.
"""

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    line: int  # the line of the file the row ends on (1 is the header)
    values: dict[str, str]  # every known column, trimmed; "" where the row has none


@dataclass
class Table:
    rows: list[Row]
    problems: list[str]  # "where: what is wrong", in file order


def read_table(
    data: bytes | str, where: str, required: Sequence[str], optional: Sequence[str] = ()
) -> Table:
    """The rows of the CSV ``data`` (the file's bytes, or its text), named ``where`` in problems.

    A table whose header lacks a required column, or has an unknown one, has no rows; so has one
    that is not UTF-8 text, holds NUL bytes or cannot be parsed. A row with more values than the
    header has columns, or with an empty required value, is reported and left out.
    """
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8-sig")
        except UnicodeDecodeError:
            return Table([], [f"{where}: not UTF-8 text"])
    else:
        data = data.removeprefix("\ufeff")
    if "\x00" in data:
        return Table([], [f"{where}: holds NUL bytes; a CSV is text"])
    try:
        return _read(data, where, tuple(required), tuple(optional))
    except csv.Error as error:
        return Table([], [f"{where}: not a readable CSV ({error})"])


def _read(text: str, where: str, required: tuple, optional: tuple) -> Table:
    # strict: a quote left open at the end of the file is an error, not a value running to it.
    reader = csv.DictReader(io.StringIO(text, newline=""), strict=True)
    columns = [c.strip() for c in reader.fieldnames or []]
    problems = []
    missing = [c for c in required if c not in columns]
    unknown = [c for c in columns if c not in required + optional]
    doubled = sorted({c for c in columns if columns.count(c) > 1})
    if missing and len(columns) == 1 and ";" in columns[0]:
        # Excel writes semicolons where the decimal mark is a comma (most of Europe).
        return Table(
            [],
            [
                f"{where}: line 1: columns separated by semicolons; save it as "
                "comma-separated (CSV UTF-8)"
            ],
        )
    if missing:
        problems.append(f"{where}: line 1: missing column(s) {', '.join(missing)}")
    if unknown:
        known = ", ".join(required + optional)
        problems.append(f"{where}: line 1: unknown column(s) {', '.join(unknown)} (known: {known})")
    if doubled:
        problems.append(f"{where}: line 1: column(s) {', '.join(doubled)} named twice")
    if problems:
        return Table([], problems)
    reader.fieldnames = columns
    rows = []
    for row in reader:
        # The line the row ends on (a quoted value may span lines); blank lines are skipped.
        at = f"{where}, line {reader.line_num}"
        if None in row:
            problems.append(
                f"{at}: {len(columns) + len(row[None])} values for {len(columns)} columns"
            )
            continue
        values = {c: (row.get(c) or "").strip() for c in required + optional}
        if not any(values.values()):
            continue  # a blank line, or one of commas only (spreadsheets write those)
        if empty := [c for c in required if not values[c]]:
            problems.append(f"{at}: empty {', '.join(empty)}")
            continue
        rows.append(Row(reader.line_num, values))
    return Table(rows, problems)
