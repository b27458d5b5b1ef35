"""``python -m drilljax.cli``: the `drilljax` command."""

import sys

from drilljax.cli.main import main

sys.exit(main())
