"""The `drilljax` command (`main`): parses and checks its input, then calls the public API. The
top layer; nothing imports it."""
