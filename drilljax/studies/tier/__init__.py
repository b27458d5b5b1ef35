"""The claims tier: the record of every simulated number the documents state (`record`), the
measurements behind it (`paper`, `findings`), the runs they share (`runner`), and the command that
records and checks them (`catalogue`; ``python -m drilljax.studies.tier``)."""
