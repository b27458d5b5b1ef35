"""The errors drilljax reports to its users: bad input (`CaseError`, `SweepError`) and a failed
solve (`SimulationError`). Plain Python, so that the command line can catch them before it loads JAX."""


class CaseError(ValueError):
    """A case that cannot be read or is physically invalid; the message is one line naming the key."""


class SimulationError(RuntimeError):
    """A solve that did not reach its end time (step budget exhausted, step size collapsed, NaN)."""


class SweepError(ValueError):
    """Bad sweep input (grid, method, ensemble, chunk) or a checkpoint of another sweep; the
    message is one line."""
