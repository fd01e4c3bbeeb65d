"""The one table reader (evaluation.clips.tables) on CSV files in the shapes spreadsheets and
scripts write them, each built here."""

import csv
import io
import re
from pathlib import Path

import pytest

from evaluation.clips import rules, tables

REQUIRED, OPTIONAL = ("phrase", "condition", "file"), ("text",)


def read(data):
    return tables.read_table(data, "clips.csv", REQUIRED, OPTIONAL)


def written(dialect="excel", **options) -> str:
    out = io.StringIO()
    writer = csv.writer(out, dialect=dialect, **options)
    writer.writerow(["phrase", "condition", "file", "text"])
    writer.writerow(["p1", "rnn", "a.mp4", "Hello, world"])
    writer.writerow(["p1", "ground_truth", "b.mp4", 'He said "no"\nand left'])
    return out.getvalue()


@pytest.mark.parametrize(
    "data",
    [
        written(),  # Python's csv module: CRLF line ends, quotes where needed
        written(lineterminator="\n"),  # Unix line ends (pandas' to_csv, most scripts)
        "\ufeff" + written(),  # Excel's "CSV UTF-8": a byte-order mark
        written().encode("utf-8-sig"),  # the same, as the uploaded bytes
        written(quoting=csv.QUOTE_ALL),  # LibreOffice with "quote all text cells"
    ],
    ids=["crlf", "lf", "bom-text", "bom-bytes", "quote-all"],
)
def test_every_common_shape_reads_to_the_same_rows(data):
    table = read(data)
    assert table.problems == []
    assert [row.values for row in table.rows] == [
        {"phrase": "p1", "condition": "rnn", "file": "a.mp4", "text": "Hello, world"},
        {"phrase": "p1", "condition": "ground_truth", "file": "b.mp4", "text": 'He said "no"\nand left'},
    ]  # fmt: skip


def test_columns_in_any_order_with_spaces_and_blank_lines_are_read():
    table = read(" file , phrase,condition\n\na.mp4,p1,rnn\n,,\nb.mp4, p2 ,rnn\n")
    assert table.problems == []
    assert [(row.line, row.values["phrase"], row.values["text"]) for row in table.rows] == [
        (3, "p1", ""),
        (5, "p2", ""),
    ]


@pytest.mark.parametrize(
    "data, problem",
    [
        ("phrase,file\np1,a.mp4\n", "clips.csv: line 1: missing column(s) condition"),
        ("phrase,condition,file,colour\n", "clips.csv: line 1: unknown column(s) colour (known: phrase, condition, file, text)"),
        ("phrase,condition,file,file\n", "clips.csv: line 1: column(s) file named twice"),
        ("phrase;condition;file\np1;rnn;a.mp4\n", "clips.csv: line 1: columns separated by semicolons; save it as comma-separated (CSV UTF-8)"),
        ("phrase,condition,file\np1,rnn,a.mp4,extra\n", "clips.csv, line 2: 4 values for 3 columns"),
        ("phrase,condition,file\np1,,a.mp4\n", "clips.csv, line 2: empty condition"),
        ("phrase,condition,file\np1,rnn,a\x00.mp4\n", "clips.csv: holds NUL bytes; a CSV is text"),
        ("phrase,condition,file\np1,rnn,\"a.mp4\n", "clips.csv: not a readable CSV (unexpected end of data)"),
        ("phrase,condition,file\ncafé,rnn,a.mp4\n".encode("cp1252"), "clips.csv: not UTF-8 text"),
    ],
    ids=["missing", "unknown", "doubled", "semicolons", "extra-value", "empty", "nul", "open-quote", "windows-1252"],
)  # fmt: skip
def test_a_bad_table_says_where_and_what(data, problem):
    assert problem in read(data).problems


def test_good_rows_are_kept_beside_a_bad_one_and_every_problem_is_listed():
    table = read("phrase,condition,file\np1,rnn,a.mp4\np2,,b.mp4\np3,rnn,c.mp4,x\np4,rnn,d.mp4\n")
    assert [row.values["phrase"] for row in table.rows] == ["p1", "p4"]
    assert table.problems == [
        "clips.csv, line 3: empty condition",
        "clips.csv, line 4: 4 values for 3 columns",
    ]


def test_the_length_rule_allows_one_frame_and_names_each_clip():
    assert rules.length_problem({}) is None
    assert rules.length_problem({"a": 25, "b": 26}) is None
    assert rules.length_problem({"a": 25, "b": 27}) == (
        "its clips differ in length by more than one frame (a: 25 frames; b: 27 frames)"
    )


SOURCES = sorted(Path(__file__).resolve().parents[3].joinpath("evaluation").rglob("*.py"))


def occurrences(*needles) -> list[str]:
    return [
        str(path.relative_to(path.parents[2]))
        for path in SOURCES
        if "migrations" not in path.parts and any(n in path.read_text() for n in needles)
    ]


def test_the_rules_and_the_reader_are_written_once():
    """The suffix map, the frame tolerance and a CSV reader each live in one module."""
    assert occurrences('"poster": ".png"', "'poster': '.png'") == ["evaluation/clips/rules.py"]
    assert occurrences("FRAME_TOLERANCE =") == ["evaluation/clips/rules.py"]
    assert occurrences("csv.reader", "csv.DictReader") == ["evaluation/clips/tables.py"]


@pytest.mark.parametrize(
    "data, problem",
    [
        (b"text\n", "p.csv: no phrases (a header row with a text column, then one row each)"),
        (b"phrase\nHello.\n", "p.csv: line 1: missing column(s) text"),
        (b"text,audio\nHello.,a.wav\n", "p.csv, line 2: give both audio and timings, or neither"),
        (b"text;audio;timings\nHello.;;\n", "p.csv: line 1: columns separated by semicolons"),
    ],
    ids=["header-only", "no-text-column", "audio-alone", "semicolons"],
)
def test_the_text_phrase_table_is_read_by_the_same_reader(tmp_path, data, problem):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from evaluation.clips import intake

    with pytest.raises(intake.JobError, match=re.escape(problem)):
        intake.phrases_from_table(SimpleUploadedFile("p.csv", data), [], tmp_path)


def test_the_text_phrase_table_gives_texts_and_recordings(tmp_path):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from evaluation.clips import intake

    files = [SimpleUploadedFile("b.wav", b"RIFF"), SimpleUploadedFile("b.TextGrid", b"grid")]
    table = SimpleUploadedFile(
        "p.csv", "\ufefftext,audio,timings\r\nHello.,,\r\nBye.,b.wav,b.TextGrid\r\n".encode()
    )
    first, (text, audio, timings) = intake.phrases_from_table(table, files, tmp_path)
    assert first == "Hello." and text == "Bye."
    assert audio.read_bytes() == b"RIFF" and timings.read_bytes() == b"grid"
