"""``python -m synthesis align AUDIO TRANSCRIPT [--out TIMINGS.tsv]``: word timings for a
recording and its transcript, by forced alignment (:mod:`synthesis.words.align`)."""

import sys
from pathlib import Path

from synthesis.cli.common import error


def cmd_align(args) -> int:
    from synthesis.words.align import AlignError, align
    from synthesis.words.text import TextError
    from synthesis.words.timing import write_table

    for path in (args.audio, args.transcript):
        if not path.is_file():
            return error(f"{path}: no such file")
    try:
        transcript = args.transcript.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return error(f"{args.transcript}: not UTF-8 text")
    try:
        result = align(args.audio, transcript)
    except (AlignError, TextError) as exc:
        return error(f"{args.audio}: {exc}")
    for index, word in result.unplaced:
        print(
            f"warning: word {index + 1} {word!r} is not in the aligner's dictionary: not placed",
            file=sys.stderr,
        )
    out = args.out or Path("/dev/stdout")
    write_table(out, result.words)
    if args.out:
        print(f"wrote {len(result.words)} timed words to {args.out}", file=sys.stderr)
    return 0


def register(commands) -> None:
    align = commands.add_parser(
        "align",
        help="word timings for a WAV and its transcript (PocketSphinx forced alignment)",
        description="Time the words of TRANSCRIPT (a UTF-8 .txt) on the WAV AUDIO with "
        "PocketSphinx's forced alignment, English. Words its dictionary lacks are reported, "
        "not placed. Writes a TSV table start_s, end_s, word (as corpus import reads).",
    )
    align.add_argument("audio", type=Path, help="the recording (WAV, any rate)")
    align.add_argument("transcript", type=Path, help="its transcript (UTF-8 text)")
    align.add_argument("--out", type=Path, help="the TSV to write (default: standard output)")
    align.set_defaults(func=cmd_align)
