"""The structure: the case pytree (`case`) and its building from a case file (`build`), tube
sections, Timoshenko elements, the global matrices (`assembly`), modal analysis (`modal`, with its
printed reports in `reports`), the modal reduction for time simulation (`reduced`) and impactors
fixed to the collar (`attached`). Imports only `drilljax.io`."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
