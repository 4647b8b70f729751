"""Fixtures shared by the test suite: the FMU, built once per session, and a driver on it."""

import pytest

from harness.driver import FmuRunner


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory):
    """SteeringPendulum.fmu built by build_fmu.build into a session directory."""
    # Imported here: tests that never touch the FMU need neither pythonfmu nor
    # an installed steering_pendulum to be collected.
    from build_fmu import build
    return build(tmp_path_factory.mktemp("fmu"))


@pytest.fixture
def runner(fmu_path):
    """A fresh FmuRunner (one FMU instance) on the session's FMU."""
    with FmuRunner(fmu_path) as fmu_runner:
        yield fmu_runner
