"""``python -m synthesis corpus build | import | info``."""

import json
import sys
from pathlib import Path

from synthesis import paths
from synthesis.cli.common import error, non_negative_float, positive_int, progress_bar
from synthesis.corpus.cutting import DEFAULT_MIN_SILENCE_S
from synthesis.corpus.layouts import LAYOUTS
from synthesis.corpus.store import SPLITS, format_summary
from synthesis.motion.skeleton import FIND_CHAIN, UNITS_MM


def cmd_corpus_build(args) -> int:
    from synthesis.corpus.store import Corpus, CorpusError, build_procedural

    force = args.force
    if args.unless_whole and (args.out / "manifest.json").is_file():
        existing = Corpus.open(args.out)
        if not existing.partial:
            print(f"corpus: keeping {args.out}, a whole corpus")
            return 0
        print(f"corpus: {args.out} holds the {existing.partial} split only; building the whole")
        force = True
    try:
        corpus = build_procedural(
            args.out,
            n_utterances=args.n,
            seed=args.seed,
            workers=args.workers,
            audio=not args.no_audio,
            force=force,
            progress=None if args.quiet else progress_bar(None, "building procedural corpus"),
            split=args.split,
        )
    except CorpusError as exc:
        return error(str(exc))
    print(format_summary(corpus.summary()))
    return 0


def cmd_corpus_import(args) -> int:
    from synthesis.corpus.cutting import CutRule
    from synthesis.corpus.importer import import_recordings_report
    from synthesis.corpus.store import CorpusError

    cut = CutRule(min_silence_s=args.cut_silence_s or None, sentences=not args.no_sentence_cuts)
    try:
        report = import_recordings_report(
            args.source,
            args.out,
            joint=args.joint,
            relative_to=None if args.relative_to == "world" else args.relative_to,
            units=args.units,
            tier=args.tier,
            trim=args.trim,
            seed=args.seed,
            force=args.force,
            layout=args.layout,
            cut=cut,
        )
    except (CorpusError, FileNotFoundError, ValueError) as exc:
        return error(str(exc))
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
        return 0 if report.corpus is not None else 1
    print(report.format_header())
    for item in report.files:
        if item.imported:
            print(item.describe())
        else:
            print(f"skipped {item.stem}: {item.reason}", file=sys.stderr)
        for warning in item.warnings:
            print(f"warning {item.stem}: {warning}", file=sys.stderr)
    for warning in report.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if report.corpus is None:
        print(
            f"error: nothing under {args.source} could be imported; nothing was written",
            file=sys.stderr,
        )
        return 1
    print(format_summary(report.corpus.summary()))
    print(report.format_totals())
    return 0


def cmd_corpus_info(args) -> int:
    from synthesis.corpus.store import Corpus, CorpusError, motion_measures

    try:
        corpus = Corpus.open(args.corpus)
        summary = corpus.summary()
        summary["head_motion"] = motion_measures(corpus)
    except CorpusError as exc:
        return error(str(exc))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    return 0


