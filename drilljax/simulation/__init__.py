"""Time simulation: the typed state and forces (`state`), the coupled vector field (`dynamics`),
initial states (`starts`), integration with diffrax (`simulate`), summary metrics (`metrics`),
labelled results files (`results`), the energy audit (`audit`) and the compilation cache
(`cache`). Imports `drilljax.io`, `drilljax.physics` and `drilljax.model`."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
