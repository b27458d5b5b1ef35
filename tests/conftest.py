import jax
import pytest

jax.config.update("jax_enable_x64", True)

import drilljax  # noqa: E402,F401


@pytest.fixture(scope="session")
def rob():
    return drilljax.load_case("rob")


@pytest.fixture(scope="session")
def da():
    return drilljax.load_case("da")
