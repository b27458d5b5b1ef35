"""Measurements behind the documents' findings beyond the paper's own table (one module a topic):
each module has `MEASUREMENTS` and `CLAIMS` for the claims tier (`drilljax.studies.tier`)."""
