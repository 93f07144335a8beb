"""``python -m rrarm``: the same as the ``rrarm`` command."""

import sys

from .cli import command

sys.exit(command())
