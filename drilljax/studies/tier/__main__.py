"""``python -m drilljax.studies.tier``: the claims tier's command (`drilljax.studies.tier.catalogue`)."""

import sys

from drilljax.studies.tier.catalogue import main

sys.exit(main())
