"""``python -m renderer``: see :func:`renderer.cli.cli`."""

from renderer.cli import cli

cli()
