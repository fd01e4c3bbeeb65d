"""Command line: ``python -m stimuli study ...`` makes the study's stimuli and their manifest.

Heavy imports (PyTorch, pyrender) happen inside the command, so ``--help`` is instant.
"""

import argparse
import sys
from pathlib import Path


def _study(args, parser) -> int:
    from stimuli.manifest import ManifestError
    from stimuli.study import ClipsFailed, StimuliError, build
    from synthesis.corpus.store import CorpusError

    if args.workers < 1:
        parser.error("--workers must be at least 1")
    if args.phrases < 1:
        parser.error("--phrases must be at least 1")
    if not 0 <= args.min_s < args.max_s:
        parser.error("--min-s must be at least 0 and below --max-s")
    options = dict(n_phrases=args.phrases, min_s=args.min_s, max_s=args.max_s)
    try:
        manifest, _rebuilt = build(
            args.corpus, args.models, args.out, workers=args.workers, **options
        )
    except (StimuliError, CorpusError, ManifestError, FileNotFoundError) as error:
        hint = (
            " (--phrases, --min-s and --max-s ask for other ones)"
            if isinstance(error, StimuliError) and not isinstance(error, ClipsFailed)
            else ""
        )
        print(f"error: {error}{hint}", file=sys.stderr)
        return 2
    print(manifest)
    return 0


def cli(argv=None) -> int:
    from stimuli.study import MAX_S, MIN_S, N_PHRASES, default_out_dir
    from synthesis import paths

    parser = argparse.ArgumentParser(prog="python -m stimuli", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    study = commands.add_parser(
        "study",
        help="the study's 9 phrases x 4 conditions, rendered, with a manifest for import_experiment",
        description="Synthesise and render the study's stimuli (reused when nothing changed) "
        "and write their manifest.json; prints the manifest's path.",
    )
    study.add_argument(
        "--corpus",
        type=Path,
        default=paths.corpus_dir(),
        help="corpus folder (default %(default)s; HEADMOTION_CORPUS sets it)",
    )
    study.add_argument(
        "--models",
        type=Path,
        default=paths.models_dir(),
        help="folder with the checkpoints rnn.pt and encdec.pt (default %(default)s)",
    )
    study.add_argument(
        "--out",
        type=Path,
        default=default_out_dir(),
        help="output folder for the clips and manifest.json (default %(default)s)",
    )
    study.add_argument("--workers", type=int, default=2, help="rendering processes (default 2)")
    study.add_argument(
        "--phrases",
        type=int,
        default=N_PHRASES,
        help="test phrases to show (default %(default)s, as the study; fewer for a small corpus)",
    )
    study.add_argument(
        "--min-s",
        type=float,
        default=MIN_S,
        help="shortest phrase in seconds (default %(default)s)",
    )
    study.add_argument(
        "--max-s",
        type=float,
        default=MAX_S,
        help="longest phrase in seconds (default %(default)s)",
    )
    study.set_defaults(run=_study)

    args = parser.parse_args(argv)
    return args.run(args, parser)
