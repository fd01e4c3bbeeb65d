"""``python -m synthesis``: runs :func:`synthesis.cli.cli`."""

import sys

from synthesis.cli import cli

sys.exit(cli())
