"""``python -m quadform.bench ...`` (scripts/bench.sh): the same as ``quadform bench ...``."""

import sys

from .command import main

sys.exit(main())