def register(commands) -> None:
    """Add ``corpus`` and its actions to the top-level subparsers."""
    default_dir = paths.corpus_dir()
    corpus = commands.add_parser("corpus", help="build, import and inspect corpora")
    corpus_commands = corpus.add_subparsers(dest="corpus_command", required=True, metavar="ACTION")

    build = corpus_commands.add_parser(
        "build",
        help="generate the procedural corpus (PROCEDURAL DATA, not recordings)",
        description="Generate the procedural corpus: grammar-made utterances, eSpeak NG timings and "
        "audio, rule-based head motion at 100 Hz. It stands in for recordings; it is not one.",
    )
    build.add_argument(
        "--out", type=Path, default=default_dir, help=f"corpus directory (default {default_dir})"
    )
    build.add_argument(
        "--n",
        type=positive_int,
        default=2350,
        help="number of utterances (default 2350, as in the study)",
    )
    build.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed for sentences, speakers, motion and split (default 0)",
    )
    build.add_argument(
        "--workers", type=positive_int, default=2, help="worker processes (default 2)"
    )
    build.add_argument(
        "--no-audio",
        action="store_true",
        help="do not keep the WAV files (timings are still from eSpeak NG)",
    )
    build.add_argument(
        "--force",
        action="store_true",
        help="replace an existing corpus (only once the new one is complete)",
    )
    build.add_argument(
        "--split",
        choices=SPLITS,
        help="build only this split of the --n utterances, the same utterances as the whole "
        "build's (make demo builds the test split)",
    )
    build.add_argument(
        "--unless-whole",
        action="store_true",
        help="keep a whole corpus already at --out; replace a one-split build (make models)",
    )
    build.add_argument("--quiet", action="store_true", help="no progress bar")
    build.set_defaults(func=cmd_corpus_build)

    imp = corpus_commands.add_parser(
        "import",
        help="build a corpus from a folder of recordings (BVH or SMPL-X + TextGrid/TSV/CSV/JSON/TXT "
        "+ WAV; BEAT2, GENEA and ZEGGS layouts)",
        description="Find each take's files by the folder's layout (BEAT2, GENEA / Talking With "
        "Hands, ZEGGS, or files matched by stem: take01.bvh + take01.TextGrid + take01.wav, the "
        "folder as the speaker); speakers.csv (stem,speaker[,style]) overrides the speakers. Long "
        "takes are cut into utterances at silences and sentence ends. Reports the layout, the cut "
        "rule and, per take, what it read (the joints composed for the head, the units, the words' "
        "format, the pieces), what it skipped and why, and warnings.",
    )
    imp.add_argument("source", type=Path, help="folder of recordings")
    imp.add_argument(
        "--layout",
        choices=LAYOUTS,
        default="auto",
        help="where each take's files are: BEAT2, GENEA / Talking With Hands, ZEGGS, or plain "
        "(files matched by stem in each folder); default auto: detected from the folder",
    )
    imp.add_argument(
        "--cut-silence-s",
        type=non_negative_float,
        default=DEFAULT_MIN_SILENCE_S,
        metavar="S",
        help=f"cut takes into utterances at silences of at least S seconds between words "
        f"(default {DEFAULT_MIN_SILENCE_S:g}; 0: not at silences)",
    )
    imp.add_argument(
        "--no-sentence-cuts",
        action="store_true",
        help="do not cut after words that end a sentence (. ? !); with --cut-silence-s 0 every "
        "take is kept whole",
    )
    imp.add_argument("--out", type=Path, required=True, help="corpus directory to create")
    imp.add_argument(
        "--joint",
        default="Head",
        help="BVH joint that carries the head, by name (default Head; also finds b_head, "
        "mixamorig:Head)",
    )
    imp.add_argument(
        "--relative-to",
        default=FIND_CHAIN,
        metavar="JOINT|auto|world",
        help="compose the head's rotation from below this joint (default auto: the nearest joint "
        "above the head without 'neck' in its name; world: from the root)",
    )
    imp.add_argument(
        "--units",
        choices=sorted(UNITS_MM),
        default=None,
        help="units of the BVH files (default: guessed from each skeleton's size, with a warning)",
    )
    imp.add_argument(
        "--tier", default="words", help="TextGrid or MFA tier with the words (default words)"
    )
    imp.add_argument(
        "--trim",
        action="store_true",
        help="cut motion (and audio) that goes on long after the last word to 1 s after it "
        "(default: keep it, with a warning)",
    )
    imp.add_argument("--seed", type=int, default=0, help="seed of the 80/10/10 split (default 0)")
    imp.add_argument("--force", action="store_true", help="replace an existing corpus")
    imp.add_argument(
        "--json", action="store_true", help="print the import report as JSON (and nothing else)"
    )
    imp.set_defaults(func=cmd_corpus_import)

    info = corpus_commands.add_parser(
        "info", help="print a corpus's size, duration, speakers and split"
    )
    info.add_argument(
        "corpus",
        type=Path,
        nargs="?",
        default=default_dir,
        help=f"corpus directory (default {default_dir})",
    )
    info.add_argument("--json", action="store_true", help="machine-readable output")
    info.set_defaults(func=cmd_corpus_info)
