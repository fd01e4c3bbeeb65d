"""``python -m synthesis``: one parser, built from the command modules beside this file.

Each module (``corpus``, ``features``, ``models``, ``align``) adds its subcommands with ``register``;
they share only ``common``. Heavy imports (torch, the embeddings, eSpeak NG) happen inside the
commands, so ``--help`` is instant.
"""

import argparse
import logging
import sys

from synthesis.cli import align, corpus, features, models


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m synthesis",
        description="Text-driven head-motion synthesis: corpora, features, models.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (corpus, features, models, align):
        module.register(commands)
    return parser


def cli(argv: list[str] | None = None) -> int:
    # Warnings from the libraries go to standard error, so that --json output stays JSON.
    logging.basicConfig(
        stream=sys.stderr, level=logging.WARNING, format="%(levelname)s: %(message)s"
    )
    args = build_parser().parse_args(argv)
    return args.func(args)
