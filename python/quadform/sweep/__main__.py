"""``python -m quadform.sweep ...``: the same as ``quadform sweep ...``."""

import sys

from ..cli import main

sys.exit(main(["sweep", *sys.argv[1:]]))
