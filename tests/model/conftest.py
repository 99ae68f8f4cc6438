import pytest

from skidsteer.model import terrain, vehicle


@pytest.fixture(scope="session")
def p3at():
    return vehicle("pioneer3at")


@pytest.fixture(scope="session")
def vinyl():
    return terrain("vinyl")
