"""Each FMU runs the code it carries, whatever the process has imported and whatever other FMU it loaded."""

import importlib
import pkgutil
import shutil
import subprocess
import sys

import pytest

import phaseplane
from phaseplane.fmi.build import build
from phaseplane.fmi.driver import FmuRunner

RUN = {"parameters": {}, "t_stop": 2.0, "step_size": 1e-3}
# Twice the inertia, in the solver itself: what a changed model would be.
ORIGINAL = 'return model(p["J"], p["mu"], p["k"], p["alpha_0"], p["M_TK0"], p["M_TS0"])'
ALTERED = 'return model(2.0 * p["J"], p["mu"], p["k"], p["alpha_0"], p["M_TK0"], p["M_TS0"])'


@pytest.fixture(scope="module")
def altered_fmu(tmp_path_factory):
    """An FMU built from a copy of the model sources with J doubled in the exact solver."""
    from conftest import MODEL_DIR

    sources = tmp_path_factory.mktemp("altered") / "steering_pendulum"
    shutil.copytree(MODEL_DIR, sources, ignore=shutil.ignore_patterns("__pycache__"))
    exact = sources / "exact.py"
    assert ORIGINAL in exact.read_text()
    exact.write_text(exact.read_text().replace(ORIGINAL, ALTERED))
    return build(tmp_path_factory.mktemp("altered_fmu"), sources)


def alone(fmu):
    """alpha(2 s) of a run of ``fmu`` in a fresh interpreter that imports nothing but the driver."""
    script = ("import sys; from phaseplane.fmi.driver import FmuRunner\n"
              "with FmuRunner(sys.argv[1]) as r:\n"
              f"    print(repr(float(r.run(**{RUN!r})['alpha'][-1])))\n")
    done = subprocess.run([sys.executable, "-c", script, str(fmu)], capture_output=True, text=True, check=True)
    return float(done.stdout)


def in_this_process(fmu):
    with FmuRunner(fmu) as runner:
        return float(runner.run(**RUN)["alpha"][-1])


def test_two_builds_keep_apart_in_one_process(fmu_path, altered_fmu):
    # Every module of the package imported first, the model included.
    for module in pkgutil.walk_packages(phaseplane.__path__, "phaseplane."):
        if not module.name.endswith("__main__"):
            importlib.import_module(module.name)
    assert "phaseplane.model.exact" in sys.modules
    original, altered = alone(fmu_path), alone(altered_fmu)
    assert abs(altered - original) > 1e-4  # the change shows: alpha(2 s) = 0.0181 vs 0.0183 rad
    for _ in range(2):  # in turns, each loaded again after the other
        assert in_this_process(fmu_path) == original
        assert in_this_process(altered_fmu) == altered
