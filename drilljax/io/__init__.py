"""Case files, with no JAX: the schema of every key (`schema`), reading, overriding, validating
and writing a case (`casefile`), and atomic file writes (`files`). The lowest layer: it imports
nothing of drilljax but itself, so that the command line answers bad input before it loads the
model."""
