"""Studies built on drilljax: the claims tier (`drilljax.studies.record`, `drilljax.studies.tier`),
which records and re-measures every simulated number the documentation states."""
