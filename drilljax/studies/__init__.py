"""What is built on drilljax's API: the paper's reproduction (`paper`) and the claims tier that
keeps the documents' numbers true (`tier`). Imports the public API and the public names of the
layers below; nothing below imports it."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
