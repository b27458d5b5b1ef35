"""The force laws as pure functions of numbers: the smoothed sign, ramp and absolute value
(`smoothing`), Hertz contact with Hunt-Crossley damping and sliding friction (`contact`), the bit
torque and the torsional damper's coupling (`bit`). Imports only `drilljax.io` (for the names of
the laws' options); nothing here knows a case."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
