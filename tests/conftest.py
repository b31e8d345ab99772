import pytest

from fggrl.model.tables import build_tables
from fggrl.specs.robot import load_robot


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="session")
def tables(robot):
    return build_tables(robot)
