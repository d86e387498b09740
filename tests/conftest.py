import pytest

from resetlab.core.plants import stage_plant


@pytest.fixture(scope="session")
def stage():
    return stage_plant()
