"""Fixtures shared by the test suite: the FMU, built once per session, and a driver on it."""

from pathlib import Path

import pytest

from phaseplane.fmi.driver import FmuRunner

# The model sources under test: the checkout's (the same as the installed
# phaseplane.model under an editable install; CI installs a copy).
MODEL_DIR = Path(__file__).resolve().parents[1] / "fmu_src" / "steering_pendulum"


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory):
    """SteeringPendulum.fmu built from the checkout's model sources into a session directory."""
    # Imported here: tests that never touch the FMU need no pythonfmu to be collected.
    from phaseplane.fmi.build import build
    return build(tmp_path_factory.mktemp("fmu"), MODEL_DIR)


@pytest.fixture
def runner(fmu_path):
    """A fresh FmuRunner (one FMU instance) on the session's FMU."""
    with FmuRunner(fmu_path) as fmu_runner:
        yield fmu_runner
